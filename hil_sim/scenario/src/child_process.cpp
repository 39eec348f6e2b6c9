#include "proxbase/hil_sim/child_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace proxbase::hil_sim {

ChildProcess::~ChildProcess() { stop(std::chrono::milliseconds(1000)); }

std::string ChildProcess::start(const std::vector<std::string>& argv, std::string prefix,
                                bool verbose, const std::string& log_path) {
  prefix_ = std::move(prefix);
  verbose_ = verbose;
  if (!log_path.empty()) {
    log_ = std::fopen(log_path.c_str(), "we");
    if (log_ == nullptr) return "log " + log_path + ": " + std::strerror(errno);
  }
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) return std::string("pipe: ") + std::strerror(errno);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_ = ::fork();
  if (pid_ < 0) return std::string("fork: ") + std::strerror(errno);
  if (pid_ == 0) {
    ::dup2(pipe_fds[1], STDOUT_FILENO);
    ::dup2(pipe_fds[1], STDERR_FILENO);
    ::execvp(args[0], args.data());
    std::fprintf(stderr, "exec %s: %s\n", args[0], std::strerror(errno));
    ::_exit(127);
  }
  ::close(pipe_fds[1]);
  reader_ = std::thread([this, fd = pipe_fds[0]] { read_loop(fd); });
  return {};
}

void ChildProcess::read_loop(int fd) {
  std::string pending;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    pending.append(buf, static_cast<std::size_t>(n));
    for (std::size_t nl; (nl = pending.find('\n')) != std::string::npos;) {
      std::string line = pending.substr(0, nl);
      pending.erase(0, nl + 1);
      if (verbose_) std::fprintf(stderr, "%s%s\n", prefix_.c_str(), line.c_str());
      if (log_ != nullptr) {
        std::fprintf(log_, "%s\n", line.c_str());
        std::fflush(log_);
      }
      std::lock_guard lock(mutex_);
      lines_.push_back(std::move(line));
      changed_.notify_all();
    }
  }
  ::close(fd);
  if (log_ != nullptr) {
    if (!pending.empty()) std::fprintf(log_, "%s\n", pending.c_str());
    std::fclose(log_);
    log_ = nullptr;
  }
  std::lock_guard lock(mutex_);
  if (!pending.empty()) lines_.push_back(pending);
  eof_ = true;
  changed_.notify_all();
}

bool ChildProcess::wait_for_line(const std::string& needle, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  std::size_t checked = 0;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    for (; checked < lines_.size(); ++checked) {
      if (lines_[checked].find(needle) != std::string::npos) return true;
    }
    if (eof_) return false;
    if (changed_.wait_until(lock, deadline) == std::cv_status::timeout) return false;
  }
}

bool ChildProcess::running() {
  if (pid_ <= 0 || reaped_) return false;
  if (::waitpid(pid_, &status_, WNOHANG) == pid_) reaped_ = true;
  return !reaped_;
}

int ChildProcess::stop(std::chrono::milliseconds grace) {
  if (pid_ > 0 && !reaped_) {
    ::kill(pid_, SIGTERM);
    const auto deadline = std::chrono::steady_clock::now() + grace;
    while (running() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (running()) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &status_, 0);
      reaped_ = true;
    }
  }
  if (reader_.joinable()) reader_.join();
  if (log_ != nullptr) {  // no reader ever ran (start failed after opening it)
    std::fclose(log_);
    log_ = nullptr;
  }
  return reaped_ ? status_ : -1;
}

std::vector<std::string> ChildProcess::lines() {
  std::lock_guard lock(mutex_);
  return lines_;
}

std::string sibling_executable(const std::string& dir, const std::string& name) {
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    // build/<module>/<exe> beside build/<dir>/<name>; from a test (build/tests/<module>/) one
    // level further up.
    auto root = self.parent_path().parent_path();
    for (int up = 0; up < 2 && !root.empty(); ++up, root = root.parent_path()) {
      const auto candidate = root / dir / name;
      if (std::filesystem::exists(candidate)) return candidate.string();
    }
  }
  return name;
}

}  // namespace proxbase::hil_sim
