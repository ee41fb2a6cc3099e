#include "brdfmix/io/merl_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "brdfmix/base/error.h"
#include "test_util.h"

using namespace brdfmix;
using brdfmix_test::TempDir;

namespace {

// A MERL file written by hand (not by write_merl), from stored float64 values.
std::vector<char> handmade_merl(const std::vector<double>& stored, const int32_t dims[3]) {
  std::vector<char> bytes(12 + stored.size() * 8);
  std::memcpy(bytes.data(), dims, 12);
  std::memcpy(bytes.data() + 12, stored.data(), stored.size() * 8);
  return bytes;
}

std::vector<double> random_stored(unsigned seed) {
  std::vector<double> v(merl::kValues);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 5000.0);
  for (auto& x : v) x = u(rng);  // full float64 precision: not representable in float32
  return v;
}

const int32_t kDims[3] = {90, 90, 180};

}  // namespace

TEST(MerlIo, WriteReadWriteIsBitExact) {
  TempDir dir;
  const TabularBrdf t = brdfmix_test::random_table(1);
  write_merl(dir.file("a.binary"), t);
  const TabularBrdf back = read_merl(dir.file("a.binary"));
  EXPECT_EQ(0, std::memcmp(back.values.data(), t.values.data(), t.values.size() * sizeof(float)));
  EXPECT_EQ(back.valid, t.valid);
  write_merl(dir.file("b.binary"), back);
  EXPECT_EQ(brdfmix_test::file_bytes(dir.file("a.binary")), brdfmix_test::file_bytes(dir.file("b.binary")));
}

TEST(MerlIo, DecodesScaleAndLayoutOfAHandmadeFile) {
  TempDir dir;
  std::vector<double> stored = random_stored(2);
  brdfmix_test::write_bytes(dir.file("m.binary"), handmade_merl(stored, kDims));
  const TabularBrdf t = read_merl(dir.file("m.binary"));
  std::mt19937 rng(3);
  for (int n = 0; n < 2000; ++n) {
    const int th = int(rng() % 90), td = int(rng() % 90), pd = int(rng() % 180), c = int(rng() % 3);
    const std::size_t flat = std::size_t(pd) + 180 * (std::size_t(td) + 90 * std::size_t(th));
    EXPECT_EQ(t.at(c, merl::sample_index(th, td, pd)),
              float(stored[c * merl::kSamples + flat] * merl::kChannelScale[c]));
  }
}

TEST(MerlIo, ExportOfAMerlMaterialCopiesTheFileBitExactly) {
  TempDir dir;
  std::vector<double> stored = random_stored(4);
  stored[17] = -1.0;  // MERL's missing-sample marker survives the copy
  stored[18] = -0.25;
  const auto original = handmade_merl(stored, kDims);
  brdfmix_test::write_bytes(dir.file("src.binary"), original);
  const MaterialPtr m = open_merl_material(dir.file("src.binary"));
  export_merl(*m, dir.file("copy.binary"));
  EXPECT_EQ(brdfmix_test::file_bytes(dir.file("copy.binary")), original);
}

TEST(MerlIo, NegativeNanAndInfSamplesAreInvalidNotNumbers) {
  TempDir dir;
  std::vector<double> stored(merl::kValues, 1500.0);
  stored[5] = -1.0;                                                       // R of sample 5
  stored[merl::kSamples + 6] = std::numeric_limits<double>::quiet_NaN();  // G of sample 6
  stored[2 * merl::kSamples + 7] = std::numeric_limits<double>::infinity();
  brdfmix_test::write_bytes(dir.file("m.binary"), handmade_merl(stored, kDims));
  const TabularBrdf t = read_merl(dir.file("m.binary"));
  EXPECT_EQ(t.valid_count(), merl::kSamples - 3);
  for (std::size_t s : {5, 6, 7}) {
    EXPECT_FALSE(t.valid[s]);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(t.at(c, s), 0.0f);
  }
  EXPECT_TRUE(t.valid[8]);
  EXPECT_FLOAT_EQ(t.at(0, 8), 1.0f);
}

TEST(MerlIo, TruncatedFilesAreFormatErrors) {
  TempDir dir;
  auto bytes = handmade_merl(random_stored(5), kDims);
  for (std::size_t size : {std::size_t(0), std::size_t(7), std::size_t(12), bytes.size() / 2, bytes.size() - 1}) {
    brdfmix_test::write_bytes(dir.file("t.binary"),
                              std::vector<char>(bytes.begin(), bytes.begin() + std::ptrdiff_t(size)));
    EXPECT_THROW(MerlFile(dir.file("t.binary")), FormatError) << size;
  }
  bytes.push_back(0);  // trailing data
  brdfmix_test::write_bytes(dir.file("t.binary"), bytes);
  try {
    MerlFile f(dir.file("t.binary"));
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("trailing"), std::string::npos);
  }
}

TEST(MerlIo, WrongHeaderDimensionsAreRefusedBeforeAllocating) {
  TempDir dir;
  // Dimensions whose product overflows int32 and would allocate terabytes: refused from the header.
  for (auto dims : {std::array<int32_t, 3>{90, 90, 360}, std::array<int32_t, 3>{1 << 30, 1 << 30, 4},
                    std::array<int32_t, 3>{-90, 90, 180}, std::array<int32_t, 3>{0, 0, 0}}) {
    std::vector<char> bytes(64, 0);
    std::memcpy(bytes.data(), dims.data(), 12);
    brdfmix_test::write_bytes(dir.file("d.binary"), bytes);
    try {
      MerlFile f(dir.file("d.binary"));
      FAIL();
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find("header dimensions"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("d.binary"), std::string::npos);
    }
  }
}

TEST(MerlIo, MissingAndFolderPathsAreIoErrors) {
  TempDir dir;
  EXPECT_THROW(MerlFile(dir.file("absent.binary")), IoError);
  std::filesystem::create_directories(dir.path() / "folder.binary");
  EXPECT_THROW(MerlFile(dir.file("folder.binary")), IoError);
}

TEST(MerlIo, NonAsciiAndSpacesInPaths) {
  TempDir dir;
  const std::string path = dir.file("caf\xc3\xa9 blue paint.binary");
  write_merl(path, brdfmix_test::random_table(6));
  EXPECT_EQ(open_merl_material(path)->name(), "caf\xc3\xa9 blue paint");
  EXPECT_EQ(read_merl(path).valid_count(), brdfmix_test::random_table(6).valid_count());
}

TEST(MerlIo, FailedWriteLeavesNoFileAndKeepsTheOldOne) {
  TempDir dir;
  const std::string target = dir.file("keep.binary");
  write_merl(target, brdfmix_test::random_table(7));
  const auto before = brdfmix_test::file_bytes(target);
  EXPECT_THROW(write_merl(dir.file("no-such-folder/x.binary"), brdfmix_test::random_table(8)), IoError);
  TabularBrdf wrong;
  wrong.values.resize(10);
  EXPECT_THROW(write_merl(target, wrong), InvalidArgument);
  EXPECT_EQ(brdfmix_test::file_bytes(target), before);
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);  // no temporary left behind
}

TEST(MerlIo, SlicePlaneReadsTheSamePixelsAsTheTable) {
  TempDir dir;
  write_merl(dir.file("p.binary"), brdfmix_test::random_table(9));
  const MerlFile f(dir.file("p.binary"));
  const SlicePlane a = f.slice_plane(), b = slice_plane_of(f.table());
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_EQ(a.valid, b.valid);
}

TEST(TabularBrdf, MerlBinLookupTakesTheBinContainingTheAngle) {
  TabularBrdf t;
  for (std::size_t s = 0; s < merl::kSamples; ++s)
    for (int c = 0; c < 3; ++c) t.at(c, s) = float(s);
  // theta_h just above bin 10's start, theta_d in bin 30, phi_d in bin 100.
  const double th = merl::theta_h_of_bin(10) + 1e-6, td = merl::theta_d_of_bin(30) + 0.001,
               pd = merl::phi_d_of_bin(100) + 0.001;
  double wi[3], wo[3];
  merl::directions_from_half_diff(th, 0.3, td, pd, wi, wo);
  float rgb[3];
  ASSERT_TRUE(t.lookup(wi, wo, TabularBrdf::Lookup::MerlBin, rgb));
  EXPECT_EQ(rgb[0], float(merl::sample_index(10, 30, 100)));
  // Trilinear at a bin start returns that bin exactly.
  merl::directions_from_half_diff(merl::theta_h_of_bin(10), 0.3, merl::theta_d_of_bin(30), merl::phi_d_of_bin(100), wi,
                                  wo);
  ASSERT_TRUE(t.lookup(wi, wo, TabularBrdf::Lookup::Trilinear, rgb));
  EXPECT_NEAR(rgb[1], float(merl::sample_index(10, 30, 100)), 2.0);
}
