// FUZZ_CHECK(cond, what): an oracle of a harness. A false condition is a bug the run must report
// as a crash (abort, with the reason on stderr), like a sanitizer finding; assert() would vanish
// under NDEBUG, which the RelWithDebInfo configuration sets.
#pragma once

#include <cstdio>
#include <cstdlib>

#define FUZZ_CHECK(cond, what)                                                                     \
  do {                                                                                             \
    if (!(cond)) {                                                                                 \
      std::fprintf(stderr, "%s:%d: FUZZ_CHECK failed: %s: %s\n", __FILE__, __LINE__, #cond, what); \
      std::abort();                                                                                \
    }                                                                                              \
  } while (false)
