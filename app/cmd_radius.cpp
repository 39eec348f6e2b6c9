// `proxbase radius`: a consumer of the daemon's ComfortRadius topic over DDS (what a navigation
// stack or a UI subscribes to). Prints samples as they arrive; --wait-version exits 0 as soon as
// the radius comes from that model version (e.g. after `proxbase personalize` hot-swapped one),
// 1 when none arrived in --timeout.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>

#include "command_registry.hpp"
#include "dds_flags.hpp"
#include "proxbase/comms/config.hpp"
#include "proxbase/common/angles.hpp"
#include "proxbase/comms/endpoint.hpp"

namespace proxbase::app {
namespace {

namespace msg = comms::msg;
using Clock = std::chrono::steady_clock;

struct RadiusFlags {
  DdsFlags dds;
  int count = 1;                 // samples to print (0 = until timeout)
  long wait_version = -1;        // -1 = any version
  double timeout_s = 10.0;
};

void print_radius(const msg::ComfortRadius& r) {
  const auto profile_at = [&](int deg) { return r.profile[(deg / 10) % msg::kProfileSize]; };
  std::printf("comfort radius %.3f m at bearing %+6.1f deg for person '%s' (model version %u, "
              "flags 0x%04x); profile front %.2f, left %.2f, behind %.2f, right %.2f m\n",
              r.radius, proxbase::rad_to_deg(r.bearing), r.person_id, r.model_version, r.flags,
              profile_at(0), profile_at(90), profile_at(180), profile_at(270));
  std::fflush(stdout);
}

int run_radius_command(const RadiusFlags& f) {
  comms::use_default_config_if_unset();
  comms::Participant participant(f.dds.domain, tool_security(f.dds, "radius"));
  comms::Reader<msg::ComfortRadius> reader(participant);
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(f.timeout_s));
  int printed = 0;
  long last_version = -1;
  msg::ComfortRadius r{};
  while (Clock::now() < deadline) {
    reader.wait(std::chrono::milliseconds(100));
    while (reader.take(r)) {
      last_version = r.model_version;
      if (f.wait_version >= 0 && r.model_version != static_cast<std::uint32_t>(f.wait_version)) continue;
      print_radius(r);
      if (f.wait_version >= 0 || (f.count > 0 && ++printed >= f.count)) return 0;
    }
  }
  if (f.wait_version >= 0) {
    std::fprintf(stderr, "radius: no ComfortRadius from model version %ld on domain %u within %.0f s "
                 "(last seen: %ld)\n", f.wait_version, f.dds.domain, f.timeout_s, last_version);
    return 1;
  }
  if (printed == 0) {
    std::fprintf(stderr, "radius: no ComfortRadius on domain %u within %.0f s\n", f.dds.domain, f.timeout_s);
    return 1;
  }
  return 0;
}

const CommandRegistrar kRegistrar([](CLI::App& root) {
  auto f = std::make_shared<RadiusFlags>();
  auto* cmd = root.add_subcommand("radius", "print the daemon's ComfortRadius as it arrives over DDS");
  add_dds_flags(cmd, f->dds, "observer");
  cmd->add_option("--count", f->count, "samples to print (0 = until --timeout)")->capture_default_str();
  cmd->add_option("--wait-version", f->wait_version,
                  "wait for a radius from this model version, print it and exit 0");
  cmd->add_option("--timeout", f->timeout_s, "give up after this long, s")->capture_default_str();
  cmd->callback([f] { exit_code() = run_radius_command(*f); });
});

}  // namespace
}  // namespace proxbase::app
