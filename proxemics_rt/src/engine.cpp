// GCC reports -Wpsabi for the always-inlined vector helpers at the end of the TU, after any
// push/pop would have ended (see engine.hpp): silenced for this file.
#pragma GCC diagnostic ignored "-Wpsabi"
#include "engine_impl.hpp"

#if defined(__aarch64__)
#include <asm/hwcap.h>
#include <sys/auxv.h>
#endif

namespace proxbase::proxemics {

const char* to_string(EngineIsa isa) noexcept {
  switch (isa) {
    case EngineIsa::kPortable: return "portable";
    case EngineIsa::kAvx2: return "avx2+fma";
    case EngineIsa::kAvx512: return "avx512";
    case EngineIsa::kNeon: return "neon";
  }
  return "unknown";
}

#if defined(__aarch64__)
namespace {
bool hwcap_has(unsigned long bits) noexcept { return (getauxval(AT_HWCAP) & bits) == bits; }
}  // namespace
#endif

bool isa_supported(EngineIsa isa) noexcept {
  switch (isa) {
    case EngineIsa::kPortable: return true;
#if defined(__x86_64__) || defined(__i386__)
    case EngineIsa::kAvx2:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case EngineIsa::kAvx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
             __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case EngineIsa::kNeon: return false;
#elif defined(__aarch64__)
    case EngineIsa::kAvx2:
    case EngineIsa::kAvx512: return false;
    case EngineIsa::kNeon: return hwcap_has(HWCAP_ASIMD);
#else
    case EngineIsa::kAvx2:
    case EngineIsa::kAvx512:
    case EngineIsa::kNeon: return false;
#endif
  }
  return false;
}

const char* to_string(EnginePrecision precision) noexcept {
  switch (precision) {
    case EnginePrecision::kFp32: return "fp32";
    case EnginePrecision::kInt8: return "int8";
  }
  return "unknown";
}

bool precision_supported(EnginePrecision precision) noexcept {
  switch (precision) {
    case EnginePrecision::kFp32: return true;
    case EnginePrecision::kInt8:
#if PROXBASE_ENGINE_HAS_Q8 && defined(__aarch64__)
      return isa_supported(EngineIsa::kNeon) && hwcap_has(HWCAP_ASIMDDP);
#elif PROXBASE_ENGINE_HAS_Q8
      return isa_supported(EngineIsa::kAvx512) && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vnni");
#else
      return false;
#endif
  }
  return false;
}

EngineIsa best_supported_isa() noexcept {
  if (isa_supported(EngineIsa::kNeon)) return EngineIsa::kNeon;
  if (isa_supported(EngineIsa::kAvx512)) return EngineIsa::kAvx512;
  if (isa_supported(EngineIsa::kAvx2)) return EngineIsa::kAvx2;
  return EngineIsa::kPortable;
}

template class Engine<kFeatureCount, 64, 64, 64, kScoreClasses>;

}  // namespace proxbase::proxemics
