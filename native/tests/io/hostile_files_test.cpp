// Hostile and damaged files: only regular files are opened, an NBRDF .h5 is read only
// for what it holds itself, MERL values beyond float32 are invalid, writes are atomic and never
// replace their input. The hostile .h5 files are built with the HDF5 C API in the test's folder;
// the FIFO cases would hang the test (ctest's timeout) if anything opened the FIFO.
#include <gtest/gtest.h>
#include <hdf5.h>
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

// ---- The NBRDF weights written back with the HDF5 C API, one dataset optionally made hostile.

enum class Hostile { None, ExternalStorage, ExternalLink, SoftLink, Virtual, PluginFilter };

const char* kKernel1 = "dense_1/dense_1/kernel:0";

void write_dataset(hid_t file, const std::string& path, const float* data, std::vector<hsize_t> dims, hid_t dcpl) {
  hid_t space = H5Screate_simple(int(dims.size()), dims.data(), nullptr);
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  hid_t ds = H5Dcreate2(file, path.c_str(), H5T_IEEE_F32LE, space, lcpl, dcpl, H5P_DEFAULT);
  ASSERT_GE(ds, 0) << path;
  if (data) {
    ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), 0);
  }
  H5Dclose(ds);
  H5Pclose(lcpl);
  H5Sclose(space);
}

// Writes `h5` (+ the published .json beside it) holding alum-bronze's weights; dense_1's kernel is
// made hostile as asked, its values (or link, or mapping) pointing at `other`.
void write_network(const fs::path& h5, Hostile how, const std::string& other) {
  fs::copy_file(kAlumJson, fs::path(h5).replace_extension(".json"), fs::copy_options::overwrite_existing);
  const NbrdfNetwork net = NbrdfNetwork::load(kAlum);
  hid_t file = H5Fcreate(h5.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  write_dataset(file, "dense_1/dense_1/bias:0", net.b1().data(), {21}, H5P_DEFAULT);
  write_dataset(file, "dense_2/dense_2/kernel:0", net.W2().data(), {21, 21}, H5P_DEFAULT);
  write_dataset(file, "dense_2/dense_2/bias:0", net.b2().data(), {21}, H5P_DEFAULT);
  write_dataset(file, "dense_3/dense_3/kernel:0", net.W3().data(), {21, 3}, H5P_DEFAULT);
  write_dataset(file, "dense_3/dense_3/bias:0", net.b3().data(), {3}, H5P_DEFAULT);
  const std::vector<hsize_t> k1 = {6, 21};
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  switch (how) {
    case Hostile::None:
      write_dataset(file, kKernel1, net.W1().data(), k1, H5P_DEFAULT);
      break;
    case Hostile::ExternalStorage:  // the values live in `other` (written there now)
      H5Pset_external(dcpl, other.c_str(), 0, 6 * 21 * 4);
      write_dataset(file, kKernel1, net.W1().data(), k1, dcpl);
      break;
    case Hostile::ExternalLink:
      H5Lcreate_external(other.c_str(), "/w", file, kKernel1, H5P_DEFAULT, H5P_DEFAULT);
      break;
    case Hostile::SoftLink:  // the kernel's values elsewhere in the same file
      write_dataset(file, "/elsewhere/kernel", net.W1().data(), k1, H5P_DEFAULT);
      {
        hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
        H5Pset_create_intermediate_group(lcpl, 1);
        H5Lcreate_soft("/elsewhere/kernel", file, kKernel1, lcpl, H5P_DEFAULT);
        H5Pclose(lcpl);
      }
      break;
    case Hostile::Virtual: {  // a view of dataset /w in `other`
      hid_t src = H5Screate_simple(2, k1.data(), nullptr);
      H5Pset_virtual(dcpl, src, other.c_str(), "/w", src);
      H5Sclose(src);
      write_dataset(file, kKernel1, nullptr, k1, dcpl);
      break;
    }
    case Hostile::PluginFilter: {  // an optional filter HDF5 would look for as a plugin
      const hsize_t chunk[2] = {6, 21};
      H5Pset_chunk(dcpl, 2, chunk);
      H5Pset_filter(dcpl, H5Z_filter_t(32123), H5Z_FLAG_OPTIONAL, 0, nullptr);
      write_dataset(file, kKernel1, net.W1().data(), k1, dcpl);
      break;
    }
  }
  H5Pclose(dcpl);
  H5Fclose(file);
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

// ---- HDF5: only what the file holds itself

TEST(HostileHdf5, TheRewrittenNetworkLoadsWithTheSameWeights) {
  // The writer below is faithful: without a hostile feature the file loads and equals the original.
  TempDir dir("brdfmix-h5-plain");
  const fs::path h5 = dir.path() / "plain.h5";
  write_network(h5, Hostile::None, "");
  const NbrdfNetwork a = NbrdfNetwork::load(kAlum), b = NbrdfNetwork::load(h5.u8string());
  EXPECT_EQ(a.W1(), b.W1());
  EXPECT_EQ(a.W3(), b.W3());
  EXPECT_EQ(a.b2(), b.b2());
}

TEST(HostileHdf5, ExternalStorageInAnotherFileIsRefusedAndNotRead) {
  TempDir dir("brdfmix-h5-ext");
  const fs::path h5 = dir.path() / "ext.h5";
  write_network(h5, Hostile::ExternalStorage, dir.file("weights.bin"));
  ASSERT_EQ(fs::file_size(dir.file("weights.bin")), 6u * 21 * 4);  // valid weights there: reading would load
  expect_throw<FormatError>([&] { NbrdfNetwork::load(h5.u8string()); },
                            {"ext.h5", "'dense_1/dense_1/kernel:0' uses external storage (1 other file(s))"});
}

TEST(HostileHdf5, ExternalStoragePointingAtAFifoIsRefusedWithoutOpeningIt) {
  TempDir dir("brdfmix-h5-extfifo");
  const fs::path h5 = dir.path() / "ext.h5";
  write_network(h5, Hostile::ExternalStorage, dir.file("weights.bin"));
  fs::remove(dir.file("weights.bin"));
  make_fifo(dir.file("weights.bin"));
  expect_throw<FormatError>([&] { NbrdfNetwork::load(h5.u8string()); }, {"ext.h5", "uses external storage"});
}

TEST(HostileHdf5, ExternalLinkToAFifoIsRefused) {
  TempDir dir("brdfmix-h5-elink");
  make_fifo(dir.file("target.h5"));
  const fs::path h5 = dir.path() / "elink.h5";
  write_network(h5, Hostile::ExternalLink, dir.file("target.h5"));
  expect_throw<FormatError>([&] { NbrdfNetwork::load(h5.u8string()); },
                            {"elink.h5", "'dense_1/dense_1/kernel:0' is an external link", "hard links"});
}

TEST(HostileHdf5, SoftLinkIsRefused) {
  TempDir dir("brdfmix-h5-soft");
  const fs::path h5 = dir.path() / "soft.h5";
  write_network(h5, Hostile::SoftLink, "");
  expect_throw<FormatError>([&] { NbrdfNetwork::load(h5.u8string()); },
                            {"soft.h5", "'dense_1/dense_1/kernel:0' is a soft link"});
}

TEST(HostileHdf5, VirtualDatasetOverAFifoIsRefused) {
  TempDir dir("brdfmix-h5-vds");
  make_fifo(dir.file("source.h5"));
  const fs::path h5 = dir.path() / "vds.h5";
  write_network(h5, Hostile::Virtual, dir.file("source.h5"));
  expect_throw<FormatError>([&] { NbrdfNetwork::load(h5.u8string()); },
                            {"vds.h5", "'dense_1/dense_1/kernel:0' is a virtual dataset"});
}

TEST(HostileHdf5, FilterThatWouldBeAPluginIsRefused) {
  TempDir dir("brdfmix-h5-filter");
  const fs::path h5 = dir.path() / "filter.h5";
  write_network(h5, Hostile::PluginFilter, "");
  expect_throw<FormatError>([&] { NbrdfNetwork::load(h5.u8string()); },
                            {"filter.h5", "'dense_1/dense_1/kernel:0' uses HDF5 filter 32123"});
}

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
