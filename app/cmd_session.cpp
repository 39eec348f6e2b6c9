// proxbase session: a preference session against the running daemon over DDS.
// The logic is run_session() (proxbase/session/session.hpp); this file parses flags, builds
// the sampler, prints progress and turns SIGINT/SIGTERM into a clean end (every trial already
// printed is committed in the store).
#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <algorithm>
#include <cmath>
#include <vector>

#include "command_registry.hpp"
#include "dds_flags.hpp"
#include "proxbase/common/install_paths.hpp"
#include "proxbase/comms/config.hpp"
#include "proxbase/comms/endpoint.hpp"
#include "proxbase/personalize/samplers.hpp"
#include "proxbase/personalize/scenario.hpp"
#include "proxbase/proxemics/world_frame.hpp"
#include "proxbase/session/session.hpp"
#include "proxbase/learn/socnav1.hpp"

namespace proxbase::app {
namespace {

namespace pp = personalize;
namespace msg = comms::msg;
using namespace std::chrono_literals;

std::atomic<bool> g_cancel{false};
static_assert(std::atomic<bool>::is_always_lock_free);  // safe to store from a signal handler
void on_signal(int) { g_cancel.store(true); }

struct SessionFlags {
  std::string person;
  std::string sampler = "rs";
  int trials = 10;
  std::string db = install::paths().store().string();
  DdsFlags dds;
  double answer_timeout_s = 20;
  double stop_timeout_s = 60;
  double start_distance_m = 2.0;
  double speed_mps = 0.33;
  std::uint64_t seed = 1;
  std::string questions = install::paths().questions().string();
  std::string socnav1;  // empty: the installed ATL training domain (no data set on a robot)
  std::string training_domain = install::paths().atl_training_domain().string();
};

// The room and person the daemon currently sees (latched Room, latest PersonPose), in the scene
// frame; the study's default room when the daemon has none yet.
proxemics::Scene current_scene(const comms::Participant& p) {
  comms::Reader<msg::Room> rooms(p);
  comms::Reader<msg::PersonPose> poses(p);
  msg::Room room{};
  msg::PersonPose pose{};
  bool have_room = false, have_pose = false;
  const auto deadline = std::chrono::steady_clock::now() + 2s;
  while ((!have_room || !have_pose) && std::chrono::steady_clock::now() < deadline) {
    while (rooms.take(room)) have_room = room.vertex_count >= 3;
    while (poses.take(pose)) have_pose = true;
    std::this_thread::sleep_for(20ms);
  }
  if (!have_room || !have_pose) {
    std::fprintf(stderr, "session: no room/person pose on DDS yet; ATL uses the default 7x5 m room\n");
    return pp::rectangular_room_scene(-3.5, -2.5, 3.5, 2.5, {0.0, 0.0}, 0.0);
  }
  const int n = static_cast<int>(std::min<std::uint32_t>(room.vertex_count, msg::kRoomMaxVertices));
  proxemics::Vec2 world[msg::kRoomMaxVertices];
  for (int i = 0; i < n; ++i) world[i] = {room.vertices[i].x, room.vertices[i].y};
  // The robot's pose is not part of an ATL scene: the sampler places it on each candidate ray.
  proxemics::Scene s = proxemics::scene_from_world({pose.x, pose.y, pose.yaw}, {pose.x, pose.y, pose.yaw},
                                                   proxemics::scene_room_from_world(world, n));
  return s;
}

std::unique_ptr<pp::BearingSampler> make_sampler(const SessionFlags& f, const comms::Participant& p) {
  if (f.sampler == "rs") return pp::make_random_sampler({}, f.seed);
  std::vector<proxemics::FeatureVector> dev;
  if (f.socnav1.empty()) {
    dev = pp::load_training_domain(f.training_domain);
  } else {
    const auto dataset = learn::load_socnav1(learn::resolve_socnav1_dir(f.socnav1));
    dev = learn::atl_training_domain(dataset);
  }
  pp::AtlSampler::Options o;
  o.seed = f.seed;
  return std::make_unique<pp::AtlSampler>(current_scene(p), std::move(dev), o);
}

void print_trial(const proxbase::session::SessionTrialReport& r) {
  std::printf("trial %2d/%d  bearing %+6.1f deg  %-12s", r.index + 1, r.planned,
              pp::rad_to_deg(r.bearing_rad), pp::to_string(r.source));
  if (r.stop_distance_m) {
    std::printf(" at %.3f m", *r.stop_distance_m);
  } else {
    std::printf("          ");
  }
  if (r.predicted_comfort_m) {
    std::printf("  model v%u: %.3f m", r.model_version.value_or(0), *r.predicted_comfort_m);
  }
  if (!r.object.empty()) {
    std::printf("  %s: %s", r.object.c_str(), r.answered ? r.answer.c_str() : "(no answer)");
  }
  std::printf("%s  [recorded #%lld]\n", r.reset_sent ? "  reset" : "",
              static_cast<long long>(r.trial_row));
  std::fflush(stdout);
}

// How far the robot's running model was from the person's own stops: what personalisation is
// meant to shrink.
void print_model_error(const std::vector<proxbase::session::SessionTrialReport>& trials) {
  std::vector<double> errors_cm;
  std::uint32_t version = 0;
  for (const auto& r : trials) {
    if (r.source != pp::StopSource::kPerson || !r.stop_distance_m || !r.predicted_comfort_m) continue;
    errors_cm.push_back(100.0 * std::abs(*r.predicted_comfort_m - *r.stop_distance_m));
    version = r.model_version.value_or(0);
  }
  if (errors_cm.empty()) return;
  std::sort(errors_cm.begin(), errors_cm.end());
  double sum = 0;
  for (double e : errors_cm) sum += e;
  const std::size_t n = errors_cm.size();
  const double median = 0.5 * (errors_cm[(n - 1) / 2] + errors_cm[n / 2]);
  std::printf("  the robot's model (version %u) vs the person's stops: mean %.1f cm, median %.1f cm "
              "off over %zu stops\n",
              version, sum / static_cast<double>(n), median, n);
}

int run_session_command(const SessionFlags& f) {
  if (f.sampler != "rs" && f.sampler != "atl") {
    std::fprintf(stderr, "session: --sampler must be rs or atl\n");
    return 2;
  }
  comms::use_default_config_if_unset();
  comms::Participant participant(f.dds.domain, tool_security(f.dds, "session"));
  auto sampler = make_sampler(f, participant);
  pp::PreferenceStore store(f.db);
  proxbase::session::SessionOptions o;
  o.person = f.person;
  o.trials = f.trials;
  o.start_distance_m = f.start_distance_m;
  o.speed_mps = f.speed_mps;
  o.stop_timeout = std::chrono::milliseconds(static_cast<long>(f.stop_timeout_s * 1000));
  o.answer_timeout = std::chrono::milliseconds(static_cast<long>(f.answer_timeout_s * 1000));
  o.seed = f.seed;
  o.cancel = &g_cancel;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::printf("session: person %s, sampler %s, %d trials, store %s, DDS domain %u\n",
              f.person.c_str(), sampler->name().c_str(), f.trials, f.db.c_str(), f.dds.domain);
  std::fflush(stdout);
  const auto result = proxbase::session::run_session(participant, store, *sampler,
                                      pp::load_question_set(f.questions), o, print_trial);
  std::printf("session %lld %s: %zu trials recorded, %d person stops\n",
              static_cast<long long>(result.session_id), result.end_reason.c_str(),
              result.trials.size(), result.person_stops);
  print_model_error(result.trials);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  return result.end_reason == "base_fault" ? 3 : 0;
}

const CommandRegistrar kRegistrar([](CLI::App& root) {
  auto f = std::make_shared<SessionFlags>();
  auto* cmd = root.add_subcommand("session", "run a preference session against the daemon (DDS)");
  cmd->add_option("--person", f->person, "person id (created in the store if new)")->required();
  cmd->add_option("--sampler", f->sampler, "bearing sampler: atl or rs")
      ->check(CLI::IsMember({"atl", "rs"}))
      ->capture_default_str();
  cmd->add_option("--trials", f->trials, "approach trials")->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--db", f->db, "preference store (SQLite)")->capture_default_str();
  add_dds_flags(cmd, f->dds, "companion");
  cmd->add_option("--answer-timeout", f->answer_timeout_s, "s to wait for the dialogue answer")
      ->capture_default_str();
  cmd->add_option("--stop-timeout", f->stop_timeout_s, "s to wait for the stop of an approach")
      ->capture_default_str();
  cmd->add_option("--start-distance", f->start_distance_m, "m, approach start distance")
      ->capture_default_str();
  cmd->add_option("--speed", f->speed_mps, "m/s, approach speed")->capture_default_str();
  cmd->add_option("--seed", f->seed, "sampler / dialogue seed")->capture_default_str();
  cmd->add_option("--questions", f->questions, "question set (JSON)")->capture_default_str();
  cmd->add_option("--socnav1", f->socnav1,
                  "SocNav1 directory: ATL's training domain from the data set instead of the file");
  cmd->add_option("--training-domain", f->training_domain,
                  "ATL's training domain (features of SocNav1's dev scenarios, CSV)")->capture_default_str();
  cmd->callback([f] { exit_code() = run_session_command(*f); });
});

}  // namespace
}  // namespace proxbase::app
