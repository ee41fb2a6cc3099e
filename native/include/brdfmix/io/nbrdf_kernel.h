#pragma once
// The NBRDF forward pass (nbrdf.h) on raw float32 arrays, in two builds picked at run time: a
// portable one (baseline instruction set) and an AVX2 + FMA one compiled
// in its own translation unit (nbrdf_kernel_avx2.cpp, intrinsics only: no Eigen or std template
// is instantiated there, so no -mavx2 code can be merged into the portable path by the linker).
// Layout: structure of arrays (feature-major), so each lane of a SIMD register is one sample.
#include <cstddef>

namespace brdfmix {

/// Raw float32 weights of one ?-21-21-3 network, input-major (y = x W + b), row-major.
/// `inputs` rows of W1: 6 for a network as published; fewer when the caller has folded inputs that
/// are constant over a call into b1.
/// Trivial (no member initialisers, no functions) so both builds share it without inline code.
struct NbrdfLayers {
  static constexpr int kHidden = 21, kOutputs = 3, kMaxInputs = 6;
  int inputs;       ///< 1..6
  const float* W1;  ///< inputs x 21
  const float* b1;  ///< 21
  const float* W2;  ///< 21 x 21
  const float* b2;  ///< 21
  const float* W3;  ///< 21 x 3
  const float* b3;  ///< 3
};

/// The kernels nbrdf_forward can run.
enum class NbrdfKernel { kPortable, kAvx2 };

/// y = exp(relu(relu(x W1 + b1) W2 + b2) W3 + b3) - 1, unclamped, for n samples, single thread.
/// @param[in]  net  weights (inputs in 1..6)
/// @param[in]  x    input i of sample s at x[i * ldx + s], i < net.inputs
/// @param[in]  ldx  stride between inputs, >= n
/// @param[in]  n    number of samples
/// @param[out] y    output c (0..2) of sample s at y[c * ldy + s]
/// @param[in]  ldy  stride between outputs, >= n
/// Runs nbrdf_active_kernel().
void nbrdf_forward(const NbrdfLayers& net, const float* x, std::size_t ldx, std::size_t n, float* y, std::size_t ldy);

/// The portable kernel (same arguments as nbrdf_forward).
void nbrdf_forward_portable(const NbrdfLayers& net, const float* x, std::size_t ldx, std::size_t n, float* y,
                            std::size_t ldy);

/// The AVX2 + FMA kernel (same arguments). Call only when nbrdf_kernel_available(kAvx2).
void nbrdf_forward_avx2(const NbrdfLayers& net, const float* x, std::size_t ldx, std::size_t n, float* y,
                        std::size_t ldy);

/// The kernels' expm1 on n floats (for their accuracy tests). The AVX2 one only when kAvx2 is available.
void nbrdf_expm1_portable(const float* x, std::size_t n, float* y);
void nbrdf_expm1_avx2(const float* x, std::size_t n, float* y);

/// True when this build compiled the AVX2 kernel (x86 with GCC, Clang or MSVC), whatever the CPU.
bool nbrdf_avx2_built();

/// True when this build contains the kernel and the CPU runs it (kPortable: always).
bool nbrdf_kernel_available(NbrdfKernel kernel);

/// The kernel nbrdf_forward uses now: kAvx2 when available and simd_enabled() (cpu_features.h).
NbrdfKernel nbrdf_active_kernel();

/// "portable" or "avx2".
const char* nbrdf_kernel_name(NbrdfKernel kernel);

}  // namespace brdfmix
