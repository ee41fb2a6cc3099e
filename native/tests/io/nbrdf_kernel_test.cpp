// The dispatched NBRDF kernels (nbrdf_kernel.h, cpu_features.h): the AVX2 + FMA build against the
// portable one on every published network, its expm1 against libm in double, the dispatch rules
// (CPU flags from /proc/cpuinfo, BRDFMIX_SIMD=off) and tabulate() in both modes.
#include "brdfmix/io/nbrdf_kernel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "brdfmix/base/cpu_features.h"
#include "brdfmix/brdf/merl_grid.h"
#include "brdfmix/io/nbrdf.h"

using namespace brdfmix;
namespace fs = std::filesystem;

namespace {

const std::string kData = BRDFMIX_SHARED_DATA;
constexpr double kEps = std::numeric_limits<float>::epsilon();  // 2^-23 = 2u

std::vector<std::string> all_networks() {
  std::vector<std::string> paths;
  for (const char* dir : {"merl_nbrdf", "nielsen_nbrdf"}) {
    std::vector<std::string> here;
    for (const auto& e : fs::directory_iterator(kData + "/" + dir))
      if (e.path().extension() == ".h5") here.push_back(e.path().string());
    std::sort(here.begin(), here.end());
    paths.insert(paths.end(), here.begin(), here.end());
  }
  return paths;
}

NbrdfLayers layers_of(const NbrdfNetwork& net) {
  return NbrdfLayers{
      6, net.W1().data(), net.b1().data(), net.W2().data(), net.b2().data(), net.W3().data(), net.b3().data()};
}

// A3 of one sample: the pass on |x|, |W|, |b| without ReLU, in double; bounds every partial sum
// of the last pre-activation z of channel c.
double abs_pass(const NbrdfNetwork& net, const float* x, std::size_t ldx, int c) {
  double a1[21], a2[21];
  for (int o = 0; o < 21; ++o) {
    a1[o] = std::abs(double(net.b1()(o)));
    for (int i = 0; i < 6; ++i) a1[o] += std::abs(double(x[i * ldx]) * net.W1()(i, o));
  }
  for (int o = 0; o < 21; ++o) {
    a2[o] = std::abs(double(net.b2()(o)));
    for (int i = 0; i < 21; ++i) a2[o] += a1[i] * std::abs(double(net.W2()(i, o)));
  }
  double a3 = std::abs(double(net.b3()(c)));
  for (int i = 0; i < 21; ++i) a3 += a2[i] * std::abs(double(net.W3()(i, c)));
  return a3;
}

// Allowed |y_avx2 - y_portable|. Each kernel computes the last pre-activation z with dot products
// of at most 22 terms (21 products + bias; 6 + 1 in layer 1) in float32, FMA or not, in its own
// order: the standard bound gives |z_kernel - z| <= gamma_m A_l per layer (gamma_m = m u / (1 - m u),
// u = 2^-24), and ReLU is 1-Lipschitz, so the errors add up to (gamma_7 + gamma_22 + gamma_22) A3
// <= 51.1 u A3, and the two kernels differ by at most 102.2 u A3 = 51.1 eps A3 in z. expm1 turns a
// difference dz into (1 + y) dz (times e^dz ~ 1), and each kernel's expm1 adds at most 2 ulp of y
// (tested below; ulp(y) <= eps |y|), i.e. 4 eps |y| for the pair. The worst measured ratio to this
// bound is printed by the test.
double kernel_tolerance(double a3, double y) { return kEps * (52.0 * (1.0 + std::abs(y)) * a3 + 4.0 * std::abs(y)); }

// Sets BRDFMIX_SIMD for the lifetime of the guard, then restores it.
class SimdEnv {
 public:
  explicit SimdEnv(const char* value) {
    const char* old = std::getenv("BRDFMIX_SIMD");
    had_ = old != nullptr;
    if (had_) old_ = old;
    set(value);
  }
  ~SimdEnv() { set(had_ ? old_.c_str() : nullptr); }
  SimdEnv(const SimdEnv&) = delete;
  SimdEnv& operator=(const SimdEnv&) = delete;

 private:
  static void set(const char* value) {
#ifdef _WIN32
    _putenv_s("BRDFMIX_SIMD", value ? value : "");
#else
    if (value)
      setenv("BRDFMIX_SIMD", value, 1);
    else
      unsetenv("BRDFMIX_SIMD");
#endif
  }
  bool had_ = false;
  std::string old_;
};

// Without the AVX2 kernel (arm64, a CPU without AVX2) there is one kernel and nothing to compare:
// what must hold there is that the portable one is dispatched. Avx2BuiltAndDetected... checks
// that this is not hiding a broken build on x86-64.
#define REQUIRE_AVX2_OR_CHECK_PORTABLE()                      \
  if (!nbrdf_kernel_available(NbrdfKernel::kAvx2)) {          \
    EXPECT_EQ(nbrdf_active_kernel(), NbrdfKernel::kPortable); \
    return;                                                   \
  }

}  // namespace

TEST(NbrdfKernel, Avx2BuiltAndDetectedExactlyWhenTheCpuHasIt) {
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__)
  // An x86-64 GCC / Clang build must contain the AVX2 kernel (else the CMake guard is broken).
  EXPECT_TRUE(nbrdf_avx2_built());
#endif
#if defined(__linux__) && defined(__x86_64__)
  // Independent oracle: the kernel's CPU flags (which also reflect the OS's XSAVE support).
  std::ifstream cpuinfo("/proc/cpuinfo");
  ASSERT_TRUE(cpuinfo) << "cannot read /proc/cpuinfo";
  std::string line;
  bool avx2 = false, fma = false;
  while (std::getline(cpuinfo, line))
    if (line.rfind("flags", 0) == 0) {
      std::istringstream words(line.substr(line.find(':') + 1));
      for (std::string w; words >> w;) avx2 |= w == "avx2", fma |= w == "fma";
      break;
    }
  EXPECT_EQ(cpu_has_avx2_fma(), avx2 && fma);
#endif
  EXPECT_TRUE(nbrdf_kernel_available(NbrdfKernel::kPortable));
  EXPECT_EQ(nbrdf_kernel_available(NbrdfKernel::kAvx2), nbrdf_avx2_built() && cpu_has_avx2_fma());
}

TEST(NbrdfKernel, EnvironmentSwitchesTheDispatchedKernelOff) {
  const NbrdfKernel fast = nbrdf_kernel_available(NbrdfKernel::kAvx2) ? NbrdfKernel::kAvx2 : NbrdfKernel::kPortable;
  {
    SimdEnv env(nullptr);
    EXPECT_EQ(nbrdf_active_kernel(), fast);
  }
  {
    SimdEnv env("off");
    EXPECT_FALSE(simd_enabled());
    EXPECT_EQ(nbrdf_active_kernel(), NbrdfKernel::kPortable);
    EXPECT_STREQ(nbrdf_kernel_name(nbrdf_active_kernel()), "portable");
  }
  {
    SimdEnv env("0");
    EXPECT_EQ(nbrdf_active_kernel(), NbrdfKernel::kPortable);
  }
  {
    SimdEnv env("on");  // anything else leaves the choice to the CPU
    EXPECT_EQ(nbrdf_active_kernel(), fast);
  }
  EXPECT_STREQ(nbrdf_kernel_name(NbrdfKernel::kAvx2), "avx2");
}

TEST(NbrdfKernel, Avx2MatchesPortableOnAllPublishedNetworks) {
  REQUIRE_AVX2_OR_CHECK_PORTABLE();
  const std::vector<std::string> paths = all_networks();
  ASSERT_EQ(paths.size(), 108u) << "expected 100 MERL + 8 Nielsen networks under " << kData;
  // 4099 samples: 128 full blocks of 32 and a partial one; the inputs strided (ldx > n) to catch
  // a kernel that assumes packed rows. Half the samples are inputs of random angles (as the
  // networks see them), half with those inputs perturbed by up to +-0.25 each (x[1] != 0 too, so
  // every weight matters; farther out some networks' exp(x) - 1 overflows).
  constexpr std::size_t n = 4099, ldx = n + 13, ldy = n + 7;
  std::mt19937_64 rng(2021);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<float> x(6 * ldx, 0.0f);
  for (std::size_t s = 0; s < n; ++s) {
    if (s % 2 == 0) {
      const double th = u(rng) * merl::kPi / 2, td = u(rng) * merl::kPi / 2, pd = u(rng) * 2 * merl::kPi;
      const double v[6] = {std::sin(th), 0.0, std::cos(th), std::sin(td) * std::cos(pd), std::sin(td) * std::sin(pd),
                           std::cos(td)};
      for (int i = 0; i < 6; ++i) x[i * ldx + s] = float(v[i]);
    } else {
      const double th = u(rng) * merl::kPi / 2, td = u(rng) * merl::kPi / 2, pd = u(rng) * 2 * merl::kPi;
      const double v[6] = {std::sin(th), 0.0, std::cos(th), std::sin(td) * std::cos(pd), std::sin(td) * std::sin(pd),
                           std::cos(td)};
      for (int i = 0; i < 6; ++i) x[i * ldx + s] = float(v[i] + 0.5 * u(rng) - 0.25);
    }
  }
  double worst = 0.0;
  std::string worst_at;
  std::size_t overflows = 0;
  for (const std::string& path : paths) {
    const NbrdfNetwork net = NbrdfNetwork::load(path);
    std::vector<float> yp(3 * ldy, -7.0f), ya(3 * ldy, -7.0f);
    nbrdf_forward_portable(layers_of(net), x.data(), ldx, n, yp.data(), ldy);
    nbrdf_forward_avx2(layers_of(net), x.data(), ldx, n, ya.data(), ldy);
    for (int c = 0; c < 3; ++c) {
      for (std::size_t s = 0; s < n; ++s) {
        const double p = yp[c * ldy + s], a = ya[c * ldy + s];
        if (!std::isfinite(p) || !std::isfinite(a)) {  // exp overflow far off the physical inputs
          ASSERT_EQ(a, p) << path << " sample " << s << " channel " << c << " (both must overflow to +inf)";
          ++overflows;
          continue;
        }
        const double tol = kernel_tolerance(abs_pass(net, &x[s], ldx, c), p);
        ASSERT_LE(std::abs(a - p), tol) << path << " sample " << s << " channel " << c << ": avx2 " << a
                                        << ", portable " << p;
        if (std::abs(a - p) / tol > worst) worst = std::abs(a - p) / tol, worst_at = path;
      }
      // Nothing written past n (the padding lanes of the last block are not stored).
      for (std::size_t s = n; s < ldy; ++s) ASSERT_EQ(ya[c * ldy + s], -7.0f);
    }
  }
  std::cout << "worst |avx2 - portable| / bound = " << worst << " (" << fs::path(worst_at).stem().string() << "); "
            << overflows << " of " << 108 * 3 * n << " outputs +inf in both\n";
  EXPECT_LT(overflows, 108 * 3 * n / 100);
}

TEST(NbrdfKernel, NonFiniteInputsGiveNonFiniteOutputsInBothKernels) {
  REQUIRE_AVX2_OR_CHECK_PORTABLE();
  const NbrdfNetwork net = NbrdfNetwork::load(kData + "/merl_nbrdf/alum-bronze.h5");
  constexpr std::size_t n = 40;
  std::vector<float> x(6 * n, 0.5f);
  x[0 * n + 3] = std::numeric_limits<float>::quiet_NaN();
  x[5 * n + 17] = std::numeric_limits<float>::quiet_NaN();
  x[2 * n + 35] = std::numeric_limits<float>::infinity();  // partial block
  std::vector<float> yp(3 * n), ya(3 * n);
  nbrdf_forward_portable(layers_of(net), x.data(), n, n, yp.data(), n);
  nbrdf_forward_avx2(layers_of(net), x.data(), n, n, ya.data(), n);
  for (std::size_t s = 0; s < n; ++s)
    for (int c = 0; c < 3; ++c) {
      const bool bad = s == 3 || s == 17 || s == 35;
      EXPECT_EQ(std::isfinite(yp[c * n + s]), !bad) << "portable sample " << s;
      EXPECT_EQ(std::isfinite(ya[c * n + s]), !bad) << "avx2 sample " << s;
    }
}

// Both kernels' expm1 against libm's in double: a dense sweep over the whole finite range of
// results plus tiny arguments (expm1(x) ~ x, where exp(x) - 1 would lose every digit), then the
// special values.
static void check_expm1(void (*expm1_fn)(const float*, std::size_t, float*), const char* name) {
  std::vector<float> x;
  for (int k = 0; k <= 2000000; ++k) x.push_back(float(-20.0 + 108.7228 * k / 2000000.0));
  for (float t = 1e-30f; t < 1.0f; t *= 1.37f) x.push_back(t), x.push_back(-t);
  std::vector<float> y(x.size());
  expm1_fn(x.data(), x.size(), y.data());
  double worst = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double want = std::expm1(double(x[k]));
    const float wantf = float(want);
    if (std::isinf(wantf)) {
      ASSERT_TRUE(std::isinf(y[k]) && y[k] > 0) << name << " x " << x[k];
      continue;
    }
    const double ulp = std::ldexp(1.0, std::ilogb(wantf) - 23);  // ulp of float(want)
    const double err = std::abs(double(y[k]) - want) / ulp;
    worst = std::max(worst, err);
    ASSERT_LE(err, 2.0) << name << " x " << x[k] << ": " << y[k] << " vs " << want;
  }
  std::cout << name << " expm1: worst error " << worst << " ulp\n";
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> sx = {0.0f, -0.0f, inf, -inf, nan, 88.7f, 89.0f, -17.4f, -18.0f, -100.0f};
  std::vector<float> sy(sx.size());
  expm1_fn(sx.data(), sx.size(), sy.data());
  EXPECT_EQ(sy[0], 0.0f) << name;
  EXPECT_EQ(sy[1], 0.0f) << name;
  EXPECT_EQ(sy[2], inf) << name;
  EXPECT_EQ(sy[3], -1.0f) << name;
  EXPECT_TRUE(std::isnan(sy[4])) << name;
  EXPECT_TRUE(std::isfinite(sy[5])) << name;
  EXPECT_NEAR(sy[5] / std::expm1(double(88.7f)), 1.0, 2.5e-7) << name;
  EXPECT_EQ(sy[6], inf) << name;
  EXPECT_NEAR(sy[7], std::expm1(double(-17.4f)), 1.2e-7) << name;
  EXPECT_EQ(sy[8], -1.0f) << name;
  EXPECT_EQ(sy[9], -1.0f) << name;
}

TEST(NbrdfKernel, PortableExpm1WithinTwoUlpOfLibmInDouble) { check_expm1(nbrdf_expm1_portable, "portable"); }

TEST(NbrdfKernel, Avx2Expm1WithinTwoUlpOfLibmInDouble) {
  REQUIRE_AVX2_OR_CHECK_PORTABLE();
  check_expm1(nbrdf_expm1_avx2, "avx2");
}

TEST(NbrdfKernel, TabulationAgreesInBothModes) {
  // alum-bronze: ~0.3% of its bins are clamped, so the clamped counts are compared too.
  const NbrdfNetwork net = NbrdfNetwork::load(kData + "/merl_nbrdf/alum-bronze.h5");
  NbrdfTable fast, portable;
  {
    SimdEnv env(nullptr);
    fast = net.tabulate();
  }
  {
    SimdEnv env("off");
    portable = net.tabulate();
  }
  ASSERT_EQ(fast.table.valid, portable.table.valid);
  // Same inputs in both modes, so the kernel bound holds for the tabulated (clamped) values
  // (clamping at 0 is 1-Lipschitz), checked at every sample. A sample can be counted as clamped
  // in one mode only when its value is within the bound of 0 in both.
  float x[6];
  std::size_t near_zero = 0;
  for (int ih = 0; ih < merl::kThetaH; ++ih)
    for (int id = 0; id < merl::kThetaD; ++id)
      for (int ip = 0; ip < merl::kPhiD; ++ip) {
        const std::size_t s = merl::sample_index(ih, id, ip);
        const double th = merl::theta_h_of_bin(ih), td = merl::theta_d_of_bin(id), pd = merl::phi_d_of_bin(ip);
        const double v[6] = {std::sin(th), 0.0, std::cos(th), std::sin(td) * std::cos(pd), std::sin(td) * std::sin(pd),
                             std::cos(td)};
        for (int i = 0; i < 6; ++i) x[i] = float(v[i]);
        bool small = false;
        for (int c = 0; c < 3; ++c) {
          const double p = portable.table.at(c, s), a = fast.table.at(c, s);
          const double tol = kernel_tolerance(abs_pass(net, x, 1, c), p);
          ASSERT_LE(std::abs(a - p), tol) << "bin " << ih << " " << id << " " << ip << " channel " << c;
          small |= p <= tol;
        }
        near_zero += small;
      }
  const std::size_t lo = std::min(fast.clamped, portable.clamped), hi = std::max(fast.clamped, portable.clamped);
  EXPECT_LE(hi - lo, near_zero);
  EXPECT_GT(portable.clamped, 0u);
}
