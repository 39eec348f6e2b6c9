// Publish -> receive latency of a Stop on the host loopback (prints figures; not a test).
// Usage: dds_latency_bench [samples=2000] [rate_hz=1000] [domain=random]
// One process, two participants (so the sample goes through the loopback network stack the way a
// separate process's would, not Cyclone's intra-participant shortcut).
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

int main(int argc, char** argv) {
  const int samples = argc > 1 ? std::atoi(argv[1]) : 2000;
  const int rate_hz = argc > 2 ? std::atoi(argv[2]) : 1000;
  const auto domain = static_cast<std::uint32_t>(argc > 3 ? std::atoi(argv[3])
                                                          : 1 + std::random_device{}() % 230);
  use_default_config_if_unset();
  Participant pub_side(domain);
  Participant sub_side(domain);
  // Deep history so that no sample is dropped at 1 kHz (DESIGN §7).
  QosProfile q = qos::stop();
  q.history_depth = 1024;
  Writer<msg::Stop> writer(pub_side, q);
  Reader<msg::Stop> reader(sub_side, q);
  if (!writer.wait_for_readers(1, 10s)) {
    std::fprintf(stderr, "no match\n");
    return 1;
  }
  std::this_thread::sleep_for(200ms);

  std::vector<Clock::time_point> sent(static_cast<std::size_t>(samples));
  std::vector<double> latency_us;
  latency_us.reserve(sent.size());
  std::thread rx([&] {
    msg::Stop s{};
    while (latency_us.size() < sent.size()) {
      if (!reader.wait(1s)) {
        break;
      }
      while (reader.take(s)) {
        const auto now = Clock::now();
        latency_us.push_back(
            std::chrono::duration<double, std::micro>(now - sent[s.sequence_number]).count());
      }
    }
  });
  const auto period = std::chrono::nanoseconds(1'000'000'000 / rate_hz);
  auto next = Clock::now();
  for (int i = 0; i < samples; ++i) {
    msg::Stop s{};
    s.sequence_number = static_cast<std::uint32_t>(i);
    sent[static_cast<std::size_t>(i)] = Clock::now();
    writer.write(s);
    next += period;
    std::this_thread::sleep_until(next);
  }
  rx.join();
  std::sort(latency_us.begin(), latency_us.end());
  const auto pct = [&](double p) {
    return latency_us[static_cast<std::size_t>(p * static_cast<double>(latency_us.size() - 1))];
  };
  if (latency_us.empty()) {
    std::fprintf(stderr, "nothing received\n");
    return 1;
  }
  std::printf("DDS Stop publish->receive, loopback, %d Hz, domain %u: received %zu/%d\n",
              rate_hz, domain, latency_us.size(), samples);
  std::printf("  median %.1f us  p99 %.1f us  max %.1f us\n", pct(0.5), pct(0.99),
              latency_us.back());
  return 0;
}
