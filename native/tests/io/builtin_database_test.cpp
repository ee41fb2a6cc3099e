#include "brdfmix/io/builtin_database.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <set>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"
#include "brdfmix/brdf/albedo.h"
#include "brdfmix/io/tabulate.h"

using namespace brdfmix;

namespace {
constexpr double kPi = 3.14159265358979323846;

const std::vector<MaterialPtr>& all() {
  static const std::vector<MaterialPtr> m = builtin_materials();
  return m;
}
const BuiltinMaterial& builtin(const MaterialPtr& m) { return dynamic_cast<const BuiltinMaterial&>(*m); }

const BuiltinMaterial& by_name(const std::string& name) {
  for (const auto& m : all())
    if (m->name() == name) return builtin(m);
  throw std::runtime_error("no builtin material " + name);
}

void random_direction(std::mt19937_64& rng, double w[3]) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double z = 0.001 + 0.999 * u(rng), phi = 2 * kPi * u(rng), r = std::sqrt(1 - z * z);
  w[0] = r * std::cos(phi);
  w[1] = r * std::sin(phi);
  w[2] = z;
}
}  // namespace

TEST(BuiltinDatabase, HasAtLeastSixtyUniquelyNamedMaterials) {
  ASSERT_GE(all().size(), 60u);
  std::set<std::string> names;
  for (const auto& m : all()) {
    const std::string& n = m->name();
    EXPECT_TRUE(names.insert(n).second) << "duplicate " << n;
    // kebab-case: lowercase letters and digits separated by single hyphens
    EXPECT_FALSE(n.empty());
    EXPECT_NE(n.front(), '-');
    EXPECT_NE(n.back(), '-');
    EXPECT_EQ(n.find("--"), std::string::npos) << n;
    for (char c : n) EXPECT_TRUE((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-') << n;
    EXPECT_EQ(m->kind(), "builtin");
    EXPECT_EQ(m->source(), "builtin");
  }
}

TEST(BuiltinDatabase, EveryCategoryIsPresentAndNoOther) {
  std::map<std::string, int> count;
  for (const auto& m : all()) ++count[builtin(m).category()];
  const auto categories = builtin_categories();
  for (const auto& c : categories) EXPECT_GE(count[c], 3) << c;
  EXPECT_EQ(count.size(), categories.size());
  EXPECT_GE(count["metal"], 20);
  for (const char* stem :
       {"gold", "silver", "copper", "aluminium", "chrome", "iron", "nickel", "titanium", "brass", "bronze"}) {
    int n = 0;
    for (const auto& m : all()) n += m->name().rfind(stem, 0) == 0 && builtin(m).category() == "metal";
    EXPECT_GE(n, 2) << stem << " needs several roughnesses";
  }
}

TEST(BuiltinDatabase, OrderIsFixed) {
  const auto again = builtin_materials();
  ASSERT_EQ(again.size(), all().size());
  for (std::size_t i = 0; i < again.size(); ++i) EXPECT_EQ(again[i]->name(), all()[i]->name());
}

TEST(BuiltinDatabase, EveryMaterialIsReciprocalAndNonNegative) {
  std::mt19937_64 rng(20261212);
  for (const auto& m : all()) {
    const BrdfEvaluator& f = builtin(m).evaluator();
    double max_rel = 0;
    for (int n = 0; n < 2000; ++n) {
      double wi[3], wo[3], a[3], b[3];
      random_direction(rng, wi);
      random_direction(rng, wo);
      ASSERT_TRUE(f.eval(wi, wo, a)) << m->name();
      ASSERT_TRUE(f.eval(wo, wi, b)) << m->name();
      for (int c = 0; c < 3; ++c) {
        ASSERT_TRUE(std::isfinite(a[c])) << m->name();
        ASSERT_GE(a[c], 0.0) << m->name();
        max_rel = std::max(max_rel, std::abs(a[c] - b[c]) / std::max(1e-300, std::max(a[c], b[c])));
      }
    }
    EXPECT_LE(max_rel, 1e-6) << m->name();
  }
}

TEST(BuiltinDatabase, DirectionalAlbedoAtMostOneAtEveryViewAngle) {
  // 60 view angles from 0 to 89.5 deg, every channel, every material (quadrature checked in albedo_test).
  std::vector<double> angles;
  for (int j = 0; j < 59; ++j) angles.push_back(j * 1.5 * kPi / 180);
  angles.push_back(89.5 * kPi / 180);
  const auto& mats = all();
  for (const auto& m : mats) builtin(m).evaluator();  // build models up front (serially)
  std::vector<double> worst(mats.size(), 0), best(mats.size(), 1e300);
  // One result slot per (material, angle): chunks write disjoint ranges.
  std::vector<std::array<double, 3>> res(mats.size() * angles.size());
  parallel_for(
      res.size(),
      [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i)
          res[i] = directional_albedo(builtin(mats[i / angles.size()]).evaluator(), angles[i % angles.size()], 48);
      },
      1);
  for (std::size_t i = 0; i < res.size(); ++i)
    for (double v : res[i]) {
      worst[i / angles.size()] = std::max(worst[i / angles.size()], v);
      best[i / angles.size()] = std::min(best[i / angles.size()], v);
    }
  for (std::size_t mi = 0; mi < mats.size(); ++mi) {
    EXPECT_LE(worst[mi], 1.0) << mats[mi]->name();
    EXPECT_GT(best[mi], 0.0) << mats[mi]->name();
  }
}

TEST(BuiltinDatabase, TabulationIsDeterministicAndPlaneMatchesTable) {
  for (const char* name : {"red-metallic-paint", "red-fabric-velvet", "gold-polished"}) {
    const BuiltinMaterial& m = by_name(name);
    const TabularBrdf a = m.table(), b = m.table();
    EXPECT_EQ(0, std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(float))) << name;
    EXPECT_EQ(a.valid, b.valid);
    // A freshly built catalogue (new models, new albedo tables) gives the same bits.
    for (const auto& fresh : builtin_materials())
      if (fresh->name() == name) {
        const TabularBrdf c = fresh->table();
        EXPECT_EQ(0, std::memcmp(a.values.data(), c.values.data(), a.values.size() * sizeof(float))) << name;
      }
    const SlicePlane plane = m.slice_plane(), from_table = slice_plane_of(a);
    EXPECT_EQ(0, std::memcmp(plane.rgb.data(), from_table.rgb.data(), plane.rgb.size() * sizeof(float))) << name;
    EXPECT_EQ(plane.valid, from_table.valid);
  }
}

TEST(BuiltinDatabase, PolishedGoldPeakIsFresnelOverFourPiAlphaSquared) {
  // At theta_h = theta_d = 0: D = 1 / (pi alpha^2), G2 = 1, cos_i = cos_o = 1, so
  // f = F0 / (4 pi alpha^2) with F0 = ((n-1)^2 + k^2) / ((n+1)^2 + k^2) (Johnson & Christy gold).
  const TabularBrdf t = by_name("gold-polished").table();
  const double alpha = 0.12 * 0.12;
  const double n[3] = {0.18299, 0.42108, 1.3734}, k[3] = {3.4242, 2.3459, 1.7704};
  for (int c = 0; c < 3; ++c) {
    const double f0 = ((n[c] - 1) * (n[c] - 1) + k[c] * k[c]) / ((n[c] + 1) * (n[c] + 1) + k[c] * k[c]);
    EXPECT_NEAR(t.at(c, merl::sample_index(0, 0, 0)), f0 / (4 * kPi * alpha * alpha), 1e-4 * f0 / (alpha * alpha));
  }
  // Gold is yellow: red reflects more than blue.
  EXPECT_GT(t.at(0, 0), 1.5 * t.at(2, 0));
}

TEST(BuiltinDatabase, DiffuseMaterialsLookDiffuseAndMetalsDoNot) {
  // Ratio of the specular peak to a mid-slice sample (theta_h = 45 deg bin 64, theta_d = 20 deg).
  auto ratio = [](const char* name) {
    const SlicePlane p = by_name(name).slice_plane();
    const double peak = p.rgb[(std::size_t(10) * merl::kThetaH + 0) * 3 + 1];
    const double mid = p.rgb[(std::size_t(20) * merl::kThetaH + 64) * 3 + 1];
    return peak / mid;
  };
  EXPECT_GT(ratio("chrome-polished"), 1e4);
  EXPECT_LT(ratio("white-fabric-felt"), 3.0);
  EXPECT_GT(ratio("red-plastic-glossy"), 10.0);
}

TEST(BuiltinDatabase, FullTabulationFillsTheGrid) {
  const BuiltinMaterial& m = by_name("red-metallic-paint");
  m.evaluator();
  const auto t0 = std::chrono::steady_clock::now();
  const TabularBrdf t = m.table();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("tabulating red-metallic-paint (1,458,000 samples) took %.3f s on %u threads\n", s, worker_count());
  EXPECT_GT(t.valid_count(), merl::kSamples / 2);  // the time is printed, not asserted (the bench measures it)
}

// --- builtin:N ----------------------------------------------------------------------------------
TEST(BuiltinRandom, NamesAreUniqueKebabCaseAndSayTheFamily) {
  const auto mats = builtin_random_materials(180);
  ASSERT_EQ(mats.size(), 180u);
  std::set<std::string> names;
  std::map<std::string, int> per_category;
  for (const auto& m : mats) {
    const std::string& n = m->name();
    EXPECT_TRUE(names.insert(n).second) << "duplicate " << n;
    EXPECT_EQ(n.find("--"), std::string::npos) << n;
    for (char c : n) EXPECT_TRUE((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-') << n;
    const std::string category = builtin(m).category();
    ++per_category[category];
    // The family is in the name ("metallic-paint" contains "paint"; metals say "metal").
    const std::string word = category == "metallic-paint" ? "metallic-paint" : category;
    EXPECT_NE(n.find(word), std::string::npos) << n << " is a " << category;
  }
  for (const auto& c : builtin_categories()) EXPECT_EQ(per_category[c], 20) << c;
  EXPECT_THROW(builtin_random_materials(0), InvalidArgument);
}

TEST(BuiltinRandom, DeterministicAndPrefixStable) {
  const auto small = builtin_random_materials(27), big = builtin_random_materials(90);
  for (std::size_t i = 0; i < small.size(); ++i) ASSERT_EQ(small[i]->name(), big[i]->name());
  for (std::size_t i : {0, 5, 22}) {  // a metal, a fabric, a phenolic: the same bits from either list
    const TabularBrdf a = small[i]->table(), b = big[i]->table();
    EXPECT_EQ(0, std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(float))) << small[i]->name();
  }
}

TEST(BuiltinRandom, EveryMaterialIsReciprocalNonNegativeWithAlbedoAtMostOne) {
  const auto mats = builtin_random_materials(45);  // five of each family
  std::mt19937_64 rng(7);
  for (const auto& m : mats) {
    const BrdfEvaluator& f = builtin(m).evaluator();
    for (int n = 0; n < 300; ++n) {
      double wi[3], wo[3], a[3], b[3];
      random_direction(rng, wi);
      random_direction(rng, wo);
      ASSERT_TRUE(f.eval(wi, wo, a) && f.eval(wo, wi, b)) << m->name();
      for (int c = 0; c < 3; ++c) {
        ASSERT_TRUE(std::isfinite(a[c]) && a[c] >= 0.0) << m->name();
        EXPECT_LE(std::abs(a[c] - b[c]), 1e-6 * std::max(1e-300, std::max(a[c], b[c]))) << m->name();
      }
    }
    for (double deg : {0.0, 45.0, 80.0, 89.5})
      for (double v : directional_albedo(f, deg * kPi / 180, 32)) {
        EXPECT_LE(v, 1.0) << m->name() << " at " << deg;
        EXPECT_GT(v, 0.0) << m->name() << " at " << deg;
      }
  }
}
