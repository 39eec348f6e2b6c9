// Client of proxbase_hil_sim's control socket (Unix stream, one text command per line, one reply
// line each; see sim_command.hpp). Used by the demo and tests to read the TRUE base pose and to
// inject faults.
#pragma once

#include <chrono>
#include <optional>
#include <string>

namespace proxbase::hil_sim {

struct TruePose {
  double x = 0.0;    // m, REP-103 world frame of the simulator (= the daemon's odometry frame)
  double y = 0.0;    // m
  double yaw = 0.0;  // rad
};

class SimControlClient {
 public:
  SimControlClient() = default;
  ~SimControlClient();
  SimControlClient(const SimControlClient&) = delete;
  SimControlClient& operator=(const SimControlClient&) = delete;

  // Retries until the socket accepts or the timeout passes; returns an error, empty on success.
  std::string connect(const std::string& path, std::chrono::milliseconds timeout);
  // Sends one command line and returns its reply line (nullopt on I/O error or timeout). The
  // simulator answers every line in order, so a reply arriving after its request timed out is
  // discarded rather than returned for the next request.
  std::optional<std::string> request(const std::string& line,
                                     std::chrono::milliseconds timeout = std::chrono::milliseconds(1000));
  std::optional<TruePose> pose();

 private:
  int fd_ = -1;
  std::string pending_;
  int unanswered_ = 0;  // requests that timed out whose reply line has not arrived yet
};

}  // namespace proxbase::hil_sim
