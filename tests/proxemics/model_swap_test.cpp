#pragma GCC diagnostic ignored "-Wpsabi"  // engine.hpp vector helpers
#include "proxbase/proxemics/model_swap.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <random>
#include <thread>

#include "limit_malloc.hpp"
#include "random_model.hpp"

namespace proxbase::proxemics {
namespace {

const std::vector<int> kDims = {14, 64, 64, 64, 101};

TEST(ModelSwap, before_any_publish_predictions_are_not_ok) {
  ModelSwap<> swap;
  FeatureVector x{};
  EXPECT_FALSE(swap.acquire()->predict(x).ok);
  EXPECT_EQ(swap.version(), 0u);
}

TEST(ModelSwap, a_refused_model_changes_nothing_for_readers) {
  ModelSwap<> swap;
  ASSERT_TRUE(swap.publish(testing::random_model(kDims, 5)));
  ModelData bad = testing::random_model({14, 32, 64, 64, 101}, 6);
  std::string error;
  EXPECT_FALSE(swap.publish(bad, &error));
  EXPECT_FALSE(error.empty());
  EXPECT_EQ(swap.version(), 5u);
  EXPECT_EQ(swap.acquire()->model_version_id(), 5u);
}

TEST(ModelSwap, swaps_under_a_predicting_thread_never_tear_and_never_allocate_there) {
  ModelSwap<> swap;
  const ModelData a = testing::random_model(kDims, 101);
  const ModelData b = testing::random_model(kDims, 202);
  std::mt19937 rng(4);
  const FeatureVector x = testing::random_features(rng);
  // The score each model gives for x, from a separately loaded engine.
  auto reference = std::make_unique<DefaultEngine>();
  ASSERT_TRUE(reference->load(a));
  const float score_a = reference->predict(x).score;
  ASSERT_TRUE(reference->load(b));
  const float score_b = reference->predict(x).score;
  ASSERT_NE(score_a, score_b);
  ASSERT_TRUE(swap.publish(a));

  std::atomic<bool> stop{false};
  std::atomic<long> torn{0}, reads{0}, allocations{-1}, seen_b{0};
  std::thread rt([&] {
    { auto h = swap.acquire(); (void)h->predict(x); }  // warm-up outside the guard
    ::proxbase::testing::AllocationGuard guard;
    long local_reads = 0, local_torn = 0, local_b = 0;
    while (!stop.load(std::memory_order_relaxed) || local_reads < 1000) {
      auto handle = swap.acquire();
      const std::uint32_t version = handle->model_version_id();
      const float s = handle->predict(x).score;
      const float expected = version == 101u ? score_a : score_b;
      if (s != expected) ++local_torn;
      if (version == 202u) ++local_b;
      ++local_reads;
    }
    allocations = guard.counts().allocations;
    torn = local_torn;
    reads = local_reads;
    seen_b = local_b;
  });
  for (int i = 0; i < 200; ++i) {
    ASSERT_TRUE(swap.publish(i % 2 == 0 ? b : a));
    EXPECT_EQ(swap.version(), i % 2 == 0 ? 202u : 101u);
  }
  stop = true;
  rt.join();
  EXPECT_EQ(torn.load(), 0) << "of " << reads.load() << " reads";
  EXPECT_EQ(allocations.load(), 0);
  EXPECT_GT(seen_b.load(), 0);
  EXPECT_EQ(swap.publish_count(), 201u);
}

}  // namespace
}  // namespace proxbase::proxemics
