#pragma once
// Run-time CPU feature detection for the kernels brdfmix compiles twice (portable baseline and an
// instruction-set-specific translation unit, e.g. nbrdf_kernel_avx2.cpp). The wheel is built for
// baseline x86-64 (SSE2) so it runs everywhere; faster code is picked here, per process, by what
// the CPU and the OS actually support. One small interface for every compiler and architecture:
// GCC / Clang use __builtin_cpu_supports, MSVC __cpuid + _xgetbv, other targets (arm64, ...)
// report no x86 feature.

namespace brdfmix {

/// True when the CPU has AVX2 and FMA3 and the OS saves the 256-bit registers (detected once).
bool cpu_has_avx2_fma();

/// False when the environment variable BRDFMIX_SIMD is "off" (or "0"): every dispatched kernel
/// then runs its portable path, for testing and for ruling the fast path out when debugging.
/// Read on each call, so a process may switch between the two (the tests do).
bool simd_enabled();

}  // namespace brdfmix
