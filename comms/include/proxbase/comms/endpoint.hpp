// Typed DDS writers and readers: Writer<T> / Reader<T> for the proxbase message types (types.hpp),
// with topic name and QoS from TopicTraits<T> unless overridden (tests use unique topic names).
// Not for the RT thread: hand samples over through mailbox.hpp instead.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

#include <dds/dds.h>

#include "proxbase/comms/participant.hpp"
#include "proxbase/comms/qos.hpp"
#include "proxbase/comms/topic_traits.hpp"

namespace proxbase::comms {

// Status callbacks of a reader. They run on a Cyclone thread: keep them short, never block.
class ReaderListener {
 public:
  virtual ~ReaderListener() = default;
  virtual void on_liveliness_changed(const dds_liveliness_changed_status_t& /*status*/) {}
  virtual void on_requested_deadline_missed(
      const dds_requested_deadline_missed_status_t& /*status*/) {}
};

struct SampleInfo {
  std::int64_t source_timestamp_ns = 0;  // sender's clock (CLOCK_REALTIME); never for staleness
  dds_instance_handle_t publication_handle = 0;  // which writer sent it
};

// Converts a profile to a new Cyclone QoS object (caller deletes it with dds_delete_qos).
dds_qos_t* make_dds_qos(const QosProfile& profile);

namespace detail {
// Untyped core shared by all Writer<T> instantiations.
class WriterCore {
 public:
  WriterCore(const Participant& participant, const dds_topic_descriptor_t* descriptor,
             std::string_view topic_name, const QosProfile& qos);
  bool write(const void* sample) noexcept;
  bool assert_liveliness() noexcept;
  std::int32_t matched_readers() const noexcept;
  bool wait_for_readers(std::int32_t count, std::chrono::nanoseconds timeout) const noexcept;
  dds_entity_t handle() const { return writer_.get(); }

 private:
  Entity topic_;
  Entity writer_;  // destroyed before topic_
};

class ReaderCore {
 public:
  ReaderCore(const Participant& participant, const dds_topic_descriptor_t* descriptor,
             std::string_view topic_name, const QosProfile& qos, ReaderListener* listener);
  ~ReaderCore();
  ReaderCore(ReaderCore&&) = delete;
  ReaderCore& operator=(ReaderCore&&) = delete;
  bool take(void* sample, SampleInfo* info) noexcept;
  bool wait(std::chrono::nanoseconds timeout) const noexcept;
  std::int32_t matched_writers() const noexcept;
  dds_entity_t handle() const { return reader_.get(); }
  dds_entity_t read_condition() const { return read_condition_.get(); }

 private:
  Entity topic_;
  Entity reader_;
  Entity read_condition_;
  Entity waitset_;
  dds_listener_t* listener_ = nullptr;
};
}  // namespace detail

template <class T>
class Writer {
 public:
  explicit Writer(const Participant& participant, const QosProfile& qos = TopicTraits<T>::qos(),
                  std::string_view topic_name = TopicTraits<T>::kName)
      : core_(participant, TopicTraits<T>::descriptor(), topic_name, qos) {}

  // Publishes one sample; false if Cyclone refused it (the reason is not thrown: callers on a
  // comms loop count failures instead). Does not block with keep-last history.
  bool write(const T& sample) noexcept { return core_.write(&sample); }
  // Renews a MANUAL_BY_TOPIC liveliness lease (writing a sample renews it too).
  bool assert_liveliness() noexcept { return core_.assert_liveliness(); }
  std::int32_t matched_readers() const noexcept { return core_.matched_readers(); }
  // Polls until at least `count` readers matched (tests, tools). False on timeout.
  bool wait_for_readers(std::int32_t count, std::chrono::nanoseconds timeout) const noexcept {
    return core_.wait_for_readers(count, timeout);
  }
  dds_entity_t handle() const { return core_.handle(); }

 private:
  detail::WriterCore core_;
};

template <class T>
class Reader {
 public:
  // listener (optional) must outlive the reader; its callbacks stop before ~Reader returns.
  explicit Reader(const Participant& participant, const QosProfile& qos = TopicTraits<T>::qos(),
                  std::string_view topic_name = TopicTraits<T>::kName,
                  ReaderListener* listener = nullptr)
      : core_(participant, TopicTraits<T>::descriptor(), topic_name, qos, listener) {}

  // Takes the oldest unread valid sample into `out` (no allocation: the types are fixed-size).
  // False when there is none.
  bool take(T& out, SampleInfo* info = nullptr) noexcept { return core_.take(&out, info); }
  // Blocks up to `timeout` until a sample is available; true if one is.
  bool wait(std::chrono::nanoseconds timeout) const noexcept { return core_.wait(timeout); }
  std::int32_t matched_writers() const noexcept { return core_.matched_writers(); }
  dds_entity_t handle() const { return core_.handle(); }
  // "has unread samples" condition, for WaitSet::attach.
  dds_entity_t read_condition() const { return core_.read_condition(); }

 private:
  detail::ReaderCore core_;
};

// One wait for many readers (the daemon's comms thread):
//   WaitSet ws(dds); ws.attach(stops); ws.attach(poses);
//   while (running) { ws.wait(10ms); while (stops.take(s)) ...; while (poses.take(p)) ...; }
// wake() (any thread) makes a blocked wait() return, e.g. for shutdown.
class WaitSet {
 public:
  explicit WaitSet(const Participant& participant);
  template <class T>
  void attach(const Reader<T>& reader) {
    attach_condition(reader.read_condition());
  }
  struct Result {
    int readers = 0;     // attached readers with unread samples
    bool woken = false;  // wake() was called
  };
  // Blocks until a sample is available on an attached reader, wake() or the timeout
  // (then readers == 0 and woken == false). Up to 32 readers.
  Result wait(std::chrono::nanoseconds timeout) noexcept;
  void wake() noexcept;

 private:
  void attach_condition(dds_entity_t condition);
  Entity waitset_;
};

}  // namespace proxbase::comms
