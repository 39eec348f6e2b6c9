#include "limit_malloc.hpp"

#include <sys/resource.h>

#include <cstddef>
#include <cstdlib>
#include <new>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* __libc_memalign(std::size_t, std::size_t);
}

namespace {
thread_local std::int64_t tl_allocations = 0;

// Under qemu user emulation (the arm64 tests: the cross toolchain's emulator sets
// PROXBASE_EMULATOR) the host thread's page faults are mostly the translator's, which compiles
// each code path the first time it runs: not the program's, so they read as none there (the
// allocation count is the program's own, and the page-fault check stays on the native run).
bool emulated() {
  static const bool value = std::getenv("PROXBASE_EMULATOR") != nullptr;
  return value;
}

std::int64_t thread_minor_faults() {
  if (emulated()) return 0;
  rusage usage{};
  getrusage(RUSAGE_THREAD, &usage);
  return usage.ru_minflt;
}

void* counted_new(std::size_t size) {
  ++tl_allocations;
  void* p = __libc_malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}

void* counted_aligned_new(std::size_t size, std::align_val_t align) {
  ++tl_allocations;
  void* p = __libc_memalign(static_cast<std::size_t>(align), size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

extern "C" {
void* malloc(std::size_t size) {
  ++tl_allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  ++tl_allocations;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  ++tl_allocations;
  return __libc_realloc(p, size);
}
void free(void* p) { __libc_free(p); }
}

void* operator new(std::size_t size) { return counted_new(size); }
void* operator new[](std::size_t size) { return counted_new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  ++tl_allocations;
  return __libc_malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  ++tl_allocations;
  return __libc_malloc(size == 0 ? 1 : size);
}
void* operator new(std::size_t size, std::align_val_t a) { return counted_aligned_new(size, a); }
void* operator new[](std::size_t size, std::align_val_t a) { return counted_aligned_new(size, a); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { __libc_free(p); }

namespace proxbase::testing {

AllocationGuard::AllocationGuard()
    : start_allocations_(tl_allocations), start_faults_(thread_minor_faults()) {}

AllocationGuard::~AllocationGuard() = default;

AllocationCounts AllocationGuard::counts() const {
  return {tl_allocations - start_allocations_, thread_minor_faults() - start_faults_};
}

std::int64_t thread_allocation_count() { return tl_allocations; }

}  // namespace proxbase::testing
