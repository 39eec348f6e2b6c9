// The one clock of the project and its time type: CLOCK_MONOTONIC in nanoseconds, as this
// process reads it (never a sender's stamp). RT-safe: clock_gettime on CLOCK_MONOTONIC is a vDSO
// call, no system call, no allocation.
#pragma once

#include <time.h>

#include <chrono>
#include <cstdint>

namespace proxbase {

using TimeNs = std::int64_t;  // CLOCK_MONOTONIC, ns

inline constexpr TimeNs kNsPerSecond = 1'000'000'000;
inline constexpr double ns_to_s(TimeNs ns) noexcept { return static_cast<double>(ns) * 1e-9; }
inline constexpr TimeNs s_to_ns(double s) noexcept { return static_cast<TimeNs>(s * 1e9); }
template <class Rep, class Period>
constexpr TimeNs to_ns(std::chrono::duration<Rep, Period> d) noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(d).count();
}

inline TimeNs monotonic_now() noexcept {  // RT
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

}  // namespace proxbase
