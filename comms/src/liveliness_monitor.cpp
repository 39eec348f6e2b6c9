#include "proxbase/comms/liveliness_monitor.hpp"

namespace proxbase::comms {

LivelinessMonitor::LivelinessMonitor() { status_.since = std::chrono::steady_clock::now(); }

LivelinessMonitor::Status LivelinessMonitor::status() const {
  const std::lock_guard lock(mutex_);
  return status_;
}

bool LivelinessMonitor::wait_for(State state, std::chrono::nanoseconds timeout) const {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return status_.state == state; });
}

void LivelinessMonitor::clear_deadline_missed() {
  const std::lock_guard lock(mutex_);
  status_.deadline_missed = false;
}

void LivelinessMonitor::enter(State state) {
  if (status_.state == state) {
    return;
  }
  status_.state = state;
  status_.since = std::chrono::steady_clock::now();
  if (state == State::kLost) {
    ++status_.lost_events;
  }
}

void LivelinessMonitor::on_liveliness_changed(const dds_liveliness_changed_status_t& s) {
  {
    const std::lock_guard lock(mutex_);
    status_.alive_writers = static_cast<std::int32_t>(s.alive_count);
    if (s.alive_count > 0) {
      enter(State::kAlive);
      status_.deadline_missed = false;
    } else if (status_.state == State::kAlive) {
      // alive_count fell to zero: the lease lapsed (not_alive_count up) or the writer vanished
      // (unmatched). Either way no stop source is watching any more.
      enter(State::kLost);
    }
  }
  changed_.notify_all();
}

void LivelinessMonitor::on_requested_deadline_missed(
    const dds_requested_deadline_missed_status_t& s) {
  {
    const std::lock_guard lock(mutex_);
    status_.deadline_missed_total = s.total_count;
    // Debounce: Cyclone repeats the miss every period while the writer stays silent.
    if (!status_.deadline_missed) {
      status_.deadline_missed = true;
    }
  }
  changed_.notify_all();
}

const char* to_string(LivelinessMonitor::State state) {
  switch (state) {
    case LivelinessMonitor::State::kNeverSeen: return "never seen";
    case LivelinessMonitor::State::kAlive: return "alive";
    case LivelinessMonitor::State::kLost: return "lost";
  }
  return "?";
}

}  // namespace proxbase::comms
