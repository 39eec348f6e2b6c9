#include "proxbase/comms/mailbox.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <memory>
#include <thread>

#include "limit_malloc.hpp"
#include "proxbase/comms/types.hpp"

namespace proxbase::comms {
namespace {

// A value whose every word is derived from its sequence number: a torn copy shows at once.
struct Stamped {
  std::uint64_t sequence = 0;
  std::array<std::uint64_t, 63> words{};

  static Stamped make(std::uint64_t seq) {
    Stamped s;
    s.sequence = seq;
    for (std::size_t i = 0; i < s.words.size(); ++i) {
      s.words[i] = seq * 0x9E3779B97F4A7C15ULL + i;
    }
    return s;
  }
  bool consistent() const {
    for (std::size_t i = 0; i < words.size(); ++i) {
      if (words[i] != sequence * 0x9E3779B97F4A7C15ULL + i) {
        return false;
      }
    }
    return true;
  }
};

TEST(Mailbox, try_get_returns_false_until_the_first_value_is_set) {
  auto box = std::make_unique<Mailbox<msg::PersonPose>>();
  msg::PersonPose out{};
  out.x = 7.0;
  EXPECT_FALSE(box->try_get(out));
  EXPECT_EQ(out.x, 7.0);  // untouched
}

TEST(Mailbox, try_get_returns_the_latest_value_once) {
  auto box = std::make_unique<Mailbox<msg::PersonPose>>();
  msg::PersonPose p{};
  for (int i = 1; i <= 3; ++i) {
    p.x = i;
    EXPECT_TRUE(box->try_set(p));
  }
  msg::PersonPose out{};
  ASSERT_TRUE(box->try_get(out));
  EXPECT_EQ(out.x, 3.0);
  EXPECT_FALSE(box->try_get(out));  // nothing newer
  EXPECT_EQ(box->last().x, 3.0);
  p.x = 4.0;
  box->try_set(p);
  ASSERT_TRUE(box->try_get(out));
  EXPECT_EQ(out.x, 4.0);
  EXPECT_EQ(box->published(), 4u);
}

TEST(Mailbox, set_and_get_of_a_base_state_make_no_allocations_and_no_page_faults) {
  auto box = std::make_unique<Mailbox<msg::BaseState>>();
  msg::BaseState s{};
  msg::BaseState out{};
  box->try_set(s);  // touch every page once before counting
  box->try_get(out);
  box->try_set(s);
  box->try_get(out);
  testing::AllocationGuard guard;
  for (std::uint64_t i = 0; i < 10'000; ++i) {
    s.cycles = i;
    box->try_set(s);
    box->try_get(out);
  }
  EXPECT_EQ(guard.counts().allocations, 0);
  EXPECT_EQ(guard.counts().minor_page_faults, 0);
  EXPECT_EQ(out.cycles, 9'999u);
}

TEST(Mailbox, two_threads_never_see_a_torn_or_older_value) {
  auto box = std::make_unique<Mailbox<Stamped>>();
  constexpr std::uint64_t kCount = 300'000;
  std::thread writer([&] {
    for (std::uint64_t seq = 1; seq <= kCount; ++seq) {
      box->try_set(Stamped::make(seq));
    }
  });
  std::uint64_t last_seen = 0;
  std::uint64_t torn = 0;
  std::uint64_t backwards = 0;
  std::uint64_t reads = 0;
  Stamped out;
  while (last_seen < kCount) {
    if (box->try_get(out)) {
      ++reads;
      torn += out.consistent() ? 0 : 1;
      backwards += out.sequence <= last_seen ? 1 : 0;
      last_seen = out.sequence;
    }
  }
  writer.join();
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  EXPECT_EQ(last_seen, kCount);  // the final value is always delivered
  EXPECT_GT(reads, 0u);
}

TEST(SpscQueue, push_fails_when_full_and_items_come_out_in_order) {
  auto q = std::make_unique<SpscQueue<msg::StopEvent, 4>>();
  msg::StopEvent e{};
  for (std::uint32_t i = 0; i < 4; ++i) {
    e.trial_id = i;
    EXPECT_TRUE(q->try_push(e));
  }
  e.trial_id = 99;
  EXPECT_FALSE(q->try_push(e));
  EXPECT_EQ(q->size(), 4u);
  msg::StopEvent out{};
  for (std::uint32_t i = 0; i < 4; ++i) {
    ASSERT_TRUE(q->try_pop(out));
    EXPECT_EQ(out.trial_id, i);
  }
  EXPECT_FALSE(q->try_pop(out));
  EXPECT_TRUE(q->empty());
}

TEST(SpscQueue, push_and_pop_of_stop_events_make_no_allocations) {
  auto q = std::make_unique<SpscQueue<msg::StopEvent, 8>>();
  msg::StopEvent e{};
  msg::StopEvent out{};
  for (int i = 0; i < 16; ++i) {  // touch every slot
    q->try_push(e);
    q->try_pop(out);
  }
  testing::AllocationGuard guard;
  for (std::uint32_t i = 0; i < 10'000; ++i) {
    e.trial_id = i;
    q->try_push(e);
    q->try_pop(out);
  }
  EXPECT_EQ(guard.counts().allocations, 0);
  EXPECT_EQ(guard.counts().minor_page_faults, 0);
  EXPECT_EQ(out.trial_id, 9'999u);
}

TEST(SpscQueue, two_threads_lose_no_event_and_keep_order) {
  auto q = std::make_unique<SpscQueue<Stamped, 64>>();
  constexpr std::uint64_t kCount = 200'000;
  std::thread producer([&] {
    for (std::uint64_t seq = 1; seq <= kCount; ++seq) {
      const Stamped s = Stamped::make(seq);
      while (!q->try_push(s)) {
        std::this_thread::yield();  // full: keep the item and retry, as the RT side does
      }
    }
  });
  std::uint64_t expected = 1;
  std::uint64_t bad = 0;
  Stamped out;
  while (expected <= kCount) {
    if (q->try_pop(out)) {
      bad += (out.sequence == expected && out.consistent()) ? 0 : 1;
      ++expected;
    }
  }
  producer.join();
  EXPECT_EQ(bad, 0u);
  EXPECT_TRUE(q->empty());
}

}  // namespace
}  // namespace proxbase::comms
