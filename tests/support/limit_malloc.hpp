// LimitMalloc (after Drake's idea): counts heap allocations and minor page faults made by the
// current thread while a guard is alive. Linking `proxbase_limit_malloc` into a test binary
// replaces malloc/calloc/realloc/free and every operator new/delete with counting versions.
#pragma once

#include <cstdint>

namespace proxbase::testing {

struct AllocationCounts {
  std::int64_t allocations = 0;       // malloc/calloc/realloc/new calls on this thread
  std::int64_t minor_page_faults = 0; // getrusage(RUSAGE_THREAD).ru_minflt delta
};

// RAII scope: counts only what this thread does between construction and counts().
class AllocationGuard {
 public:
  AllocationGuard();
  ~AllocationGuard();
  AllocationGuard(const AllocationGuard&) = delete;
  AllocationGuard& operator=(const AllocationGuard&) = delete;

  AllocationCounts counts() const;

 private:
  std::int64_t start_allocations_;
  std::int64_t start_faults_;
};

// Total allocations this thread has made since start (always counted).
std::int64_t thread_allocation_count();

}  // namespace proxbase::testing
