// Publish -> receive latency of a Stop on the host loopback (prints figures; not a test).
// Usage: dds_latency_bench [samples=2000] [rate_hz=1000] [domain=random]
// Two modes in one run: writer and reader in separate PROCESSES (forked before any DDS entity
// exists, so through the loopback network stack as on the robot), then in one process (Cyclone
// delivers locally, no network). Latency = receiver's CLOCK_MONOTONIC minus the writer's, carried
// in the sample's stamp (both processes share the clock).
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <thread>
#include <vector>

#include "proxbase/comms/config.hpp"
#include "proxbase/comms/endpoint.hpp"

using namespace proxbase::comms;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

std::int64_t mono_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

// Deep history so that no sample is dropped at 1 kHz (docs/design.md §7).
QosProfile bench_qos() {
  QosProfile q = qos::stop();
  q.history_depth = 1024;
  return q;
}

void receive_and_report(Reader<msg::Stop>& reader, int samples, const char* what) {
  std::vector<double> latency_us;
  latency_us.reserve(static_cast<std::size_t>(samples));
  msg::Stop s{};
  while (latency_us.size() < static_cast<std::size_t>(samples) && reader.wait(2s)) {
    while (reader.take(s)) {
      latency_us.push_back(static_cast<double>(mono_ns() - to_nanoseconds(s.stamp)) / 1e3);
    }
  }
  if (latency_us.empty()) {
    std::printf("%-28s nothing received\n", what);
    return;
  }
  std::sort(latency_us.begin(), latency_us.end());
  const auto pct = [&](double p) {
    return latency_us[static_cast<std::size_t>(p * static_cast<double>(latency_us.size() - 1))];
  };
  std::printf("%-28s received %5zu/%d  median %7.1f us  p99 %7.1f us  max %8.1f us\n", what,
              latency_us.size(), samples, pct(0.5), pct(0.99), latency_us.back());
  std::fflush(stdout);
}

void publish(Writer<msg::Stop>& writer, int samples, int rate_hz) {
  const auto period = std::chrono::nanoseconds(1'000'000'000 / rate_hz);
  auto next = Clock::now();
  for (int i = 0; i < samples; ++i) {
    msg::Stop s{};
    s.sequence_number = static_cast<std::uint32_t>(i);
    s.stamp = to_time(mono_ns());
    writer.write(s);
    next += period;
    std::this_thread::sleep_until(next);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int samples = argc > 1 ? std::atoi(argv[1]) : 2000;
  const int rate_hz = argc > 2 ? std::atoi(argv[2]) : 1000;
  const auto domain = static_cast<std::uint32_t>(argc > 3 ? std::atoi(argv[3])
                                                          : 1 + std::random_device{}() % 230);
  use_default_config_if_unset();
  std::printf("DDS Stop publish->receive on loopback, %d Hz, domain %u\n", rate_hz, domain);
  std::fflush(stdout);

  const pid_t child = fork();
  if (child == 0) {
    Participant sub(domain, insecure());
    Reader<msg::Stop> reader(sub, bench_qos(), "bench/latency");
    receive_and_report(reader, samples, "two processes (network):");
    _exit(0);
  }
  {
    Participant pub(domain, insecure());
    Writer<msg::Stop> writer(pub, bench_qos(), "bench/latency");
    if (!writer.wait_for_readers(1, 10s)) {
      std::fprintf(stderr, "no match with the child\n");
      return 1;
    }
    std::this_thread::sleep_for(200ms);
    publish(writer, samples, rate_hz);
    int status = 0;
    waitpid(child, &status, 0);
  }
  {
    Participant pub(domain, insecure());
    Participant sub(domain, insecure());
    Writer<msg::Stop> writer(pub, bench_qos(), "bench/latency_local");
    Reader<msg::Stop> reader(sub, bench_qos(), "bench/latency_local");
    writer.wait_for_readers(1, 10s);
    std::thread rx([&] { receive_and_report(reader, samples, "one process (local):"); });
    publish(writer, samples, rate_hz);
    rx.join();
  }
  return 0;
}
