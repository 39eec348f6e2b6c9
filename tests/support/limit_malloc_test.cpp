#include "limit_malloc.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

namespace proxbase::testing {
namespace {

TEST(AllocationGuard, counts_operator_new_and_malloc_on_this_thread) {
  AllocationGuard guard;
  auto p = std::make_unique<int>(3);
  void* volatile raw = std::malloc(16);  // volatile: GCC elides a bare malloc/free pair
  std::free(raw);
  EXPECT_EQ(guard.counts().allocations, 2);
}

TEST(AllocationGuard, counts_nothing_for_stack_only_code) {
  std::vector<double> warm(1000, 1.0);  // allocated and touched before the guard
  AllocationGuard guard;
  double sum = 0;
  for (double v : warm) sum += v;
  EXPECT_EQ(sum, 1000.0);
  EXPECT_EQ(guard.counts().allocations, 0);
  EXPECT_EQ(guard.counts().minor_page_faults, 0);
}

}  // namespace
}  // namespace proxbase::testing
