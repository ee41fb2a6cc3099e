// Hostile and damaged files: only regular files are opened, an NBRDF .h5 is read only
// for what it holds itself, MERL values beyond float32 are invalid, writes are atomic and never
// replace their input. The FIFO cases would hang the test (ctest's timeout) if anything opened the
// FIFO.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <tuple>
#include <vector>

#include "brdfmix/base/atomic_file.h"
#include "brdfmix/base/error.h"
#include "brdfmix/base/regular_file.h"
#include "brdfmix/fit/lut.h"
#include "brdfmix/io/image_io.h"
#include "brdfmix/io/merl_io.h"
#include "brdfmix/io/nbrdf.h"
#include "hostile_util.h"
#include "test_util.h"

using namespace brdfmix;
using brdfmix_test::expect_throw;
using brdfmix_test::make_fifo;
using brdfmix_test::TempDir;
using brdfmix_test::write_constant_merl;
namespace fs = std::filesystem;

namespace {

const std::string kData = BRDFMIX_SHARED_DATA;
const std::string kAlum = kData + "/merl_nbrdf/alum-bronze.h5";
const std::string kAlumJson = kData + "/merl_nbrdf/alum-bronze.json";

std::vector<std::string> folder_listing(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().u8string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

// ---- Regular files only

TEST(HostileFiles, FifoIsRefusedByEveryReaderWithoutBlocking) {
  TempDir dir("brdfmix-fifo");
  const std::string fifo = dir.file("a.binary");
  make_fifo(fifo);
  expect_throw<IoError>([&] { MerlFile f(fifo); }, {"a.binary", "is a FIFO, not a regular file"});
  expect_throw<IoError>([&] { read_regular_file(fifo, 100); }, {"a.binary", "FIFO"});
  expect_throw<IoError>([&] { read_image(fifo); }, {"a.binary", "FIFO"});
  // NBRDF: the .h5 and the .json each.
  const std::string h5 = dir.file("n.h5");
  make_fifo(h5);
  fs::copy_file(kAlumJson, dir.file("n.json"));
  expect_throw<IoError>([&] { NbrdfNetwork::load(h5); }, {"n.h5", "FIFO"});
  fs::remove(h5);
  fs::copy_file(kAlum, h5);
  fs::remove(dir.file("n.json"));
  make_fifo(dir.file("n.json"));
  expect_throw<IoError>([&] { NbrdfNetwork::load(h5); }, {"n.json", "FIFO"});
  // LUT sidecar.
  make_fifo(dir.file("lut.json"));
  expect_throw<IoError>([&] { read_lut(dir.file("lut.exr"), dir.file("lut.json")); }, {"lut.json", "FIFO"});
}

TEST(HostileFiles, DevicesAndFoldersAreNotRegularFiles) {
  expect_throw<IoError>([&] { MerlFile f("/dev/null"); }, {"/dev/null", "character device"});
  expect_throw<IoError>([&] { read_regular_file("/dev/zero", 100); }, {"/dev/zero", "character device"});
  TempDir dir("brdfmix-folder");
  fs::create_directory(dir.path() / "x.binary");
  expect_throw<IoError>([&] { MerlFile f(dir.file("x.binary")); }, {"x.binary", "is a folder"});
}

TEST(HostileFiles, ReadRegularFileRefusesMoreThanTheLimitAndReadsTheRest) {
  TempDir dir("brdfmix-limit");
  brdfmix_test::write_bytes(dir.file("f"), std::vector<char>(1000, 'x'));
  EXPECT_EQ(read_regular_file(dir.file("f"), 1000), std::string(1000, 'x'));
  expect_throw<FormatError>([&] { read_regular_file(dir.file("f"), 999); },
                            {"'" + dir.file("f") + "' has 1000 bytes", "999"});
}

// ---- HDF5: only what the file holds itself: nbrdf_hdf5_test.cpp (and, with FIFOs as the targets,
// addon/tests/test_hostile_native_files.py)

// ---- MERL values

TEST(HostileMerl, ValuesBeyondFloat32AreInvalidNotInfinite) {
  TempDir dir("brdfmix-merl-big");
  const std::string path = dir.file("big.binary");
  write_constant_merl(path, 0.5);
  std::vector<char> bytes = brdfmix_test::file_bytes(path);
  // Sample 0: 1e300 in red (finite as float64, +inf as float32); sample 1: red just inside float32.
  const double big = 1e300, inside = 0.5 * double(FLT_MAX) / merl::kChannelScale[0];
  std::memcpy(&bytes[kMerlHeaderBytes], &big, 8);
  std::memcpy(&bytes[kMerlHeaderBytes + 8], &inside, 8);
  brdfmix_test::write_bytes(path, bytes);
  const TabularBrdf t = read_merl(path);
  EXPECT_EQ(t.valid[0], 0);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(t.at(c, 0), 0.0f);
  EXPECT_EQ(t.valid[1], 1);
  EXPECT_EQ(t.at(0, 1), float(0.5 * double(FLT_MAX)));
  for (float v : t.values) EXPECT_TRUE(std::isfinite(v));
}

// ---- Atomic writes

TEST(AtomicFile, PermissionsFollowTheUmask) {
  TempDir dir("brdfmix-umask");
  for (const mode_t mask : {mode_t(022), mode_t(077), mode_t(002)}) {
    const mode_t old = ::umask(mask);
    const std::string path = dir.file("out-" + std::to_string(mask));
    write_file_atomically(path, [](std::ostream& os) { os << "x"; });
    ::umask(old);
    struct stat st{};
    ASSERT_EQ(::stat(path.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0666 & ~mask) << "umask " << mask;
  }
}

TEST(AtomicFile, FailureLeavesNothingAndKeepsTheOldFile) {
  TempDir dir("brdfmix-atomic-fail");
  const std::string path = dir.file("out.txt");
  write_file_atomically(path, [](std::ostream& os) { os << "old"; });
  EXPECT_THROW(write_file_atomically(path,
                                     [](std::ostream& os) {
                                       os << "half";
                                       throw IoError("disk on fire");
                                     }),
               IoError);
  EXPECT_EQ(folder_listing(dir.path()), std::vector<std::string>{"out.txt"});
  const std::vector<char> bytes = brdfmix_test::file_bytes(path);
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "old");
}

TEST(AtomicFile, TemporaryNamesAreUniqueAndBesideTheTarget) {
  TempDir dir("brdfmix-atomic-names");
  std::vector<std::string> seen;
  for (int i = 0; i < 3; ++i)
    write_path_atomically(dir.file("o.exr"), ".exr", [&](const std::string& tmp) {
      seen.push_back(tmp);
      EXPECT_EQ(fs::u8path(tmp).parent_path(), dir.path());
      EXPECT_EQ(fs::u8path(tmp).extension(), ".exr");
      std::ofstream(tmp) << i;
    });
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(std::unique(seen.begin(), seen.end()), seen.end());
  EXPECT_EQ(folder_listing(dir.path()), std::vector<std::string>{"o.exr"});
}

TEST(AtomicFile, OutputEqualToInputIsRefusedAndTheInputKept) {
  TempDir dir("brdfmix-atomic-input");
  const std::string path = dir.file("m.binary");
  write_constant_merl(path, 0.5);
  const std::vector<char> before = brdfmix_test::file_bytes(path);
  const MaterialPtr m = open_merl_material(path);
  expect_throw<InvalidArgument>([&] { export_merl(*m, path); }, {"m.binary", "is the input"});
  fs::create_symlink(path, dir.file("link.binary"));
  expect_throw<InvalidArgument>([&] { export_merl(*m, dir.file("link.binary")); }, {"link.binary", "is the input"});
  expect_throw<InvalidArgument>([&] { export_merl(*m, dir.file("./m.binary")); }, {"is the input"});
  EXPECT_EQ(brdfmix_test::file_bytes(path), before);
  EXPECT_EQ(folder_listing(dir.path()), (std::vector<std::string>{"link.binary", "m.binary"}));
}

// ---- LUT sidecar sizes before allocation

TEST(HostileLut, HugeDeclaredSizesAreRefusedBeforeTheImageIsRead) {
  bool image_asked = false;
  auto no_image = [&](std::size_t) -> Image {
    image_asked = true;
    return Image{};
  };
  const std::string base =
      R"({"format": "brdfmix-lut", "smith_g": "separable", "alphas": [0.1], "layout": {"rows_per_term": 4}, )";
  expect_throw<FormatError>(
      [&] { lut_from_sidecar(base + R"("n_lobes": 1, "n_bins": 2147483647})", "s.json", no_image); },
      {"s.json", "n_bins = 2147483647"});
  expect_throw<FormatError>([&] { lut_from_sidecar(base + R"("n_lobes": 1000, "n_bins": 8})", "s.json", no_image); },
                            {"s.json", "n_lobes = 1000"});
  expect_throw<FormatError>(
      [&] {
        lut_from_sidecar(
            R"({"format": "brdfmix-lut", "smith_g": "separable", "alphas": [0.1], "n_lobes": 1, "n_bins": 8,
                             "layout": {"rows_per_term": 2000000000}})",
            "s.json", no_image);
      },
      {"s.json", "rows_per_term = 2000000000"});
  expect_throw<FormatError>([&] { lut_from_sidecar("[1, 2]", "s.json", no_image); },
                            {"s.json", "not a brdfmix LUT sidecar"});
  EXPECT_FALSE(image_asked);
}

TEST(HostileLut, ABadFresnelIorIsRefusedBeforeTheImageAndABadFresnelTextureAfter) {
  bool image_asked = false;
  auto no_image = [&](std::size_t) -> Image {
    image_asked = true;
    return Image{};
  };
  const std::string base =
      R"({"format": "brdfmix-lut", "smith_g": "separable", "alphas": [0.1], "n_lobes": 1, "n_bins": 2,
          "layout": {"rows_per_term": 1}, "fresnel_ior": )";
  for (const char* ior : {"0.5", "-1", "1e308", "10.5", "1.0"})
    expect_throw<FormatError>([&] { lut_from_sidecar(base + ior + "}", "s.json", no_image); },
                              {"s.json", "fresnel_ior = "});
  expect_throw<FormatError>([&] { lut_from_sidecar(base + R"("1.5"})", "s.json", no_image); },
                            {"s.json", "mistypes a field"});
  EXPECT_FALSE(image_asked);
  // A valid IOR: 3 terms (diffuse, lobe, Fresnel), and the texture must hold a renderable Fresnel
  // colour (largest channel <= 1, the lobe colour >= its complement).
  std::size_t limit = 0;
  float fresnel_r = 0.5f;
  auto texture = [&](std::size_t max_values) {
    limit = max_values;
    Image img;
    img.width = 2;
    img.height = 3;
    img.channels = 3;
    img.pixels.assign(2 * 3 * 3, 0.5f);         // top row: Fresnel; then lobe, diffuse
    img.pixels[0] = img.pixels[3] = fresnel_r;  // its R channel
    return img;
  };
  const LutInfo info = lut_from_sidecar(base + "1.5}", "s.json", texture);
  EXPECT_EQ(limit, 2u * 3 * 1 * 4);
  EXPECT_EQ(info.model.fresnel_ior, 1.5);
  EXPECT_EQ(info.model.fresnel[0], 0.5);
  fresnel_r = 3.0f;
  expect_throw<FormatError>([&] { lut_from_sidecar(base + "1.5}", "s.json", texture); },
                            {"s.json", "lobe 1, node 0", "not Blender-renderable"});
}

TEST(HostileLut, TheImageLimitFollowsTheDeclaredLayout) {
  std::size_t limit = 0;
  auto record = [&](std::size_t max_values) -> Image {
    limit = max_values;
    Image img;
    img.width = 8;
    img.height = 8;
    img.channels = 3;
    img.pixels.assign(8 * 8 * 3, 0.1f);
    return img;
  };
  const LutInfo info = lut_from_sidecar(
      R"({"format": "brdfmix-lut", "smith_g": "separable", "alphas": [0.1], "n_lobes": 1, "n_bins": 8, "layout": {"rows_per_term": 4}})",
      "s.json", record);
  EXPECT_EQ(limit, 8u * 2 * 4 * 4);  // bins x terms x rows per term x RGBA
  EXPECT_EQ(info.model.n_bins, 8);
  EXPECT_EQ(info.model.term(1, 7)[2], double(0.1f));
}

// Every input of the EXR fuzz corpus (the seeds, and the damaged files fuzzing found) reads or fails
// with the typed error: none may end the process (tinyexr asserts on some headers; under the
// sanitizer build's live asserts, an unchecked one aborts this test).
TEST(HostileLut, EveryExrCorpusInputReadsOrGivesTheTypedError) {
  const std::string corpus = std::string(BRDFMIX_FUZZ_CORPUS) + "/lut_exr";
  int inputs = 0, refused = 0;
  for (const auto& entry : fs::directory_iterator(fs::u8path(corpus))) {
    ++inputs;
    try {
      read_image(entry.path().u8string());
    } catch (const Error&) {
      ++refused;
    }
  }
  EXPECT_GE(inputs, 10);
  EXPECT_GE(refused, 1);
}

TEST(HostileLut, ExrHeadersTinyexrAssertsOnAreTheTypedError) {
  // tinyexr converts even a header it failed to parse, and asserts on its part type there.
  const std::string dir = std::string(BRDFMIX_FUZZ_CORPUS) + "/lut_exr/";
  expect_throw<FormatError>([&] { read_image(dir + "unknown_part_type"); },
                            {"unknown_part_type", "the part type 'deepimage' is not supported"});
  expect_throw<FormatError>([&] { read_image(dir + "tiled_type_in_a_scanline_file"); },
                            {"the part type 'tiledimage' contradicts its tiles attribute"});
  // An empty type attribute keeps the type before it, in tinyexr as here.
  expect_throw<FormatError>([&] { read_image(dir + "empty_part_type_after_a_bad_one"); },
                            {"the part type 'oiioftware' is not supported"});
  expect_throw<FormatError>([&] { read_image(dir + "cut_header_after_a_bad_part_type"); },
                            {"cut_header_after_a_bad_part_type", "runs past the end of the file"});
  // tinyexr stops at an attribute it cannot read (size 0) and converts what it has read: the type
  // must agree with the tiles attribute after every attribute, not only at the end.
  expect_throw<FormatError>(
      [&] { read_image(dir + "tiled_type_before_a_damaged_attribute"); },
      {"tiled_type_before_a_damaged_attribute", "the part type 'tiledimage' comes before the tiles attribute"});
  expect_throw<FormatError>([&] { read_image(dir + "bad_type_then_a_damaged_attribute_then_a_good_one"); },
                            {"the part type 'deeptile' is not supported"});
}

// The corpus's hand-built tiled EXRs (native/fuzz/make_corpus.py: float B, G, R tiles of 4 x 4, edge
// tiles holding their valid part, value 0.25 c + x / 16 + y / 64 for file channel c; the mipmap's
// smaller levels add 10 each, the ripmap's 10 per x level and 100 per y level, so a value read from
// another level shows) read as written, level 0, through the tile checks below.
TEST(HostileLut, ValidTiledExrsReadAsWritten) {
  for (const auto& [name, w, h] : {std::tuple<std::string, int, int>{"tiled_8x8_valid", 8, 8},
                                   std::tuple<std::string, int, int>{"tiled_6x5_mipmap_valid", 6, 5},
                                   std::tuple<std::string, int, int>{"tiled_6x5_ripmap_valid", 6, 5}}) {
    SCOPED_TRACE(name);
    const Image img = read_image(std::string(BRDFMIX_FUZZ_CORPUS) + "/lut_exr/" + name);
    ASSERT_EQ(img.width, w);
    ASSERT_EQ(img.height, h);
    ASSERT_EQ(img.channels, 3);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int k = 0; k < 3; ++k)  // output R, G, B = file channels 2, 1, 0
          EXPECT_FLOAT_EQ(img.pixels[(std::size_t(y) * w + x) * 3 + k], 0.25f * (2 - k) + x / 16.0f + y / 64.0f)
              << x << "," << y << "," << k;
  }
}

// JPEGs are refused by name, valid or not (Debian's stb_image JPEG decoder is not safe on damaged
// files): a baseline and a progressive JPEG from other encoders, and three the fuzzer made that
// overflowed a Huffman table or asserted in the Huffman decoder. After 0xFF fill bytes (which stb
// would still take for a JPEG) the file is not a PNG either: stb's own error, still FormatError.
TEST(HostileLut, JpegsAreRefusedByName) {
  const std::string dir = std::string(BRDFMIX_FUZZ_CORPUS) + "/lut_exr/";
  for (const char* name : {"jpeg_16x16_baseline", "jpeg_progressive", "jpeg_huffman_table_past_256_codes",
                           "jpeg_progressive_huffman_code_not_in_table"}) {
    SCOPED_TRACE(name);
    expect_throw<FormatError>([&] { read_image(dir + name); }, {name, "it is a JPEG; brdfmix reads .exr and .png"});
  }
  expect_throw<FormatError>([&] { read_image(dir + "jpeg_after_fill_bytes_huffman_table_past_256_codes"); },
                            {"jpeg_after_fill_bytes_huffman_table_past_256_codes", "(read: .exr, .png)"});
}

// What tinyexr's decoder assumes of a parsed header: each of these asserted, divided by zero, read
// outside the file or made brdfmix write outside the image, before the layout check.
TEST(HostileLut, ExrLayoutsTinyexrTrustsAreTheTypedError) {
  const std::string dir = std::string(BRDFMIX_FUZZ_CORPUS) + "/lut_exr/";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"tile_level_mode_3", "unknown tile level mode 3"},
      {"tile_size_0", "tiles of 0 x 0 pixels"},
      {"tiles_beyond_any_memory", "decode to 211106232532992 values; the limit here is 4194304"},
      {"tile_at_the_edge_zip", "tile (1, 0) of level 0 says it is tile (2, 0)"},
      {"tile_left_of_the_image", "tile (1, 0) of level 0 says it is tile (-1, 0)"},
      {"tile_offset_0_walks_off_the_file", "its tile offset table has an empty entry"},
      {"chunk_count_2_billion", "chunkCount is 2147483647; this image has 8 blocks"},
      {"piz_decode_reads_past_its_buffer", "it is PIZ-compressed; brdfmix reads uncompressed, RLE and ZIP"},
      {"lut_8x8_piz", "it is PIZ-compressed"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.first);
    expect_throw<FormatError>([&] { read_image(dir + c.first, std::size_t(1) << 20); }, {c.first, c.second});
  }
  // 1,100,000 one-pixel tiles: within the image limit, over the tile count (a table entry and an
  // allocation each in tinyexr).
  expect_throw<FormatError>([&] { read_image(dir + "a_million_tiles"); },
                            {"a_million_tiles", "it has 1100000 tiles; at most 1048576"});
}
