#include "brdfmix/io/nbrdf_kernel.h"

#include <Eigen/Core>
#include <cstdint>
#include <cstring>
#include <limits>

#include "brdfmix/base/cpu_features.h"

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

// expm1 over a block by the AVX2 kernel's method in plain float code that compilers vectorise (SSE2
// has no FMA or rounding instruction, so: round by adding 1.5 * 2^23, build 2^(n-1) from its bits):
// x = n ln2 + r, |r| <= ln2 / 2, expm1(x) = 2 (2^(n-1) expm1(r) + 2^(n-1) - 1/2), expm1(r) by its
// Taylor polynomial to r^7. Eigen's expm1 (exp, log and a division) cost ~27 ns a sample, as much
// as the three layers; std::expm1 ~25 ns a value.
inline void expm1_block(float* z, int count) {
  for (int s = 0; s < count; ++s) {
    const float x = z[s];
    float xc = x > -17.5f ? x : -17.5f;  // NaN -> -17.5 here (never converted to int); restored below
    xc = xc < 88.72283935546875f ? xc : 88.72283935546875f;
    const float n = (xc * 1.44269504088896341f + 12582912.0f) - 12582912.0f;  // nearest integer
    float r = xc - n * 0.693359375f;                                          // Cody-Waite: n * 0.693359375 is exact
    r = r - n * -2.12194440e-4f;
    float p = 1.0f / 5040.0f;
    p = p * r + 1.0f / 720.0f;
    p = p * r + 1.0f / 120.0f;
    p = p * r + 1.0f / 24.0f;
    p = p * r + 1.0f / 6.0f;
    p = p * r + 0.5f;
    p = p * r * r + r;
    const std::uint32_t bits = std::uint32_t(int(n) + 126) << 23;  // 2^(n-1), n in [-25, 128]
    float t;
    std::memcpy(&t, &bits, sizeof t);
    float y = t * p + (t - 0.5f);
    y = y + y;
    y = x < -17.5f ? -1.0f : y;
    y = x > 88.72283935546875f ? std::numeric_limits<float>::infinity() : y;
    z[s] = x != x ? x : y;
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
  for (std::size_t s = 0; s < n; s += kBlock) {
    const std::size_t rows = n - s < std::size_t(kBlock) ? n - s : std::size_t(kBlock);
    if (rows == std::size_t(kBlock)) {
      forward_block(net, x + s, ldx, z);
    } else {  // the last partial block through a zero-padded copy
      for (int i = 0; i < net.inputs; ++i)
        for (std::size_t r = 0; r < rows; ++r) xin[i * kBlock + r] = x[std::size_t(i) * ldx + s + r];
      forward_block(net, xin, kBlock, z);
    }
    expm1_block(z, kOut * kBlock);
    for (int c = 0; c < kOut; ++c)
      for (std::size_t r = 0; r < rows; ++r) y[std::size_t(c) * ldy + s + r] = z[c * kBlock + r];
  }
}

bool nbrdf_kernel_available(NbrdfKernel kernel) {
  switch (kernel) {
    case NbrdfKernel::kPortable:
      return true;
    case NbrdfKernel::kAvx2:
      return nbrdf_avx2_built() && cpu_has_avx2_fma();
  }
  return false;
}

NbrdfKernel nbrdf_active_kernel() {
  return simd_enabled() && nbrdf_kernel_available(NbrdfKernel::kAvx2) ? NbrdfKernel::kAvx2 : NbrdfKernel::kPortable;
}

void nbrdf_expm1_portable(const float* x, std::size_t n, float* y) {
  alignas(16) float z[kBlock];
  for (std::size_t s = 0; s < n; s += kBlock) {
    const int count = n - s < std::size_t(kBlock) ? int(n - s) : kBlock;
    for (int r = 0; r < count; ++r) z[r] = x[s + r];
    expm1_block(z, count);
    for (int r = 0; r < count; ++r) y[s + r] = z[r];
  }
}

const char* nbrdf_kernel_name(NbrdfKernel kernel) { return kernel == NbrdfKernel::kAvx2 ? "avx2" : "portable"; }

void nbrdf_forward(const NbrdfLayers& net, const float* x, std::size_t ldx, std::size_t n, float* y, std::size_t ldy) {
  if (nbrdf_active_kernel() == NbrdfKernel::kAvx2)
    nbrdf_forward_avx2(net, x, ldx, n, y, ldy);
  else
    nbrdf_forward_portable(net, x, ldx, n, y, ldy);
}

}  // namespace brdfmix
