// The lookup texture: layout (rows padded, terms at the documented v), bake + read round trip, and
// bad files.
#include "brdfmix/fit/lut.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include "brdfmix/base/error.h"

using namespace brdfmix;

namespace {

std::string temp_dir() {
  const auto d = std::filesystem::temp_directory_path() / ("brdfmix_lut_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d.string();
}

LobeModel model3() {
  LobeModel m(2, 5, SmithG::Separable);
  m.alphas = {0.02, 0.4};
  for (int t = 0; t < 3; ++t)
    for (int b = 0; b < 5; ++b)
      for (int c = 0; c < 3; ++c) m.term(t, b)[c] = 0.1 * t + 0.01 * b + 0.001 * c + 1.0 / 3.0;
  return m;
}

}  // namespace

TEST(Lut, ImageLayoutPadsRowsAndPutsDiffuseAtTheBottom) {
  const LobeModel m = model3();
  const Image img = lut_image(m, 4);
  ASSERT_EQ(img.width, 5);
  ASSERT_EQ(img.height, 12);
  // Bilinear sample at Blender's (u, v) = ((b + 0.5) / W, (t + 0.5) / 3): v measured from the bottom.
  for (int t = 0; t < 3; ++t)
    for (int b = 0; b < 5; ++b) {
      const double v = (t + 0.5) / 3;
      const double y_from_bottom = v * img.height - 0.5;  // texel-centre coordinate
      const int y0 = int(std::floor(y_from_bottom));
      const double f = y_from_bottom - y0;
      for (int c = 0; c < 3; ++c) {
        auto at = [&](int yb) { return img.pixels[(std::size_t(img.height - 1 - yb) * img.width + b) * 3 + c]; };
        const double sample = (1 - f) * at(y0) + f * at(y0 + 1);
        EXPECT_NEAR(sample, m.term(t, b)[c], 1e-6) << t << " " << b;
      }
    }
}

TEST(Lut, BakeAndReadRoundTrip) {
  const std::string dir = temp_dir();
  const LobeModel m = model3();
  FitResult fit;
  fit.relative_error = 0.125;
  fit.objective = 2.5;
  fit.per_bin_error = {0.1, std::nan(""), 0.2, 0.3, 0.4};
  fit.filled_bins = {1};
  fit.capped_bins = {4};
  fit.cap_factors = {0.9};
  bake_lut(m, dir + "/a.exr", dir + "/a.json", R"({"method": "barycentric", "t": 0.25})", &fit);
  const LutInfo info = read_lut(dir + "/a.exr", dir + "/a.json");
  EXPECT_EQ(info.model.n_lobes, 2);
  EXPECT_EQ(info.model.n_bins, 5);
  EXPECT_EQ(info.model.smith, SmithG::Separable);
  EXPECT_EQ(info.model.alphas, m.alphas);
  for (std::size_t i = 0; i < m.diffuse.size(); ++i) EXPECT_FLOAT_EQ(float(info.model.diffuse[i]), float(m.diffuse[i]));
  for (std::size_t i = 0; i < m.lobes.size(); ++i) EXPECT_FLOAT_EQ(float(info.model.lobes[i]), float(m.lobes[i]));
  EXPECT_EQ(info.recipe_json, R"({"method":"barycentric","t":0.25})");
  EXPECT_DOUBLE_EQ(info.relative_error, 0.125);
  ASSERT_EQ(info.per_bin_error.size(), 5u);
  EXPECT_TRUE(std::isnan(info.per_bin_error[1]));
  EXPECT_EQ(info.filled_bins, std::vector<int>{1});
  EXPECT_EQ(info.capped_bins, std::vector<int>{4});
  std::filesystem::remove_all(dir);
}

TEST(Lut, RejectsBadRecipeMissingFilesAndMismatchedSidecar) {
  const std::string dir = temp_dir();
  const LobeModel m = model3();
  EXPECT_THROW(bake_lut(m, dir + "/b.exr", dir + "/b.json", "{not json"), InvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(dir + "/b.exr"));
  EXPECT_THROW(read_lut(dir + "/none.exr", dir + "/none.json"), IoError);
  bake_lut(m, dir + "/b.exr", dir + "/b.json");
  LobeModel other(1, 5);
  other.alphas = {0.1};
  bake_lut(other, dir + "/c.exr", dir + "/c.json");
  EXPECT_THROW(read_lut(dir + "/c.exr", dir + "/b.json"), FormatError);  // 3 terms expected, image has 2
  {
    std::ofstream(dir + "/d.json") << R"({"format": "something-else"})";
  }
  EXPECT_THROW(read_lut(dir + "/b.exr", dir + "/d.json"), FormatError);
  {
    std::ofstream(dir + "/e.json") << "{";
  }
  EXPECT_THROW(read_lut(dir + "/b.exr", dir + "/e.json"), FormatError);
  // A number beyond double is nlohmann's out_of_range, not a parse_error: still the sidecar's error.
  {
    std::ofstream(dir + "/g.json") << R"({"format": 1e100000})";
  }
  EXPECT_THROW(read_lut(dir + "/b.exr", dir + "/g.json"), FormatError);
  EXPECT_THROW(bake_lut(m, dir + "/h.exr", dir + "/h.json", R"({"t": 1e100000})"), InvalidArgument);
  // Integer fields take JSON integers that fit: a float beyond int was undefined behaviour in the
  // conversion (fuzz_lut's input, corpus/lut/n_lobes_beyond_int), and 2.5 was read as 2.
  {
    std::ifstream in(dir + "/b.json");
    const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto with = [&](const std::string& from, const std::string& to) {
      std::string text = good;
      const std::size_t at = text.find(from);
      EXPECT_NE(at, std::string::npos) << from;
      if (at != std::string::npos) text.replace(at, from.size(), to);
      std::ofstream(dir + "/i.json") << text;
    };
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"\"n_lobes\": 2", "\"n_lobes\": 4.4e53"},      {"\"n_lobes\": 2", "\"n_lobes\": 2.5"},
        {"\"n_bins\": ", "\"n_bins\": 1e20, \"x\": "},  {"\"rows_per_term\": ", "\"rows_per_term\": \"4\", \"x\": "},
        {"\"n_lobes\": 2", "\"n_lobes\": 99999999999"},
    };
    const std::vector<std::string> expected = {
        "field n_lobes must be an integer, got 4.4e+53", "field n_lobes must be an integer, got 2.5",
        "field n_bins must be an integer, got 1e+20", "field layout.rows_per_term must be an integer, got string",
        "field n_lobes = 99999999999 is out of range"};
    for (std::size_t c = 0; c < cases.size(); ++c) {
      SCOPED_TRACE(cases[c].second);
      with(cases[c].first, cases[c].second);
      try {
        read_lut(dir + "/b.exr", dir + "/i.json");
        ADD_FAILURE() << "no FormatError";
      } catch (const FormatError& e) {
        EXPECT_NE(std::string(e.what()).find(expected[c]), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("i.json"), std::string::npos) << e.what();
      }
    }
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/h.exr"));
  LobeModel bad = m;
  bad.alphas[0] = 2.0;
  EXPECT_THROW(bake_lut(bad, dir + "/f.exr", dir + "/f.json"), InvalidArgument);
  std::filesystem::remove_all(dir);
}

// ---- Fresnel terms: the renderable set, and their rows in the LUT

namespace {

// K = 2 lobes, W = 3 nodes, Fresnel IOR 1.5 (and a sheen lobe when asked), inside the renderable set:
// c_f's largest channel w <= 1 and c_k >= w - c_f per channel.
LobeModel fresnel_model(bool sheen) {
  LobeModel m(2, 3);
  m.alphas = {0.05, 0.5};
  if (sheen) m.set_sheen(0.3);
  m.set_fresnel(1.5);
  for (int b = 0; b < 3; ++b) {
    for (int c = 0; c < 3; ++c) m.term(0, b)[c] = 0.2 + 0.1 * c;
    for (int k = 0; k < 2; ++k) {
      double* cf = m.term(m.fresnel_term(k), b);
      cf[0] = 0.9 - 0.1 * b;
      cf[1] = 0.5 * (k + 1) * 0.6;
      cf[2] = 0.05 * b;
      double* ck = m.term(k + 1, b);
      for (int c = 0; c < 3; ++c) ck[c] = cf[0] - cf[c] + 0.01 * (c + k);  // above the bound
    }
    if (sheen)
      for (int c = 0; c < 3; ++c) m.term(3, b)[c] = 0.4;
  }
  return m;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(LutFresnel, RenderableCheckBoundsTheColoursAndNamesLobeNodeAndChannel) {
  LobeModel m = fresnel_model(false);
  check_fresnel_renderable(m);
  // Inside the set, the node group's colours are in range: C = 1 - c_f / w in [0, 1], g = c_k - (w - c_f) >= 0.
  for (int k = 0; k < 2; ++k)
    for (int b = 0; b < 3; ++b) {
      const double* cf = m.term(m.fresnel_term(k), b);
      const double w = std::max({cf[0], cf[1], cf[2]});
      for (int c = 0; c < 3; ++c) {
        EXPECT_GE(1 - cf[c] / w, 0.0);
        EXPECT_LE(1 - cf[c] / w, 1.0);
        EXPECT_GE(m.term(k + 1, b)[c] - (w - cf[c]), 0.0);
      }
    }
  LobeModel none(2, 3);  // no Fresnel terms: nothing to check
  check_fresnel_renderable(none);

  LobeModel big = m;
  big.term(big.fresnel_term(1), 2)[0] = 1.01;  // w > 1: more than the Mix Shader's factor
  big.term(2, 2)[1] = big.term(2, 2)[2] = 5.0;
  std::string e = error_of([&] { check_fresnel_renderable(big); });
  EXPECT_NE(e.find("lobe 2, node 2"), std::string::npos) << e;
  EXPECT_NE(e.find("> 1"), std::string::npos) << e;
  big.term(big.fresnel_term(1), 2)[0] = 1 + 0.5 * kFresnelRenderableTolerance;  // within the tolerance
  check_fresnel_renderable(big);
  big.term(big.fresnel_term(1), 2)[0] = 1 + 2 * kFresnelRenderableTolerance;
  EXPECT_THROW(check_fresnel_renderable(big), InvalidArgument);

  LobeModel low = m;  // lobe 1, node 1, G: c_k below w - c_f
  const double* cf = low.term(low.fresnel_term(0), 1);
  low.term(1, 1)[1] = cf[0] - cf[1] - 1e-3;
  e = error_of([&] { check_fresnel_renderable(low); });
  EXPECT_NE(e.find("lobe 1, node 1"), std::string::npos) << e;
  EXPECT_NE(e.find("channel G"), std::string::npos) << e;
  low.term(1, 1)[1] = cf[0] - cf[1] - 0.5 * kFresnelRenderableTolerance;
  check_fresnel_renderable(low);
}

TEST(LutFresnel, BakeAppendsTheFresnelRowsAndReadsThemBack) {
  const std::string dir = temp_dir();
  const LobeModel m = fresnel_model(true);
  ASSERT_EQ(m.n_terms(), 6);  // diffuse, 2 lobes, sheen, 2 Fresnel
  const Image img = lut_image(m, 2);
  ASSERT_EQ(img.height, 12);
  // Term t at Blender's v = (t + 0.5) / 6, v from the bottom row: Fresnel term k (t = 4 + k) rows.
  for (int k = 0; k < 2; ++k)
    for (int b = 0; b < 3; ++b)
      for (int r = 0; r < 2; ++r) {
        const int row_from_bottom = (4 + k) * 2 + r;
        const int file_row = img.height - 1 - row_from_bottom;
        for (int c = 0; c < 3; ++c)
          EXPECT_FLOAT_EQ(img.pixels[(std::size_t(file_row) * 3 + b) * 3 + c], float(m.fresnel[(k * 3 + b) * 3 + c]));
      }
  bake_lut(m, dir + "/f.exr", dir + "/f.json");
  {
    std::ifstream in(dir + "/f.json");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("\"fresnel_ior\": 1.5"), std::string::npos);
    EXPECT_NE(text.find("\"fresnel2\""), std::string::npos);
  }
  const LutInfo info = read_lut(dir + "/f.exr", dir + "/f.json");
  EXPECT_EQ(info.model.fresnel_ior, 1.5);
  EXPECT_EQ(info.model.sheen_sigma, 0.3);
  ASSERT_EQ(info.model.fresnel.size(), m.fresnel.size());
  for (std::size_t i = 0; i < m.fresnel.size(); ++i) EXPECT_FLOAT_EQ(float(info.model.fresnel[i]), float(m.fresnel[i]));
  for (std::size_t i = 0; i < m.sheen.size(); ++i) EXPECT_FLOAT_EQ(float(info.model.sheen[i]), float(m.sheen[i]));
  // The same BRDF: a grazing pair where S is large.
  const double wi[3] = {0.9, 0.0, 0.43589}, wo[3] = {-0.6, 0.1, 0.79373};
  double a[3], b[3];
  m.eval(wi, wo, a);
  info.model.eval(wi, wo, b);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(b[c], a[c], 1e-6 * a[c]);

  // Not renderable: refused before any file is written. The retro term stays refused.
  LobeModel bad = m;
  bad.term(bad.fresnel_term(0), 0)[2] = 1.5;
  EXPECT_THROW(bake_lut(bad, dir + "/g.exr", dir + "/g.json"), InvalidArgument);
  EXPECT_FALSE(std::filesystem::exists(dir + "/g.exr"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/g.json"));
  LobeModel retro = m;
  retro.set_retro(true);
  EXPECT_THROW(bake_lut(retro, dir + "/r.exr", dir + "/r.json"), InvalidArgument);
  std::filesystem::remove_all(dir);
}
