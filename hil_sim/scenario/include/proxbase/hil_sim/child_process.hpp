// A child process of the HIL scenarios (the drive simulator, the daemon): started with argv,
// its stdout+stderr read line by line on a thread (echoed with a prefix when verbose), killed
// and reaped on destruction so a failed demo never leaves processes behind.
#pragma once

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace proxbase::hil_sim {

class ChildProcess {
 public:
  ChildProcess() = default;
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // Returns an error message, empty on success.
  // A non-empty `log_path` also gets every line as it arrives (flushed per line, so it survives
  // a crash of either side), whatever `verbose` says.
  std::string start(const std::vector<std::string>& argv, std::string prefix, bool verbose,
                    const std::string& log_path = {});
  // Waits until a line containing `needle` was printed, the child exited, or the timeout passed.
  bool wait_for_line(const std::string& needle, std::chrono::milliseconds timeout);
  bool running();
  // SIGTERM, then SIGKILL after grace; returns the exit status as in waitpid (or -1).
  int stop(std::chrono::milliseconds grace = std::chrono::milliseconds(3000));
  std::vector<std::string> lines();  // everything printed so far
  pid_t pid() const { return pid_; }

 private:
  void read_loop(int fd);

  pid_t pid_ = -1;
  int status_ = -1;
  bool reaped_ = false;
  std::string prefix_;
  bool verbose_ = false;
  std::FILE* log_ = nullptr;  // reader thread only, after start()
  std::thread reader_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::string> lines_;
  bool eof_ = false;
};

// Path of an executable built beside this one (build/app/proxbase -> build/<dir>/<name>; from a
// test binary, build/tests/<module>/ -> build/<dir>/<name>), or
// `name` itself (found on PATH) when it is not there.
std::string sibling_executable(const std::string& dir, const std::string& name);

}  // namespace proxbase::hil_sim
