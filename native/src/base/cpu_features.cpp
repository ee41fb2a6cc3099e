#include "brdfmix/base/cpu_features.h"

#include <cstdlib>
#include <cstring>

#if defined(_MSC_VER) && (defined(_M_X64) || defined(_M_IX86))
#include <immintrin.h>  // _xgetbv
#include <intrin.h>     // __cpuid, __cpuidex
#endif

namespace brdfmix {

namespace {

bool detect_avx2_fma() {
#if (defined(__GNUC__) || defined(__clang__)) && (defined(__x86_64__) || defined(__i386__))
  // libgcc / compiler-rt also check OSXSAVE + XCR0 before reporting AVX-class features.
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#elif defined(_MSC_VER) && (defined(_M_X64) || defined(_M_IX86))
  int r[4];
  __cpuid(r, 0);
  if (r[0] < 7) return false;
  __cpuid(r, 1);
  const bool fma = (r[2] & (1 << 12)) != 0, osxsave = (r[2] & (1 << 27)) != 0, avx = (r[2] & (1 << 28)) != 0;
  if (!(fma && osxsave && avx)) return false;
  // The OS must save XMM and YMM state (XCR0 bits 1 and 2), or AVX instructions fault.
  if ((_xgetbv(0) & 0x6) != 0x6) return false;
  __cpuidex(r, 7, 0);
  return (r[1] & (1 << 5)) != 0;  // EBX bit 5: AVX2
#else
  return false;  // not x86: the AVX2 kernels are not built
#endif
}

}  // namespace

bool cpu_has_avx2_fma() {
  static const bool has = detect_avx2_fma();  // thread-safe one-time initialisation
  return has;
}

bool simd_enabled() {
  const char* v = std::getenv("BRDFMIX_SIMD");
  return !(v && (std::strcmp(v, "off") == 0 || std::strcmp(v, "0") == 0));
}

}  // namespace brdfmix
