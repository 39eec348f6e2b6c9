// What DDS Security costs (prints figures; not a test): Stop and BaseState publish -> receive
// latency between two processes on the host loopback, with security off and on in one run, and
// the time from creating a participant to its first match (with security: the authentication
// handshake and the key exchange), which is what it adds to the daemon's start.
// Usage: dds_security_bench [samples=1000] [rate_hz=200] [rounds=3]
// Off and on alternate `rounds` times (the machine's load drifts); the table gives the median
// over the rounds of each round's median / p99.
// Security on: a throw-away PKI (test_pki.hpp); Stop goes companion -> daemon, BaseState
// daemon -> observer, on the real topics with their QoS, so the governance's protection of each
// (Stop signed, every RTPS message signed, discovery encrypted) is what is measured.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "proxbase/comms/config.hpp"
#include "proxbase/comms/endpoint.hpp"
#include "test_pki.hpp"

using namespace proxbase::comms;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

std::int64_t mono_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

struct Stats {
  double median_us = 0, p99_us = 0;
  int received = 0;
};

Stats summarise(std::vector<double> v) {
  Stats s;
  s.received = static_cast<int>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.median_us = v[v.size() / 2];
  s.p99_us = v[static_cast<std::size_t>(0.99 * static_cast<double>(v.size() - 1))];
  return s;
}

SecuritySettings as(bool secure, const char* identity) {
  return secure ? SecuritySettings{true, proxbase::testing::test_pki(), identity} : insecure();
}

// Receives `samples` of T in a child process, reports its Stats through `fd`.
template <class T>
void child_receive(std::uint32_t domain, bool secure, const char* identity, int samples, int fd) {
  Participant p(domain, as(secure, identity));
  Reader<T> reader(p);
  std::vector<double> latency;
  T s{};
  const auto deadline = Clock::now() + 60s;
  while (static_cast<int>(latency.size()) < samples && Clock::now() < deadline) {
    reader.wait(200ms);
    while (reader.take(s)) latency.push_back(static_cast<double>(mono_ns() - to_nanoseconds(s.stamp)) / 1e3);
  }
  const Stats st = summarise(latency);
  if (write(fd, &st, sizeof st) != static_cast<ssize_t>(sizeof st)) _exit(1);
  _exit(0);
}

struct Phase {
  Stats rx;
  double match_ms = 0;
};

template <class T>
Phase run_phase(std::uint32_t domain, bool secure, const char* writer_id, const char* reader_id,
                int samples, int rate_hz) {
  int fds[2];
  if (pipe(fds) != 0) std::exit(1);
  const pid_t child = fork();
  if (child == 0) {
    close(fds[0]);
    child_receive<T>(domain, secure, reader_id, samples, fds[1]);
  }
  close(fds[1]);
  Phase phase;
  {
    const auto t0 = Clock::now();
    Participant p(domain, as(secure, writer_id));
    Writer<T> writer(p);
    if (!writer.wait_for_readers(1, 30s)) std::fprintf(stderr, "no match\n");
    phase.match_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    std::this_thread::sleep_for(300ms);
    const auto period = std::chrono::nanoseconds(1'000'000'000 / rate_hz);
    auto next = Clock::now();
    for (int i = 0; i < samples + 20; ++i) {
      T s{};
      s.stamp = to_time(mono_ns());
      writer.write(s);
      next += period;
      std::this_thread::sleep_until(next);
    }
    if (read(fds[0], &phase.rx, sizeof phase.rx) != static_cast<ssize_t>(sizeof phase.rx)) {
      std::fprintf(stderr, "child reported nothing\n");
    }
  }
  close(fds[0]);
  int status = 0;
  waitpid(child, &status, 0);
  return phase;
}

}  // namespace

int main(int argc, char** argv) {
  const int samples = argc > 1 ? std::atoi(argv[1]) : 1000;
  const int rate_hz = argc > 2 ? std::atoi(argv[2]) : 200;
  const int rounds = std::max(1, argc > 3 ? std::atoi(argv[3]) : 3);
  use_default_config_if_unset();
  proxbase::testing::test_pki();  // made before any fork
  const auto domain = static_cast<std::uint32_t>(1 + std::random_device{}() % 230);
  std::printf("DDS Security cost, two processes on loopback, %d samples at %d Hz, %d rounds, "
              "domain %u\n", samples, rate_hz, rounds, domain);
  std::vector<Phase> stops[2], states[2];
  for (int round = 0; round < rounds; ++round) {
    for (int secure = 0; secure < 2; ++secure) {
      stops[secure].push_back(run_phase<msg::Stop>(domain, secure, "companion", "daemon", samples, rate_hz));
      states[secure].push_back(run_phase<msg::BaseState>(domain, secure, "daemon", "observer", samples, rate_hz));
    }
  }
  const auto median_of = [](const std::vector<Phase>& v, auto field) {
    std::vector<double> x;
    for (const auto& p : v) x.push_back(field(p));
    std::sort(x.begin(), x.end());
    return x[x.size() / 2];
  };
  Phase stop[2], state[2];
  for (int s = 0; s < 2; ++s) {
    stop[s].rx.median_us = median_of(stops[s], [](const Phase& p) { return p.rx.median_us; });
    stop[s].rx.p99_us = median_of(stops[s], [](const Phase& p) { return p.rx.p99_us; });
    stop[s].match_ms = median_of(stops[s], [](const Phase& p) { return p.match_ms; });
    stop[s].rx.received = static_cast<int>(median_of(stops[s], [](const Phase& p) { return p.rx.received; }));
    state[s].rx.median_us = median_of(states[s], [](const Phase& p) { return p.rx.median_us; });
    state[s].rx.p99_us = median_of(states[s], [](const Phase& p) { return p.rx.p99_us; });
    state[s].rx.received = static_cast<int>(median_of(states[s], [](const Phase& p) { return p.rx.received; }));
  }
  std::printf("\n| figure | security off | security on | on / off |\n|---|---|---|---|\n");
  const auto row = [](const char* what, double off, double on) {
    std::printf("| %s | %.1f | %.1f | %.2f |\n", what, off, on, off > 0 ? on / off : 0.0);
  };
  row("Stop latency median (us)", stop[0].rx.median_us, stop[1].rx.median_us);
  row("Stop latency p99 (us)", stop[0].rx.p99_us, stop[1].rx.p99_us);
  row("BaseState latency median (us)", state[0].rx.median_us, state[1].rx.median_us);
  row("BaseState latency p99 (us)", state[0].rx.p99_us, state[1].rx.p99_us);
  row("participant created -> first match (ms)", stop[0].match_ms, stop[1].match_ms);
  std::printf("| samples received (Stop, BaseState) | %d, %d | %d, %d | |\n", stop[0].rx.received,
              state[0].rx.received, stop[1].rx.received, state[1].rx.received);
  return 0;
}
