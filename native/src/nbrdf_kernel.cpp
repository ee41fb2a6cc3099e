#include "brdfmix/nbrdf_kernel.h"

#include <Eigen/Core>

#include "brdfmix/cpu_features.h"

namespace brdfmix {

namespace {

constexpr int kHidden = NbrdfLayers::kHidden;
constexpr int kOut = NbrdfLayers::kOutputs;
// Samples per block, as fixed-size Eigen arrays that Eigen vectorises for the baseline target (4
// SSE2 lanes on x86-64, NEON on arm64; plain loops came out as scalar shuffles with GCC 12):
// 3 outputs x 16 lanes = 12 SSE registers of accumulators, the AVX2 kernel's blocking at half width.
constexpr int kBlock = 16;
using Lanes = Eigen::Array<float, kBlock, 1>;

// out[j * kBlock + s] = act(b[o0 + j] + sum_i in[i * ld + s] W[i * ldw + o0 + j]), j < 3.
template <bool kRelu>
inline void dense3(int inputs, const float* in, std::size_t ld, const float* W, int ldw, const float* b, int o0,
                   float* out) {
  Lanes acc[3];
  for (int j = 0; j < 3; ++j) acc[j].setConstant(b[o0 + j]);
  for (int i = 0; i < inputs; ++i) {
    const Eigen::Map<const Lanes> xi(in + std::size_t(i) * ld);
    const float* wi = W + std::size_t(i) * ldw + o0;
    for (int j = 0; j < 3; ++j) acc[j] += xi * wi[j];
  }
  for (int j = 0; j < 3; ++j) {
    Eigen::Map<Lanes, Eigen::Aligned16> o(out + j * kBlock);
    if (kRelu)
      o = acc[j].max(0.0f);  // Eigen's max keeps NaN (as std::max(a, 0) does)
    else
      o = acc[j];
  }
}

void forward_block(const NbrdfLayers& net, const float* x, std::size_t ldx, float* z) {
  alignas(16) float h1[kHidden * kBlock];
  alignas(16) float h2[kHidden * kBlock];
  for (int o = 0; o < kHidden; o += 3) dense3<true>(net.inputs, x, ldx, net.W1, kHidden, net.b1, o, h1 + o * kBlock);
  for (int o = 0; o < kHidden; o += 3) dense3<true>(kHidden, h1, kBlock, net.W2, kHidden, net.b2, o, h2 + o * kBlock);
  dense3<false>(kHidden, h2, kBlock, net.W3, kOut, net.b3, 0, z);
}

}  // namespace

void nbrdf_forward_portable(const NbrdfLayers& net, const float* x, std::size_t ldx, std::size_t n, float* y,
                            std::size_t ldy) {
  alignas(16) float xin[NbrdfLayers::kMaxInputs * kBlock] = {};
  alignas(16) float z[kOut * kBlock];
  using Block = Eigen::Array<float, kBlock, 1>;
  for (std::size_t s = 0; s < n; s += kBlock) {
    const std::size_t rows = n - s < std::size_t(kBlock) ? n - s : std::size_t(kBlock);
    if (rows == std::size_t(kBlock)) {
      forward_block(net, x + s, ldx, z);
    } else {  // the last partial block through a zero-padded copy
      for (int i = 0; i < net.inputs; ++i)
        for (std::size_t r = 0; r < rows; ++r) xin[i * kBlock + r] = x[std::size_t(i) * ldx + s + r];
      forward_block(net, xin, kBlock, z);
    }
    // Eigen's vectorised expm1: std::expm1 on floats costs ~25 ns a value here, more than the layers.
    for (int c = 0; c < kOut; ++c) {
      Eigen::Map<Block, Eigen::Aligned16> zc(z + c * kBlock);
      zc = zc.expm1();
      for (std::size_t r = 0; r < rows; ++r) y[std::size_t(c) * ldy + s + r] = zc[Eigen::Index(r)];
    }
  }
}

bool nbrdf_kernel_available(NbrdfKernel kernel) {
  switch (kernel) {
    case NbrdfKernel::kPortable: return true;
    case NbrdfKernel::kAvx2: return nbrdf_avx2_built() && cpu_has_avx2_fma();
  }
  return false;
}

NbrdfKernel nbrdf_active_kernel() {
  return simd_enabled() && nbrdf_kernel_available(NbrdfKernel::kAvx2) ? NbrdfKernel::kAvx2 : NbrdfKernel::kPortable;
}

const char* nbrdf_kernel_name(NbrdfKernel kernel) { return kernel == NbrdfKernel::kAvx2 ? "avx2" : "portable"; }

void nbrdf_forward(const NbrdfLayers& net, const float* x, std::size_t ldx, std::size_t n, float* y, std::size_t ldy) {
  if (nbrdf_active_kernel() == NbrdfKernel::kAvx2)
    nbrdf_forward_avx2(net, x, ldx, n, y, ldy);
  else
    nbrdf_forward_portable(net, x, ldx, n, y, ldy);
}

}  // namespace brdfmix
