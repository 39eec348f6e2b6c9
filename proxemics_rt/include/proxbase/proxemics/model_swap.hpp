// Hot swap of the proxemics model under a running control loop (docs/design.md §5): two engines, the
// RT side reads the current one, publish() loads the idle one and flips atomically.
//
// Protocol (ingress/egress counters, RCU-like; readers wait-free, one atomic RMW each way):
//   state_ = (ingress count << 1) | current index. acquire(): s = state_.fetch_add(2) pins
//   buffer s & 1 and counts the reader against the current period. release: egress_[i] += 1.
//   publish(): load the idle buffer (never pinned: the previous publish waited it out),
//   old = state_.exchange(idle) flips and starts a new period, then waits (non-RT, sleeping)
//   until egress_[old & 1] == old >> 1, i.e. every reader of the old buffer has let go; only then
//   may a later publish overwrite it. Publishers are serialised by a mutex (non-RT side only).
// A reader that never releases blocks the next publish (not the RT side): hold a Handle for
// one cycle at most.
// Each buffer carries its owner's label beside the engine ("general", or the person whose own
// model it is), written with the engine while the buffer is idle, so a Handle's owner() is
// always the label of the engine it pins (ComfortRadius.model_owner says whose model answered).
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

#include "proxbase/proxemics/engine.hpp"

namespace proxbase::proxemics {

template <class EngineT = DefaultEngine>
class ModelSwap {
 public:
  // RAII pin of the engine current at acquire(); move-only, RT-safe.
  class Handle {
   public:
    Handle(Handle&& other) noexcept : owner_(other.owner_), index_(other.index_) {
      other.owner_ = nullptr;
    }
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;
    Handle& operator=(Handle&&) = delete;
    ~Handle() {
      if (owner_) owner_->egress_[index_].fetch_add(1, std::memory_order_release);
    }
    const EngineT& operator*() const noexcept { return *owner_->engines_[index_]; }
    const EngineT* operator->() const noexcept { return owner_->engines_[index_].get(); }
    // NUL-terminated label of the pinned engine's model ("" before the first publish).
    const char* label() const noexcept { return owner_->labels_[index_].data(); }

   private:
    friend class ModelSwap;
    Handle(const ModelSwap* owner, unsigned index) noexcept : owner_(owner), index_(index) {}
    const ModelSwap* owner_;
    unsigned index_;
  };

  // Non-RT (allocates both engines). Until the first publish, acquire() gives an engine with
  // loaded() == false, whose predictions are not ok (callers fall back to "don't approach").
  ModelSwap() : engines_{std::make_unique<EngineT>(), std::make_unique<EngineT>()} {}
  ModelSwap(const ModelSwap&) = delete;
  ModelSwap& operator=(const ModelSwap&) = delete;

  // Non-RT, thread-safe. Loads `model` into the idle engine and makes it current; false (and
  // nothing changes for readers) when the engine refuses the model.
  // `label` (truncated to kLabelSize - 1 bytes) names whose model it is.
  static constexpr std::size_t kLabelSize = 32;
  bool publish(const ModelData& model, std::string* error = nullptr,
               std::string_view label = "general") {
    std::lock_guard<std::mutex> lock(publish_mutex_);
    const unsigned idle = 1u - static_cast<unsigned>(state_.load(std::memory_order_acquire) & 1u);
    if (!engines_[idle]->load(model, error)) return false;
    auto& l = labels_[idle];
    l.fill('\0');
    label.copy(l.data(), std::min(label.size(), kLabelSize - 1));
    const std::uint64_t old = state_.exchange(idle, std::memory_order_acq_rel);
    const unsigned old_index = static_cast<unsigned>(old & 1u);
    const std::uint64_t readers = old >> 1;
    while (egress_[old_index].load(std::memory_order_acquire) != readers) {
      std::this_thread::sleep_for(std::chrono::microseconds(50));
    }
    egress_[old_index].store(0, std::memory_order_relaxed);
    version_.store(model.model_version_id, std::memory_order_release);
    publish_count_.fetch_add(1, std::memory_order_release);
    return true;
  }

  // RT, wait-free, no allocation.
  Handle acquire() const noexcept {
    const std::uint64_t s = state_.fetch_add(2, std::memory_order_acq_rel);
    return Handle(this, static_cast<unsigned>(s & 1u));
  }

  // model_version_id of the last successful publish (0 before any); any thread.
  std::uint32_t version() const noexcept { return version_.load(std::memory_order_acquire); }
  std::uint64_t publish_count() const noexcept {
    return publish_count_.load(std::memory_order_acquire);
  }

 private:
  std::unique_ptr<EngineT> engines_[2];
  std::array<std::array<char, kLabelSize>, 2> labels_{};
  mutable std::atomic<std::uint64_t> state_{0};
  mutable std::atomic<std::uint64_t> egress_[2] = {0, 0};
  std::atomic<std::uint32_t> version_{0};
  std::atomic<std::uint64_t> publish_count_{0};
  std::mutex publish_mutex_;
};

}  // namespace proxbase::proxemics
