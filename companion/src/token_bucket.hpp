// A token bucket: `per_second` tokens a second, at most `burst` saved, full at the start. The
// companion's one rate limiter: new connections per address, messages read per connection
// (web_server.cpp), requests per client (companion.cpp). Not thread-safe: each bucket belongs to
// one thread.
#pragma once

#include <algorithm>
#include <chrono>

namespace proxbase::companion {

class TokenBucket {
 public:
  using Clock = std::chrono::steady_clock;

  TokenBucket(double per_second, double burst, Clock::time_point now = Clock::now()) noexcept
      : rate_(per_second), burst_(burst), tokens_(burst), at_(now) {}

  // Refills for the time since the last call, then takes one token if there is one.
  bool take(Clock::time_point now = Clock::now()) noexcept {
    tokens_ = std::min(burst_, tokens_ + rate_ * std::chrono::duration<double>(now - at_).count());
    at_ = now;
    if (tokens_ < 1.0) return false;
    tokens_ -= 1.0;
    return true;
  }
  // How long until one token is there (after a take() that found none).
  Clock::duration until_one() const noexcept {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>((1.0 - tokens_) / rate_));
  }

 private:
  double rate_, burst_, tokens_;
  Clock::time_point at_;
};

}  // namespace proxbase::companion
