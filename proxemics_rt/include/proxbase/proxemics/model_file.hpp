// The proxemics model file: a small versioned binary with CRC32 (docs/design.md §5), and its in-memory
// form ModelData. Loading is NOT real-time (it allocates and does I/O): load, then hand the
// ModelData to the fixed-memory engine's loader outside the loop.
//
// Binary layout v1 (all little-endian):
//   magic "PXBM" | u32 version | u32 layer_count | u32 model_version_id (user-visible version)
//   f32 mean[14] | f32 std[14] | u32 sg_window | u32 sg_order | u32 score_mode | f32 tau_default
//   per layer: u32 in | u32 out | u32 activation | f32 weight[out*in] (row-major) | f32 bias[out]
//   u32 crc32 of every byte before it
// v2 (a personal model with a bearing correction): v1's bytes up to the last layer, then
//   u32 correction_count (kBearingCorrectionKnots) | f32 correction_m[count] | u32 crc32
// serialize_model() writes v1 when the model has no correction (a general model's file is the
// same bytes as before v2) and v2 when it has one; both versions load.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "proxbase/proxemics/features.hpp"

namespace proxbase::proxemics {

inline constexpr std::uint32_t kModelFileVersion = 2;  // the newest this build reads and writes
inline constexpr std::uint32_t kOldestModelFileVersion = 1;
// The bearing correction (docs/personalization.md, "The personal model"): metres added to the
// network's comfort distance, at bearings k * 5 degrees (k = 0..71, the predictor's convention),
// linearly interpolated in between and around the circle. A person's preference can change
// within 10-20 degrees (a bad ear, a favourite side), faster than the network's response to
// bearing; the correction is fitted to the person's own stops after fine-tuning.
inline constexpr int kBearingCorrectionKnots = 72;
inline constexpr float kMaxBearingCorrectionM = 1.0f;  // a larger |value| is refused
inline constexpr int kScoreClasses = 101;  // scores 0..100
// The largest model file load_model_file() reads. The engine's network is 14-64-64-64-101
// (about 60 KB); 16 MiB leaves room for much wider models while a wrong path (a disk image, a log,
// /dev/zero) is refused before it is read into memory.
inline constexpr std::size_t kMaxModelFileBytes = std::size_t{16} << 20;

enum class Activation : std::uint32_t { kIdentity = 0, kRelu = 1 };
enum class ScoreMode : std::uint32_t { kExpectation = 0, kArgmax = 1 };
// "expectation" | "argmax": the spelling of the CLI flags, JSON exports and logs.
constexpr const char* score_mode_name(ScoreMode m) noexcept {
  switch (m) {
    case ScoreMode::kExpectation: return "expectation";
    case ScoreMode::kArgmax: return "argmax";
  }
  return "unknown";
}

struct LayerData {
  int in = 0;
  int out = 0;
  Activation activation = Activation::kRelu;
  std::vector<float> weight;  // out x in, row-major
  std::vector<float> bias;    // out
};

struct ModelData {
  std::uint32_t model_version_id = 0;
  std::array<float, kFeatureCount> feature_mean{};
  std::array<float, kFeatureCount> feature_std{};
  int sg_window = 1;  // odd; 1 = no smoothing
  int sg_order = 0;
  ScoreMode score_mode = ScoreMode::kExpectation;
  float tau_default = 50.0f;
  std::vector<LayerData> layers;  // output layer last; logits over kScoreClasses (softmax applied)
  std::vector<float> bearing_correction_m;  // empty, or kBearingCorrectionKnots values (v2)
};

class ModelFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws ModelFileError naming the problem: truncated, bad magic, wrong version, CRC mismatch,
// wrong shape (layer chain broken, input != 14, output != 101), non-finite weights.
// load_model_file() also refuses (naming the path and why) anything but a regular file (a FIFO,
// a device, a directory) and files larger than kMaxModelFileBytes, and never blocks on open
// (the daemon's hot-swap watcher calls it on whatever the configured path has become).
ModelData load_model_file(const std::filesystem::path& path);
// The same checks on bytes in memory (what load_model_file() reads; the fuzz harness's entry).
ModelData parse_model_bytes(std::span<const std::uint8_t> bytes);
std::vector<std::uint8_t> serialize_model(const ModelData& model);
void save_model_file(const ModelData& model, const std::filesystem::path& path);  // atomic rename

std::uint32_t crc32(const std::uint8_t* data, std::size_t size) noexcept;

}  // namespace proxbase::proxemics
