#include "proxbase/hil_sim/sim_control_client.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <thread>

#include <nlohmann/json.hpp>

namespace proxbase::hil_sim {

SimControlClient::~SimControlClient() {
  if (fd_ >= 0) ::close(fd_);
}

std::string SimControlClient::connect(const std::string& path, std::chrono::milliseconds timeout) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.size() >= sizeof addr.sun_path) return "control socket path too long: " + path;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::string last_error;
  do {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) return std::string("socket: ") + std::strerror(errno);
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0) return {};
    last_error = std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  } while (std::chrono::steady_clock::now() < deadline);
  return "cannot connect to the simulator's control socket " + path + ": " + last_error;
}

std::optional<std::string> SimControlClient::request(const std::string& line,
                                                     std::chrono::milliseconds timeout) {
  if (fd_ < 0) return std::nullopt;
  const std::string out = line + "\n";
  if (::send(fd_, out.data(), out.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(out.size())) {
    return std::nullopt;
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (const auto nl = pending_.find('\n'); nl != std::string::npos) {
      std::string reply = pending_.substr(0, nl);
      pending_.erase(0, nl + 1);
      if (unanswered_ > 0) {  // the late reply of a request that timed out: not ours
        --unanswered_;
        continue;
      }
      return reply;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      ++unanswered_;  // its reply may still come; skip it then
      return std::nullopt;
    }
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) {
      ++unanswered_;
      return std::nullopt;
    }
    char buf[4096];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) return std::nullopt;
    pending_.append(buf, static_cast<std::size_t>(n));
  }
}

std::optional<TruePose> SimControlClient::pose() {
  const auto reply = request("pose");
  if (!reply) return std::nullopt;
  const auto j = nlohmann::json::parse(*reply, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("pose")) return std::nullopt;
  const auto& p = j["pose"];
  return TruePose{p.value("x", 0.0), p.value("y", 0.0), p.value("yaw", 0.0)};
}

}  // namespace proxbase::hil_sim
