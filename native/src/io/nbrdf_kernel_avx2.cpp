// The AVX2 + FMA build of the NBRDF forward pass (nbrdf_kernel.h). native/CMakeLists.txt compiles
// this file alone with -mavx2 -mfma (MSVC: /arch:AVX2) on x86; elsewhere, or when the compiler
// was not given those flags, it builds only the fallback entry points at the end and
// nbrdf_avx2_built() is false.
//
// ODR: code here may use AVX instructions, so nothing here may be an inline or template entity
// also instantiated by other files (the linker keeps one copy of each, possibly this one, and a
// CPU without AVX2 would then fault in the portable path). Hence intrinsics on raw pointers only,
// no Eigen and no std headers with functions, and every helper in an anonymous namespace.
#include <cstddef>

#include "brdfmix/io/nbrdf_kernel.h"

#if defined(__AVX2__) && (defined(__FMA__) || defined(_MSC_VER))
#define BRDFMIX_NBRDF_AVX2 1
#include <immintrin.h>
#endif

namespace brdfmix {

#if BRDFMIX_NBRDF_AVX2

namespace {

constexpr int kHidden = NbrdfLayers::kHidden;
constexpr int kOut = NbrdfLayers::kOutputs;
// Samples per block: 4 registers of 8. A dense layer is computed 3 outputs at a time, so the 12
// accumulators + 1 broadcast weight fit the 16 ymm registers, and each weight broadcast feeds 4
// FMAs and each activation load 3 (FMA-bound rather than load-bound).
constexpr int kVec = 4;
constexpr int kBlock = 8 * kVec;

// out[j * kBlock + s] = act(b[o0 + j] + sum_i in[i * ld + s] W[i * ldw + o0 + j]), j < 3, s < 32.
template <bool kRelu>
inline void dense3(int inputs, const float* in, std::size_t ld, const float* W, int ldw, const float* b, int o0,
                   float* out) {
  __m256 acc[3][kVec];
  for (int j = 0; j < 3; ++j) {
    const __m256 bj = _mm256_set1_ps(b[o0 + j]);
    for (int v = 0; v < kVec; ++v) acc[j][v] = bj;
  }
  for (int i = 0; i < inputs; ++i) {
    const float* xi = in + std::size_t(i) * ld;
    const float* wi = W + std::size_t(i) * ldw + o0;
    __m256 x[kVec];
    for (int v = 0; v < kVec; ++v) x[v] = _mm256_loadu_ps(xi + 8 * v);
    for (int j = 0; j < 3; ++j) {
      const __m256 w = _mm256_broadcast_ss(wi + j);
      for (int v = 0; v < kVec; ++v) acc[j][v] = _mm256_fmadd_ps(x[v], w, acc[j][v]);
    }
  }
  const __m256 zero = _mm256_setzero_ps();
  for (int j = 0; j < 3; ++j)
    for (int v = 0; v < kVec; ++v) {
      // max(0, a) returns its second operand for NaN, so NaN propagates as in the portable path.
      const __m256 a = kRelu ? _mm256_max_ps(zero, acc[j][v]) : acc[j][v];
      _mm256_store_ps(out + j * kBlock + 8 * v, a);
    }
}

// expm1 with x = n ln2 + r, |r| <= ln2 / 2: expm1(x) = 2 (2^(n-1) expm1(r) + 2^(n-1) - 1/2),
// expm1(r) by its Taylor polynomial to r^7 (truncation < 0.3 ulp), n = 0 giving expm1(r) with no
// cancellation; 2^(n-1) keeps n = 128 (x up to ln FLT_MAX) representable. Within 2 ulp of the
// correctly rounded value (tested); +inf above ln FLT_MAX, -1 below ln 2^-25, NaN kept.
inline __m256 expm1_ps(__m256 x) {
  const __m256 hi = _mm256_set1_ps(88.72283935546875f), lo = _mm256_set1_ps(-17.5f);
  const __m256 xc = _mm256_min_ps(_mm256_max_ps(x, lo), hi);
  const __m256 n = _mm256_round_ps(_mm256_mul_ps(xc, _mm256_set1_ps(1.44269504088896341f)),
                                   _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  // Cody-Waite: ln2 = 0.693359375 (exact in 9 bits, so n * it is exact) - 2.12194440e-4.
  __m256 r = _mm256_fnmadd_ps(n, _mm256_set1_ps(0.693359375f), xc);
  r = _mm256_fnmadd_ps(n, _mm256_set1_ps(-2.12194440e-4f), r);
  __m256 p = _mm256_set1_ps(1.0f / 5040.0f);
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 720.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 120.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 24.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 6.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(0.5f));
  p = _mm256_fmadd_ps(_mm256_mul_ps(p, r), r, r);                                     // r + r^2 (1/2 + r/6 + ...)
  const __m256i e = _mm256_add_epi32(_mm256_cvtps_epi32(n), _mm256_set1_epi32(126));  // biased n - 1
  const __m256 t = _mm256_castsi256_ps(_mm256_slli_epi32(e, 23));                     // 2^(n-1)
  __m256 y = _mm256_fmadd_ps(t, p, _mm256_sub_ps(t, _mm256_set1_ps(0.5f)));
  y = _mm256_add_ps(y, y);
  y = _mm256_blendv_ps(y, _mm256_set1_ps(-1.0f), _mm256_cmp_ps(x, lo, _CMP_LT_OQ));
  y = _mm256_blendv_ps(y, _mm256_castsi256_ps(_mm256_set1_epi32(0x7f800000)), _mm256_cmp_ps(x, hi, _CMP_GT_OQ));
  return _mm256_blendv_ps(y, x, _mm256_cmp_ps(x, x, _CMP_UNORD_Q));
}

// One block of 32 samples: inputs at x[i * ldx + s], outputs to y[c * ldy + s].
inline void forward_block(const NbrdfLayers& net, const float* x, std::size_t ldx, float* y, std::size_t ldy) {
  alignas(32) float h1[kHidden * kBlock];
  alignas(32) float h2[kHidden * kBlock];
  alignas(32) float z[kOut * kBlock];
  for (int o = 0; o < kHidden; o += 3) dense3<true>(net.inputs, x, ldx, net.W1, kHidden, net.b1, o, h1 + o * kBlock);
  for (int o = 0; o < kHidden; o += 3) dense3<true>(kHidden, h1, kBlock, net.W2, kHidden, net.b2, o, h2 + o * kBlock);
  dense3<false>(kHidden, h2, kBlock, net.W3, kOut, net.b3, 0, z);
  for (int c = 0; c < kOut; ++c)
    for (int v = 0; v < kVec; ++v)
      _mm256_storeu_ps(y + std::size_t(c) * ldy + 8 * v, expm1_ps(_mm256_load_ps(z + c * kBlock + 8 * v)));
}

}  // namespace

bool nbrdf_avx2_built() { return true; }

void nbrdf_forward_avx2(const NbrdfLayers& net, const float* x, std::size_t ldx, std::size_t n, float* y,
                        std::size_t ldy) {
  std::size_t s = 0;
  for (; s + kBlock <= n; s += kBlock) forward_block(net, x + s, ldx, y + s, ldy);
  if (s == n) return;
  // The last partial block through zero-padded copies (the padding lanes are computed, not stored).
  const std::size_t rest = n - s;
  alignas(32) float xin[NbrdfLayers::kMaxInputs * kBlock] = {};
  alignas(32) float yout[kOut * kBlock];
  for (int i = 0; i < net.inputs; ++i)
    for (std::size_t r = 0; r < rest; ++r) xin[i * kBlock + r] = x[std::size_t(i) * ldx + s + r];
  forward_block(net, xin, kBlock, yout, kBlock);
  for (int c = 0; c < kOut; ++c)
    for (std::size_t r = 0; r < rest; ++r) y[std::size_t(c) * ldy + s + r] = yout[c * kBlock + r];
}

void nbrdf_expm1_avx2(const float* x, std::size_t n, float* y) {
  std::size_t s = 0;
  for (; s + 8 <= n; s += 8) _mm256_storeu_ps(y + s, expm1_ps(_mm256_loadu_ps(x + s)));
  alignas(32) float in[8] = {}, out[8];
  for (std::size_t r = s; r < n; ++r) in[r - s] = x[r];
  _mm256_store_ps(out, expm1_ps(_mm256_load_ps(in)));
  for (std::size_t r = s; r < n; ++r) y[r] = out[r - s];
}

#else             // built without AVX2: nbrdf_kernel.cpp never calls these (nbrdf_avx2_built() is false)
}  // namespace brdfmix
#include <cmath>  // safe here: this branch is compiled with the baseline flags
namespace brdfmix {

bool nbrdf_avx2_built() { return false; }

void nbrdf_forward_avx2(const NbrdfLayers& net, const float* x, std::size_t ldx, std::size_t n, float* y,
                        std::size_t ldy) {
  nbrdf_forward_portable(net, x, ldx, n, y, ldy);
}

void nbrdf_expm1_avx2(const float* x, std::size_t n, float* y) {
  for (std::size_t r = 0; r < n; ++r) y[r] = std::expm1(x[r]);
}

#endif

}  // namespace brdfmix
