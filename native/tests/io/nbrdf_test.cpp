#include "brdfmix/io/nbrdf.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/merl_grid.h"

using namespace brdfmix;
namespace fs = std::filesystem;

namespace {

const std::string kData = BRDFMIX_SHARED_DATA;
const std::string kAlum = kData + "/merl_nbrdf/alum-bronze.h5";

// Independent reference: the network written out as plain loops in double, from the README's
// definition (y = x @ kernel + bias, ReLU, ReLU, linear, exp(x) - 1), inputs from the angles.
std::array<double, 3> reference_forward(const NbrdfNetwork& net, double th, double td, double pd) {
  const double x[6] = {std::sin(th), 0.0, std::cos(th), std::sin(td) * std::cos(pd), std::sin(td) * std::sin(pd),
                       std::cos(td)};
  double h1[21], h2[21];
  for (int o = 0; o < 21; ++o) {
    double s = net.b1()(o);
    for (int i = 0; i < 6; ++i) s += x[i] * net.W1()(i, o);
    h1[o] = s > 0 ? s : 0;
  }
  for (int o = 0; o < 21; ++o) {
    double s = net.b2()(o);
    for (int i = 0; i < 21; ++i) s += h1[i] * net.W2()(i, o);
    h2[o] = s > 0 ? s : 0;
  }
  std::array<double, 3> y{};
  for (int o = 0; o < 3; ++o) {
    double s = net.b3()(o);
    for (int i = 0; i < 21; ++i) s += h2[i] * net.W3()(i, o);
    y[o] = std::exp(s) - 1.0;
  }
  return y;
}

// Float32 rounding bound for one output: the pre-activation is a sum of terms whose magnitudes
// add up to at most A (the same pass on |x|, |W|, |b|), so its float32 error is a small multiple
// of eps * A, and exp turns that into (1 + y) * eps * A. Measured ratios stay below 1.5 on the
// real networks; 8 leaves room without hiding a wrong input (a bin off by one moves values by %).
double float32_tolerance(const NbrdfNetwork& net, double th, double td, double pd, int channel, double y) {
  const double x[6] = {std::sin(th), 0.0, std::cos(th), std::sin(td) * std::cos(pd), std::sin(td) * std::sin(pd),
                       std::cos(td)};
  double a1[21], a2[21];
  for (int o = 0; o < 21; ++o) {
    a1[o] = std::abs(net.b1()(o));
    for (int i = 0; i < 6; ++i) a1[o] += std::abs(x[i] * net.W1()(i, o));
  }
  for (int o = 0; o < 21; ++o) {
    a2[o] = std::abs(net.b2()(o));
    for (int i = 0; i < 21; ++i) a2[o] += a1[i] * std::abs(net.W2()(i, o));
  }
  double a3 = std::abs(net.b3()(channel));
  for (int i = 0; i < 21; ++i) a3 += a2[i] * std::abs(net.W3()(i, channel));
  return 1e-5 * std::abs(y) + 8.0 * 1.1920929e-7 * (1.0 + std::abs(y)) * a3;
}

// A fresh temporary folder per test, removed afterwards.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    // The object's address keeps concurrent test processes (ctest -j) apart.
    path_ = fs::temp_directory_path() /
            ("brdfmix_nbrdf_" + tag + "_" + std::to_string(reinterpret_cast<std::uintptr_t>(this)));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

// Copies alum-bronze.{h5,json} into dir under `stem`; returns the new .h5 path.
fs::path copy_pair(const fs::path& dir, const std::string& stem) {
  const fs::path h5 = dir / fs::u8path(stem + ".h5");
  fs::copy_file(fs::u8path(kAlum), h5);
  fs::copy_file(fs::u8path(kData + "/merl_nbrdf/alum-bronze.json"), dir / fs::u8path(stem + ".json"));
  fs::permissions(h5, fs::perms::owner_read | fs::perms::owner_write, fs::perm_options::add);
  fs::permissions(dir / fs::u8path(stem + ".json"), fs::perms::owner_read | fs::perms::owner_write,
                  fs::perm_options::add);
  return h5;
}

// Replaces every occurrence of `from` by `to` (same length) and returns how many there were.
int patch_all(std::string& bytes, const std::string& from, const std::string& to) {
  int n = 0;
  for (std::size_t p = bytes.find(from); p != std::string::npos; p = bytes.find(from, p + 1), ++n)
    bytes.replace(p, from.size(), to);
  return n;
}

std::string u64_pair(uint64_t a, uint64_t b) {
  std::string s(16, '\0');
  for (int i = 0; i < 8; ++i) {
    s[i] = char((a >> (8 * i)) & 0xFF);
    s[8 + i] = char((b >> (8 * i)) & 0xFF);
  }
  return s;
}

// Expects `open` to throw E whose message names `file`, and nothing to be printed meanwhile.
template <typename E>
void expect_error(const fs::path& file, const std::function<void()>& open, const std::string& fragment) {
  testing::internal::CaptureStderr();
  try {
    open();
    const std::string err = testing::internal::GetCapturedStderr();
    ADD_FAILURE() << "no exception for " << file;
  } catch (const E& e) {
    const std::string err = testing::internal::GetCapturedStderr();
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file.filename().u8string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(fragment), std::string::npos) << "expected '" << fragment << "' in: " << msg;
    EXPECT_EQ(err, "") << "printed to stderr";
  } catch (const std::exception& e) {
    testing::internal::GetCapturedStderr();
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

}  // namespace

TEST(Nbrdf, OpensRealFileWithNameKindSourceAndShapes) {
  const MaterialPtr m = open_nbrdf_material(kAlum);
  EXPECT_EQ(m->name(), "alum-bronze");
  EXPECT_EQ(m->kind(), "nbrdf");
  EXPECT_EQ(m->source(), kAlum);
  const auto& net = dynamic_cast<const NbrdfMaterial&>(*m).network();
  EXPECT_EQ(net.W1().rows(), 6);
  EXPECT_EQ(net.W1().cols(), 21);
  EXPECT_EQ(net.W2().rows(), 21);
  EXPECT_EQ(net.W2().cols(), 21);
  EXPECT_EQ(net.W3().rows(), 21);
  EXPECT_EQ(net.W3().cols(), 3);
  EXPECT_EQ(net.b1().size(), 21);
  EXPECT_EQ(net.b2().size(), 21);
  EXPECT_EQ(net.b3().size(), 3);
  // Values read from the same file with h5py (input-major kernels: W[input][unit]).
  EXPECT_FLOAT_EQ(net.W1()(0, 0), -1.8908807039260864f);
  EXPECT_FLOAT_EQ(net.W2()(20, 20), -0.3343934714794159f);
  EXPECT_FLOAT_EQ(net.W3()(4, 1), -0.010938935913145542f);
  EXPECT_FLOAT_EQ(net.b3()(0), 0.19426970183849335f);
  EXPECT_FLOAT_EQ(net.b3()(1), 0.11425043642520905f);
  EXPECT_FLOAT_EQ(net.b3()(2), 0.08655263483524323f);
}

TEST(Nbrdf, ForwardPassMatchesHandComputedValue) {
  const NbrdfNetwork net = NbrdfNetwork::load(kAlum);
  const double th = 0.3, td = 0.7, pd = 1.1;
  // exp(x) - 1 of the h5py + numpy pass in float64 at (0.3, 0.7, 1.1).
  const double numpy_value[3] = {0.046004593067592525, 0.03548903013177762, 0.026678386053063052};
  const auto loops = reference_forward(net, th, td, pd);
  NbrdfNetwork::Inputs X(1, 6);
  X << float(std::sin(th)), 0.0f, float(std::cos(th)), float(std::sin(td) * std::cos(pd)),
      float(std::sin(td) * std::sin(pd)), float(std::cos(td));
  NbrdfNetwork::Outputs Y;
  net.forward(X, Y);
  ASSERT_EQ(Y.rows(), 1);
  const NbrdfEvaluation e = net.evaluate({th}, {td}, {pd});
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(loops[c], numpy_value[c], 1e-12);
    const double tol = float32_tolerance(net, th, td, pd, c, numpy_value[c]);
    EXPECT_NEAR(Y(0, c), numpy_value[c], tol);
    EXPECT_NEAR(e.rgb[c], numpy_value[c], tol);
  }
  EXPECT_EQ(e.valid[0], 1);
  EXPECT_EQ(e.clamped, 0u);
}

TEST(Nbrdf, TableMatchesReferenceAtRandomBinsAndIsNonNegative) {
  const NbrdfNetwork net = NbrdfNetwork::load(kAlum);
  const NbrdfTable t = net.tabulate();
  ASSERT_EQ(t.table.values.size(), merl::kValues);
  ASSERT_EQ(t.table.valid.size(), merl::kSamples);
  EXPECT_EQ(t.table.valid_count(), merl::kSamples);
  for (float v : t.table.values) ASSERT_GE(v, 0.0f);
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> bi(0, merl::kThetaH - 1), bj(0, merl::kThetaD - 1), bk(0, merl::kPhiD - 1);
  for (int n = 0; n < 20000; ++n) {
    const int i = bi(rng), j = bj(rng), k = bk(rng);
    const double th = merl::theta_h_of_bin(i), td = merl::theta_d_of_bin(j), pd = merl::phi_d_of_bin(k);
    const auto ref = reference_forward(net, th, td, pd);
    const std::size_t s = merl::sample_index(i, j, k);
    for (int c = 0; c < 3; ++c) {
      const double want = std::max(ref[c], 0.0);
      ASSERT_NEAR(t.table.at(c, s), want, float32_tolerance(net, th, td, pd, c, want))
          << "bin " << i << " " << j << " " << k << " channel " << c;
    }
  }
}

TEST(Nbrdf, ClampedCountMatchesNegativeReferenceOutputs) {
  const NbrdfNetwork net = NbrdfNetwork::load(kAlum);
  const NbrdfTable t = net.tabulate();
  // Samples whose reference output is clearly negative must be counted; clearly positive ones not.
  std::size_t surely_negative = 0, maybe_negative = 0;
  for (int i = 0; i < merl::kThetaH; ++i)
    for (int j = 0; j < merl::kThetaD; ++j)
      for (int k = 0; k < merl::kPhiD; ++k) {
        const auto y = reference_forward(net, merl::theta_h_of_bin(i), merl::theta_d_of_bin(j), merl::phi_d_of_bin(k));
        const double lo = std::min({y[0], y[1], y[2]});
        surely_negative += lo < -1e-6;
        maybe_negative += lo < 1e-6;
      }
  EXPECT_GT(surely_negative, 1000u);  // alum-bronze dips below 0 in ~0.3% of bins
  EXPECT_GE(t.clamped, surely_negative);
  EXPECT_LE(t.clamped, maybe_negative);
}

TEST(Nbrdf, SlicePlaneEqualsTablePlane) {
  const MaterialPtr m = open_nbrdf_material(kData + "/nielsen_nbrdf/bluebook.h5");
  const TabularBrdf table = m->table();
  const SlicePlane fast = m->slice_plane();
  const SlicePlane from_table = slice_plane_of(table);
  ASSERT_EQ(fast.rgb.size(), from_table.rgb.size());
  for (std::size_t px = 0; px < fast.valid.size(); ++px) {
    EXPECT_EQ(fast.valid[px], from_table.valid[px]);
    for (int c = 0; c < 3; ++c) {
      const float a = fast.rgb[px * 3 + c], b = from_table.rgb[px * 3 + c];
      ASSERT_NEAR(a, b, 1e-6f * (1.0f + std::abs(b))) << "pixel " << px;
    }
  }
}

TEST(Nbrdf, EvaluateAtBinAnglesEqualsTable) {
  const NbrdfNetwork net = NbrdfNetwork::load(kAlum);
  const NbrdfTable t = net.tabulate();
  std::vector<double> th, td, pd;
  std::vector<std::size_t> s;
  for (int i = 0; i < merl::kThetaH; i += 7)
    for (int j = 0; j < merl::kThetaD; j += 5)
      for (int k = 0; k < merl::kPhiD; k += 11) {
        th.push_back(merl::theta_h_of_bin(i));
        td.push_back(merl::theta_d_of_bin(j));
        pd.push_back(merl::phi_d_of_bin(k));
        s.push_back(merl::sample_index(i, j, k));
      }
  const NbrdfEvaluation e = net.evaluate(th, td, pd);
  ASSERT_EQ(e.rgb.size(), 3 * th.size());
  for (std::size_t n = 0; n < s.size(); ++n)
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(e.rgb[n * 3 + c], t.table.at(c, s[n]), 1e-6f * (1 + t.table.at(c, s[n])));
}

TEST(Nbrdf, EvaluateAtContinuousAnglesMatchesReferenceWhateverTheBatch) {
  // Random angles (phi_d over a full turn, evaluated as given), one call of 10,000 rows (several
  // batches and threads) against single-row calls and the double-precision loops.
  const NbrdfNetwork net = NbrdfNetwork::load(kAlum);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> th(10000), td(10000), pd(10000);
  for (std::size_t n = 0; n < th.size(); ++n) {
    th[n] = u(rng) * merl::kPi / 2;
    td[n] = u(rng) * merl::kPi / 2;
    pd[n] = u(rng) * 2 * merl::kPi;
  }
  const NbrdfEvaluation all = net.evaluate(th, td, pd);
  for (std::size_t n = 0; n < th.size(); n += 997) {
    const NbrdfEvaluation one = net.evaluate({th[n]}, {td[n]}, {pd[n]});
    const auto ref = reference_forward(net, th[n], td[n], pd[n]);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(one.rgb[c], all.rgb[n * 3 + c], 1e-6f * (1 + all.rgb[n * 3 + c]));
      EXPECT_NEAR(all.rgb[n * 3 + c], std::max(ref[c], 0.0),
                  float32_tolerance(net, th[n], td[n], pd[n], c, std::max(ref[c], 0.0)));
    }
  }
}

TEST(Nbrdf, EvaluateRejectsMismatchedLengths) {
  const NbrdfNetwork net = NbrdfNetwork::load(kAlum);
  EXPECT_THROW(net.evaluate({0.1, 0.2}, {0.1}, {0.1, 0.2}), InvalidArgument);
}

TEST(Nbrdf, ConstructorRejectsWrongShapesAndNonFiniteWeights) {
  using M = NbrdfNetwork::Matrix;
  using V = NbrdfNetwork::Vector;
  EXPECT_THROW(NbrdfNetwork(M::Zero(6, 20), V::Zero(21), M::Zero(21, 21), V::Zero(21), M::Zero(21, 3), V::Zero(3)),
               InvalidArgument);
  M w2 = M::Zero(21, 21);
  w2(3, 4) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(NbrdfNetwork(M::Zero(6, 21), V::Zero(21), w2, V::Zero(21), M::Zero(21, 3), V::Zero(3)), InvalidArgument);
}

TEST(Nbrdf, PathWithSpacesAndNonAsciiBytes) {
  TempDir dir("unicode");
  const fs::path sub = dir.path() / fs::u8path(u8"d\u00e9j\u00e0 vu folder");
  fs::create_directories(sub);
  const fs::path h5 = copy_pair(sub, u8"\u00e5lum br\u00f6nze");
  const MaterialPtr m = open_nbrdf_material(h5.u8string());
  EXPECT_EQ(m->name(), u8"\u00e5lum br\u00f6nze");
  EXPECT_EQ(m->source(), h5.u8string());
  const SlicePlane a = m->slice_plane(), b = open_nbrdf_material(kAlum)->slice_plane();
  EXPECT_EQ(a.rgb, b.rgb);
}

// ---- bad input: each case a typed error naming the file ----

TEST(NbrdfBadInput, MissingH5) {
  TempDir dir("missing_h5");
  const fs::path h5 = dir.path() / "nothing.h5";
  expect_error<IoError>(h5, [&] { open_nbrdf_material(h5.u8string()); }, "does not exist");
}

TEST(NbrdfBadInput, MissingJson) {
  TempDir dir("missing_json");
  const fs::path h5 = copy_pair(dir.path(), "m");
  fs::remove(dir.path() / "m.json");
  expect_error<IoError>(dir.path() / "m.json", [&] { open_nbrdf_material(h5.u8string()); }, "missing");
}

TEST(NbrdfBadInput, UnparsableJson) {
  TempDir dir("bad_json");
  const fs::path h5 = copy_pair(dir.path(), "m");
  std::string j = read_bytes(dir.path() / "m.json");
  write_bytes(dir.path() / "m.json", j.substr(0, j.size() / 2));
  expect_error<FormatError>(dir.path() / "m.json", [&] { open_nbrdf_material(h5.u8string()); }, "not valid JSON");
}

TEST(NbrdfBadInput, JsonWithoutLambdaLayer) {
  TempDir dir("no_lambda");
  const fs::path h5 = copy_pair(dir.path(), "m");
  std::string j = read_bytes(dir.path() / "m.json");
  ASSERT_EQ(patch_all(j, "\"Lambda\"", "\"Dense2\""), 1);
  write_bytes(dir.path() / "m.json", j);
  expect_error<FormatError>(dir.path() / "m.json", [&] { open_nbrdf_material(h5.u8string()); }, "Lambda");
}

TEST(NbrdfBadInput, JsonUnitsDisagreeWithH5) {
  TempDir dir("units");
  const fs::path h5 = copy_pair(dir.path(), "m");
  std::string j = read_bytes(dir.path() / "m.json");
  const std::size_t p = j.find("\"units\": 21");
  ASSERT_NE(p, std::string::npos);
  j.replace(p, 11, "\"units\": 20");
  write_bytes(dir.path() / "m.json", j);
  expect_error<FormatError>(h5, [&] { open_nbrdf_material(h5.u8string()); }, "does not match");
}

// units must be a JSON integer that fits: a float beyond long long was undefined behaviour in
// nlohmann's conversion, and 21.5 was read as 21.
TEST(NbrdfBadInput, JsonUnitsThatAreNotIntegers) {
  for (const char* units : {"21.5", "1e300", "99999999999999999999"}) {
    SCOPED_TRACE(units);
    TempDir dir("units_float");
    const fs::path h5 = copy_pair(dir.path(), "m");
    std::string j = read_bytes(dir.path() / "m.json");
    const std::size_t p = j.find("\"units\": 21");
    ASSERT_NE(p, std::string::npos);
    j.replace(p, 11, std::string("\"units\": ") + units);
    write_bytes(dir.path() / "m.json", j);
    expect_error<FormatError>(dir.path() / "m.json", [&] { open_nbrdf_material(h5.u8string()); }, "units");
  }
}

TEST(NbrdfBadInput, MissingDataset) {
  TempDir dir("dataset");
  const fs::path h5 = copy_pair(dir.path(), "m");
  std::string b = read_bytes(h5);
  // The group's link name in its local heap (NUL before it), not the "dense_1/kernel:0" attribute.
  const std::size_t p = b.find(std::string("\0kernel:0", 9));
  ASSERT_NE(p, std::string::npos);
  b.replace(p + 1, 8, "kernel:9");
  write_bytes(h5, b);
  expect_error<FormatError>(h5, [&] { open_nbrdf_material(h5.u8string()); }, "no dataset 'dense_1/dense_1/kernel:0'");
}

TEST(NbrdfBadInput, WrongDatasetShape) {
  TempDir dir("shape");
  const fs::path h5 = copy_pair(dir.path(), "m");
  std::string b = read_bytes(h5);
  // dense_1's kernel dataspace: dims and max dims (6, 21) as little-endian uint64 -> (7, 21).
  ASSERT_EQ(patch_all(b, u64_pair(6, 21), u64_pair(7, 21)), 2);
  write_bytes(h5, b);
  expect_error<FormatError>(h5, [&] { open_nbrdf_material(h5.u8string()); }, "holds (7, 21)");
}

TEST(NbrdfBadInput, ConsistentButUnsupportedArchitecture) {
  TempDir dir("arch");
  const fs::path h5 = copy_pair(dir.path(), "m");
  std::string b = read_bytes(h5);
  ASSERT_EQ(patch_all(b, u64_pair(21, 3), u64_pair(21, 4)), 2);  // dense_3 kernel (21, 3) -> (21, 4)
  ASSERT_EQ(patch_all(b, u64_pair(3, 3), u64_pair(4, 4)), 1);    // dense_3 bias (3,) -> (4,)
  write_bytes(h5, b);
  std::string j = read_bytes(dir.path() / "m.json");
  ASSERT_EQ(patch_all(j, "\"units\": 3,", "\"units\": 4,"), 1);
  write_bytes(dir.path() / "m.json", j);
  expect_error<FormatError>(h5, [&] { open_nbrdf_material(h5.u8string()); }, "6-21-21-4 network");
}

TEST(NbrdfBadInput, NonFiniteWeight) {
  TempDir dir("nan");
  const fs::path h5 = copy_pair(dir.path(), "m");
  const NbrdfNetwork net = NbrdfNetwork::load(kAlum);
  std::string b = read_bytes(h5);
  // Raw float32 storage of dense_2's first three kernel values (contiguous, little-endian).
  std::string row(12, '\0');
  std::memcpy(&row[0], net.W2().data(), 12);
  const std::size_t p = b.find(row);
  ASSERT_NE(p, std::string::npos);
  const uint32_t nan_bits = 0x7fc00000u;
  std::memcpy(&b[p], &nan_bits, 4);
  write_bytes(h5, b);
  expect_error<FormatError>(h5, [&] { open_nbrdf_material(h5.u8string()); }, "non-finite weight");
}

TEST(NbrdfBadInput, NotAnHdf5File) {
  TempDir dir("garbage");
  const fs::path h5 = copy_pair(dir.path(), "m");
  std::string garbage(4096, '\0');
  std::mt19937_64 rng(5);
  for (char& ch : garbage) ch = char(rng() & 0xFF);
  write_bytes(h5, garbage);
  expect_error<FormatError>(h5, [&] { open_nbrdf_material(h5.u8string()); }, "not an HDF5 file");
}

TEST(NbrdfBadInput, TruncatedFile) {
  TempDir dir("truncated");
  const fs::path h5 = copy_pair(dir.path(), "m");
  const std::string b = read_bytes(h5);
  write_bytes(h5, b.substr(0, b.size() / 2));
  expect_error<FormatError>(h5, [&] { open_nbrdf_material(h5.u8string()); }, "truncated");
}
