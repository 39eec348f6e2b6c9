// proxbase-companion: the person's side of the robot, a non-RT service beside the daemon. One
// DDS participant (the `companion` identity) on one side, the tablet app over HTTPS + WebSocket
// (web_server.hpp) on the other:
//   - Stop from any browser on the page, paired or not, never refused: a DDS Stop at once;
//   - a paired tablet (pairing.hpp) picks the person, starts a preference session in the
//     physical condition (session::run_session: the base drives) or the virtual one
//     (session::run_virtual_session: the base stays still, the tablet shows the robot), answers
//     the dialogue, fills the SUS, resets the base, asks for the comfort picture;
//   - the fail-safe link: the companion is the stop publisher the daemon's dead-man watches, and
//     during an approach it stops the base itself when the tablet that started the session goes
//     quiet for link_timeout_s or closes its page; the app is told why when it reconnects.
// Threads (companion/README.md, "The Stop path"): the web server's I/O thread receives, checks
// (messages.hpp), publishes and acks every Stop, renews the Stop writer's liveliness and watches
// the link, and waits on nothing; a worker thread does the rest of every message (pairing, the
// store, the comfort picture); the session thread runs a session or a personalisation; run()'s
// thread polls DDS and sends the 10 Hz state.
// Messages (JSON, one object per WebSocket message) are listed in companion/README.md.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "proxbase/companion/web_server.hpp"

namespace proxbase::companion {

struct CompanionOptions {
  std::string config_path;               // robot.yaml: dds.*, model search settings
  std::vector<std::string> overrides;    // key=value, as the daemon's --set
  std::string identity = "companion";    // participant of the robot's PKI
  std::optional<std::uint32_t> domain;   // default: the configuration's dds.domain
  WebServerOptions web;                  // cert/key default to <state_dir>/tls/
  std::filesystem::path state_dir;       // pairing.json, tls/
  std::filesystem::path store_path;      // the preference store (SQLite)
  std::filesystem::path questions_path;  // data/questions.json
  std::filesystem::path general_model;   // the general model, for the comfort picture
  std::filesystem::path training_domain; // ATL's training domain (data/atl_training_domain.csv)
  std::filesystem::path model_out;       // where "personalise" writes (the daemon's model.path); empty = off
  double link_timeout_s = 1.0;           // s of silence from the session's tablet mid-approach
  double start_distance_m = 2.0;         // m
  double speed_mps = 0.33;               // m/s
  double min_distance_m = 0.45;          // m, the approach's own floor (never below the daemon's)
  // Called from the I/O thread each time it proves itself alive (every Stop lease / 4): where
  // proxbase-companion pets systemd's watchdog. Must not block.
  std::function<void()> on_alive;
};

// Makes <state_dir>/tls/{cert.pem,key.pem} when either is missing (self-signed, for the host's
// name, name.local, localhost and the given addresses; "0.0.0.0" stands for every IPv4 address
// the host has now); returns the two paths.
std::pair<std::string, std::string> ensure_tls_certificate(const std::filesystem::path& state_dir,
                                                           const std::vector<std::string>& addresses);
std::vector<std::string> host_ipv4_addresses();  // the host's non-loopback IPv4 addresses

class Companion {
 public:
  // Joins DDS, opens the store and the pairing file, starts the web server. Throws (naming the
  // file or key) on any of them failing.
  explicit Companion(CompanionOptions options);
  ~Companion();
  Companion(const Companion&) = delete;
  Companion& operator=(const Companion&) = delete;

  unsigned short port() const noexcept;
  WebServerStats web_stats() const;
  // Tests: runs fn on the I/O thread (the Stop path's) or on the worker (everything else), to
  // wedge one of them and show what the other still does.
  void run_on_io_thread_for_testing(std::function<void()> fn);
  void run_on_worker_for_testing(std::function<void()> fn);
  // Runs until *stop (polls DDS, the link watchdog). Returns 0.
  int run(const std::atomic<bool>& stop);

  class Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// An SVG drawing of text as a QR code (libqrencode), for `proxbase-companion pair`.
std::string qr_svg(const std::string& text);

}  // namespace proxbase::companion
