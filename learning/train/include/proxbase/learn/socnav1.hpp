// SocNav1 loader (not RT): raw_data/*.json and the official dev/test splits, the reconstructed
// training split, the single-person filter and left-right mirroring (docs/design.md §5).
//
// Data-set path resolution: an explicit path (CLI flag) wins, then the environment variable
// SOCNAV1_DIR, then the build's PROXBASE_DEFAULT_SOCNAV1_DIR (= ../shared/datasets/socnav1).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "proxbase/proxemics/features.hpp"

namespace proxbase::learn {

class SocNavError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SocNavEntity {
  int id = 0;
  double x_cm = 0.0;             // cm, SocNav1 frame (robot at origin facing -y)
  double y_cm = 0.0;             // cm
  double orientation_deg = 0.0;  // deg, faces (sin, -cos)
};

struct SocNavLink {
  int a = 0;
  int b = 0;
  std::string kind;  // "interact"
};

struct SocNavItem {
  std::string identifier;  // scenario identifier, e.g. "01792 B"; the grouping key for CV
  int score = 0;           // 0..100
  std::vector<SocNavEntity> humans;
  std::vector<SocNavEntity> objects;
  std::vector<SocNavLink> links;
  std::vector<std::array<double, 2>> room_cm;  // closed polygon, cm
  std::string source_file;                     // for error messages
  int source_line = 0;                         // 1-based
  bool mirrored = false;
};

struct SocNavCounts {
  int raw_lines = 0;           // all raw_data/*.json lines (9280)
  int dev_lines = 0;           // 556
  int test_lines = 0;          // 556
  int train_lines = 0;         // raw minus dev minus test (8168)
  int train_single = 0;        // exactly one human, no links (650)
  int train_instances = 0;     // with mirrors (1300)
  int dev_single = 0;          // 44
  int test_single = 0;         // 49
  int split_lines_not_in_raw = 0;  // dev/test lines with no raw counterpart (0 expected)
};

struct SocNavDataset {
  std::filesystem::path root;
  std::vector<SocNavItem> train;  // single-person training items followed by their mirrors
  std::vector<SocNavItem> dev;    // single-person dev items
  std::vector<SocNavItem> test;   // single-person test items
  SocNavCounts counts;
};

std::filesystem::path resolve_socnav1_dir(const std::string& explicit_dir = "");

// Throws SocNavError naming the file and line on malformed JSON or fields, and when a file or
// directory is missing.
SocNavItem parse_socnav_line(const std::string& line, const std::string& file, int line_number);
std::vector<SocNavItem> read_socnav_file(const std::filesystem::path& path);
SocNavDataset load_socnav1(const std::filesystem::path& root);

bool is_single_person(const SocNavItem& item) noexcept;  // one human, no links
SocNavItem mirror(const SocNavItem& item);                // x -> -x, orientation -> -orientation

// The scene in metres (robot at the origin, orientation 0). Throws SocNavError naming the file
// and line when the item has no human or more room vertices than the fixed storage holds.
proxemics::Scene to_scene(const SocNavItem& item);
// Features of the item's (first) human; throws SocNavError naming file, line and the status.
proxemics::FeatureVector item_features(const SocNavItem& item);

std::string describe(const SocNavCounts& counts);

// The ATL sampler's training domain (learning/personalize/samplers.hpp): the features of every
// single-person SocNav1 dev scenario (ds.dev; "validation data used in the training", the
// study's §II-C), in file order. What `proxbase-lab atl-domain` writes to data/atl_training_domain.csv for the robot.
std::vector<proxemics::FeatureVector> atl_training_domain(const SocNavDataset& ds);

}  // namespace proxbase::learn
