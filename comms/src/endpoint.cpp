#include "proxbase/comms/endpoint.hpp"

#include <memory>
#include <string>
#include <thread>

namespace proxbase::comms {
namespace {

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

dds_duration_t to_dds(std::chrono::nanoseconds d) {
  return d.count() > 0 ? static_cast<dds_duration_t>(d.count()) : DDS_INFINITY;
}

Entity create_topic(const Participant& participant, const dds_topic_descriptor_t* descriptor,
                    std::string_view topic_name, const dds_qos_t* qos) {
  const std::string name(topic_name);
  return Entity(check_dds(dds_create_topic(participant.handle(), descriptor, name.c_str(), qos,
                                           nullptr),
                          "dds_create_topic(" + name + ")"));
}

// Trampolines from Cyclone's C callbacks to the ReaderListener.
void on_liveliness_changed_cb(dds_entity_t reader, const dds_liveliness_changed_status_t status,
                              void* arg) {
  (void)reader;
  static_cast<ReaderListener*>(arg)->on_liveliness_changed(status);
}
void on_deadline_missed_cb(dds_entity_t reader,
                           const dds_requested_deadline_missed_status_t status, void* arg) {
  (void)reader;
  static_cast<ReaderListener*>(arg)->on_requested_deadline_missed(status);
}

}  // namespace

dds_qos_t* make_dds_qos(const QosProfile& profile) {
  dds_qos_t* q = dds_create_qos();
  const bool reliable = profile.reliability == QosProfile::Reliability::kReliable;
  dds_qset_reliability(q, reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                       DDS_MSECS(100));
  dds_qset_durability(q, profile.durability == QosProfile::Durability::kTransientLocal
                             ? DDS_DURABILITY_TRANSIENT_LOCAL
                             : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, profile.history_depth > 0 ? profile.history_depth : 1);
  if (profile.liveliness_lease.count() > 0) {
    dds_qset_liveliness(q, DDS_LIVELINESS_MANUAL_BY_TOPIC, to_dds(profile.liveliness_lease));
  }
  dds_qset_deadline(q, to_dds(profile.deadline));
  return q;
}

namespace detail {

WriterCore::WriterCore(const Participant& participant, const dds_topic_descriptor_t* descriptor,
                       std::string_view topic_name, const QosProfile& qos) {
  const QosPtr q(make_dds_qos(qos));
  topic_ = create_topic(participant, descriptor, topic_name, q.get());
  writer_ = Entity(check_dds(dds_create_writer(participant.handle(), topic_.get(), q.get(), nullptr),
                             "dds_create_writer(" + std::string(topic_name) + ")"));
}

bool WriterCore::write(const void* sample) noexcept { return dds_write(writer_.get(), sample) >= 0; }

bool WriterCore::assert_liveliness() noexcept {
  return dds_assert_liveliness(writer_.get()) >= 0;
}

std::int32_t WriterCore::matched_readers() const noexcept {
  dds_publication_matched_status_t st{};
  if (dds_get_publication_matched_status(writer_.get(), &st) < 0) {
    return -1;
  }
  return static_cast<std::int32_t>(st.current_count);
}

bool WriterCore::wait_for_readers(std::int32_t count, std::chrono::nanoseconds timeout) const noexcept {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (matched_readers() < count) {
    if (std::chrono::steady_clock::now() >= end) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

ReaderCore::ReaderCore(const Participant& participant, const dds_topic_descriptor_t* descriptor,
                       std::string_view topic_name, const QosProfile& qos,
                       ReaderListener* listener) {
  const QosPtr q(make_dds_qos(qos));
  topic_ = create_topic(participant, descriptor, topic_name, q.get());
  if (listener != nullptr) {
    // Set at creation so that no status change between creation and set_listener is lost.
    listener_ = dds_create_listener(listener);
    dds_lset_liveliness_changed(listener_, on_liveliness_changed_cb);
    dds_lset_requested_deadline_missed(listener_, on_deadline_missed_cb);
  }
  reader_ = Entity(check_dds(dds_create_reader(participant.handle(), topic_.get(), q.get(), listener_),
                             "dds_create_reader(" + std::string(topic_name) + ")"));
  read_condition_ = Entity(check_dds(dds_create_readcondition(reader_.get(), DDS_ANY_STATE),
                                     "dds_create_readcondition"));
  waitset_ = Entity(check_dds(dds_create_waitset(participant.handle()), "dds_create_waitset"));
  check_dds(dds_waitset_attach(waitset_.get(), read_condition_.get(), 0), "dds_waitset_attach");
}

ReaderCore::~ReaderCore() {
  waitset_.reset();
  read_condition_.reset();
  // Deleting the reader waits for running listener callbacks, so the listener is safe to go.
  reader_.reset();
  topic_.reset();
  if (listener_ != nullptr) {
    dds_delete_listener(listener_);
  }
}

bool ReaderCore::take(void* sample, SampleInfo* info) noexcept {
  void* samples[1] = {sample};
  dds_sample_info_t si;
  for (;;) {
    const dds_return_t n = dds_take(reader_.get(), samples, &si, 1, 1);
    if (n <= 0) {
      return false;
    }
    if (si.valid_data) {  // skip dispose/unregister notifications
      if (info != nullptr) {
        info->source_timestamp_ns = si.source_timestamp;
        info->publication_handle = si.publication_handle;
      }
      return true;
    }
  }
}

bool ReaderCore::wait(std::chrono::nanoseconds timeout) const noexcept {
  return dds_waitset_wait(waitset_.get(), nullptr, 0, to_dds(timeout)) > 0;
}

std::int32_t ReaderCore::matched_writers() const noexcept {
  dds_subscription_matched_status_t st{};
  if (dds_get_subscription_matched_status(reader_.get(), &st) < 0) {
    return -1;
  }
  return static_cast<std::int32_t>(st.current_count);
}

}  // namespace detail

WaitSet::WaitSet(const Participant& participant)
    : waitset_(check_dds(dds_create_waitset(participant.handle()), "dds_create_waitset")) {
  // A waitset's own trigger only wakes it when it is attached to itself (attach arg 0).
  check_dds(dds_waitset_attach(waitset_.get(), waitset_.get(), 0), "dds_waitset_attach(self)");
}

void WaitSet::attach_condition(dds_entity_t condition) {
  check_dds(dds_waitset_attach(waitset_.get(), condition, condition), "dds_waitset_attach");
}

WaitSet::Result WaitSet::wait(std::chrono::nanoseconds timeout) noexcept {
  constexpr int kMax = 33;  // 32 readers + the waitset itself
  dds_attach_t triggered[kMax];
  const dds_return_t n = dds_waitset_wait(waitset_.get(), triggered, kMax, to_dds(timeout));
  Result result;
  for (int i = 0; i < n && i < kMax; ++i) {
    if (triggered[i] == 0) {
      result.woken = true;
    } else {
      ++result.readers;
    }
  }
  if (result.woken) {
    dds_waitset_set_trigger(waitset_.get(), false);
  }
  return result;
}

void WaitSet::wake() noexcept { dds_waitset_set_trigger(waitset_.get(), true); }

}  // namespace proxbase::comms
