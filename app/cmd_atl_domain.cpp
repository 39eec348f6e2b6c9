// proxbase-lab atl-domain: writes ATL's training domain (the features of SocNav1's dev
// scenarios) as the compact file the robot's sampler reads (data/atl_training_domain.csv), so a
// robot needs no copy of the data set. The file carries SocNav1's attribution (CC BY 4.0).
#include <cstdio>
#include <memory>
#include <string>

#include "command_registry.hpp"
#include "proxbase/learn/socnav1.hpp"
#include "proxbase/personalize/samplers.hpp"

namespace proxbase::app {
namespace {

constexpr const char* kAttribution =
    "ATL training domain of proxbase: the 14 proxemics features (docs/design.md section 5) of\n"
    "every single-person SocNav1 dev scenario, in the split file's order.\n"
    "Written by `proxbase-lab atl-domain`.\n"
    "Derived from SocNav1 (L. J. Manso, P. Nunez, L. V. Calderita, D. R. Faria, P. Bachiller,\n"
    "\"SocNav1: A Dataset to Benchmark and Learn Social Navigation Conventions\", Data 5(1):7,\n"
    "2020; github.com/gnns4hri/SocNav1), licensed under Creative Commons Attribution 4.0\n"
    "International (https://creativecommons.org/licenses/by/4.0/). Changes: the scenes are\n"
    "reduced to their feature vectors; scores and identifiers are not included.";

const CommandRegistrar registrar([](CLI::App& root) {
  struct Flags {
    std::string data;
    std::string out;
  };
  auto f = std::make_shared<Flags>();
  auto* cmd = root.add_subcommand(
      "atl-domain", "write ATL's training domain file from SocNav1 (what the robot's sampler reads)");
  cmd->add_option("--data", f->data, "SocNav1 directory (default: SOCNAV1_DIR or ../shared/datasets/socnav1)");
  cmd->add_option("--out", f->out, "file to write, e.g. data/atl_training_domain.csv")->required();
  cmd->callback([f] {
    const auto ds = learn::load_socnav1(learn::resolve_socnav1_dir(f->data));
    const auto rows = learn::atl_training_domain(ds);
    personalize::save_training_domain(rows, f->out, kAttribution);
    std::printf("atl-domain: %zu dev scenarios -> %s\n", rows.size(), f->out.c_str());
  });
});

}  // namespace
}  // namespace proxbase::app
