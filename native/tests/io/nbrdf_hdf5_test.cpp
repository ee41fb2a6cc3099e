// brdfmix's HDF5 subset reader (nbrdf_hdf5.h) on hostile input, through NbrdfNetwork::from_bytes:
// the fuzz corpus's files with the features that read other files (written by h5py,
// native/fuzz/make_corpus.py) and the input that hung libhdf5, then a published file damaged at
// every structure: truncations at every byte, offsets and lengths past the end, cycles, huge counts.
// Each must give the typed FormatError naming the file (and, where named, the field). That the
// reader decodes every published file exactly as h5py does is addon/tests/test_nbrdf.py's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "brdfmix/base/error.h"
#include "brdfmix/io/nbrdf.h"
#include "hostile_util.h"

using namespace brdfmix;
using brdfmix_test::expect_throw;

namespace {

const std::string kData = BRDFMIX_SHARED_DATA;
const std::string kCorpus = std::string(BRDFMIX_FUZZ_CORPUS) + "/nbrdf/";

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << path;
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const std::string& alum_h5() {
  static const std::string b = read_all(kData + "/merl_nbrdf/alum-bronze.h5");
  return b;
}
const std::string& alum_json() {
  static const std::string j = read_all(kData + "/merl_nbrdf/alum-bronze.json");
  return j;
}

NbrdfNetwork load(const std::string& h5) { return NbrdfNetwork::from_bytes(h5, alum_json(), "m.h5", "m.json"); }

void expect_format_error(const std::string& h5, const std::vector<std::string>& fragments) {
  std::vector<std::string> all = {"'m.h5'"};
  all.insert(all.end(), fragments.begin(), fragments.end());
  expect_throw<FormatError>([&] { load(h5); }, all);
}

uint64_t get_u64(const std::string& b, std::size_t at) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = v << 8 | uint8_t(b.at(at + std::size_t(i)));
  return v;
}
void put_u(std::string& b, std::size_t at, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) b.at(at + std::size_t(i)) = char((v >> (8 * i)) & 0xFF);
}
std::string u64s(std::initializer_list<uint64_t> values) {
  std::string s;
  for (uint64_t v : values) {
    s.append(8, '\0');
    put_u(s, s.size() - 8, v, 8);
  }
  return s;
}

// A fuzz_nbrdf input: a 4-byte little-endian length n, n bytes of .json, then the .h5 bytes.
std::pair<std::string, std::string> split_input(const std::string& input) {
  EXPECT_GE(input.size(), 4u);
  const std::size_t n = std::min<std::size_t>(get_u64(input.substr(0, 4) + std::string(4, '\0'), 0), input.size() - 4);
  return {input.substr(4, n), input.substr(4 + n)};
}

// The offset of the only occurrence of `what` (the test fails when there is not exactly one).
std::size_t find_once(const std::string& b, const std::string& what) {
  const std::size_t p = b.find(what);
  EXPECT_NE(p, std::string::npos);
  EXPECT_EQ(b.find(what, p + 1), std::string::npos) << "more than one occurrence";
  return p;
}

// All offsets of `what`.
std::vector<std::size_t> find_all(const std::string& b, const std::string& what) {
  std::vector<std::size_t> out;
  for (std::size_t p = b.find(what); p != std::string::npos; p = b.find(what, p + 1)) out.push_back(p);
  return out;
}

bool same_weights(const NbrdfNetwork& a, const NbrdfNetwork& b) {
  return a.W1() == b.W1() && a.b1() == b.b1() && a.W2() == b.W2() && a.b2() == b.b2() && a.W3() == b.W3() &&
         a.b3() == b.b3();
}

// Superblock version 0 fields (HDF5 file format specification II.A), at fixed offsets.
constexpr std::size_t kEofField = 40, kRootHeaderField = 64;

}  // namespace

// ---- The corpus: hostile features named, the input that hung libhdf5 refused

TEST(NbrdfHdf5, CorpusInputsWithFeaturesThatReadOtherFilesAreRefusedByName) {
  struct Case {
    const char* file;
    std::vector<std::string> fragments;
  };
  const std::vector<Case> cases = {
      {"network_external_link", {"'dense_1/dense_1/kernel:0' is an external link", "hard links"}},
      {"network_soft_link", {"'dense_1/dense_1/kernel:0' is a soft link"}},
      {"network_external_storage", {"'dense_1/dense_1/kernel:0' uses external storage (1 other file(s))"}},
      {"network_virtual", {"'dense_1/dense_1/kernel:0' is a virtual dataset"}},
      {"network_plugin_filter", {"'dense_1/dense_1/kernel:0' uses HDF5 filter 32123"}},
      {"network_deflate", {"'dense_1/dense_1/kernel:0' uses HDF5 filter 1 "}},
      // Hung Debian's libhdf5 1.10.8 in H5Dopen2 for good (a damaged virtual dataset layout).
      {"hdf5_h5dopen_hang", {"'dense_1/dense_1/kernel:0' is a virtual dataset"}},
      {"hdf5_huge_allocation", {"truncated or corrupt", "the local heap of group '/'", "past the end of the file"}},
      {"truncated", {"is truncated: its superblock gives 13048 bytes, the file has 6524"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    // Plain locals: C++17 lambdas cannot capture structured bindings (clang refuses it).
    const std::pair<std::string, std::string> input = split_input(read_all(kCorpus + c.file));
    const std::string& json = input.first;
    const std::string& h5 = input.second;
    std::vector<std::string> all = {"'c.h5'"};
    all.insert(all.end(), c.fragments.begin(), c.fragments.end());
    expect_throw<FormatError>([&] { NbrdfNetwork::from_bytes(h5, json, "c.h5", "c.json"); }, all);
  }
}

TEST(NbrdfHdf5, TheCorpusNetworkWrittenByH5pyLoads) {
  // The same writer as the hostile inputs above, without the hostile feature: the refusals are the features'.
  const auto [json, h5] = split_input(read_all(kCorpus + "network_plain"));
  const NbrdfNetwork net = NbrdfNetwork::from_bytes(h5, json, "c.h5", "c.json");
  EXPECT_EQ(net.W2().rows(), 21);
}

// ---- A published file damaged at every structure

TEST(NbrdfHdf5, EveryTruncationIsAFormatErrorOrTheSameNetwork) {
  const std::string& full = alum_h5();
  const NbrdfNetwork ref = load(full);
  // Where the six datasets' values end, found as raw little-endian float32 bytes (independent of the reader).
  std::size_t values_end = 0;
  for (const auto* m : {&ref.W1(), &ref.W2(), &ref.W3()}) {
    const std::string raw(reinterpret_cast<const char*>(m->data()), std::size_t(m->size()) * 4);
    values_end = std::max(values_end, find_once(full, raw) + raw.size());
  }
  ASSERT_GT(values_end, full.size() / 2);
  std::size_t refused = 0;
  for (std::size_t cut = 0; cut < full.size(); ++cut) {
    // Cut, and (where the field is there) the superblock's end-of-file address made to agree, so the
    // structures past the cut are what the reader meets, not the size check.
    std::string b = full.substr(0, cut);
    if (cut >= kEofField + 8) put_u(b, kEofField, cut, 8);
    try {
      const NbrdfNetwork net = load(b);
      ASSERT_GE(cut, values_end) << "loaded without all its values, cut at " << cut;
      ASSERT_TRUE(same_weights(net, ref)) << "cut at " << cut;
    } catch (const FormatError& e) {
      ++refused;
      ASSERT_NE(std::string(e.what()).find("'m.h5'"), std::string::npos) << e.what();
    }
  }
  EXPECT_GE(refused, values_end);
  // Without the end-of-file address made to agree: the size check names both sizes.
  expect_format_error(full.substr(0, 9000), {"is truncated: its superblock gives 18736 bytes, the file has 9000"});
}

TEST(NbrdfHdf5, EveryAddressOrLengthMadeHugeOrPastTheEndIsAFormatErrorOrUnused) {
  // Every 8-byte field holding a value inside the file (the addresses and lengths among them),
  // set just past the end, to the far end of uint64 and to the undefined address.
  const std::string& full = alum_h5();
  const NbrdfNetwork ref = load(full);
  std::size_t fields = 0, refused = 0;
  for (std::size_t at = 8; at + 8 <= full.size(); at += 8) {
    const uint64_t v = get_u64(full, at);
    if (v == 0 || v >= full.size()) continue;
    ++fields;
    for (uint64_t bad : {uint64_t(full.size()), ~uint64_t(0) - 7, ~uint64_t(0)}) {
      std::string b = full;
      put_u(b, at, bad, 8);
      try {
        ASSERT_TRUE(same_weights(load(b), ref)) << "field at " << at;
      } catch (const FormatError&) {
        ++refused;
      }
    }
  }
  EXPECT_GT(fields, 30u);
  EXPECT_GT(refused, fields);  // most fields matter (the unused rest: attributes, free-space hints)
}

TEST(NbrdfHdf5, DamagedStructuresNameTheField) {
  const std::string& full = alum_h5();
  const uint64_t root = get_u64(full, kRootHeaderField);
  {
    std::string b = full;
    put_u(b, kRootHeaderField, full.size() - 8, 8);
    expect_format_error(b, {"the object header of '/'", "past the end of the file (18736 bytes)"});
  }
  {
    std::string b = full;
    put_u(b, 8, 2, 1);
    expect_format_error(b, {"HDF5 superblock version 2"});
  }
  {
    std::string b = full;
    b.replace(std::size_t(root), 4, "OHDR");
    expect_format_error(b, {"the object header of '/' is version 2"});
  }
  {  // A datatype of big-endian float32 (byte order bit set).
    std::string b = full;
    const std::vector<std::size_t> types = find_all(b, std::string("\x11\x20\x1f\x00\x04\x00\x00\x00", 8));
    ASSERT_EQ(types.size(), 6u);
    for (std::size_t p : types) b[p + 1] = '\x21';
    expect_format_error(b, {"dataset 'dense_1/dense_1/kernel:0' is floating point of 4 bytes but not little-endian"});
  }
  {  // dense_1's kernel (6, 21) claiming 2^40 x 2^40 values, and 2^32 x 2^32 (the product overflows).
    for (uint64_t d : {uint64_t(1) << 40, uint64_t(1) << 32}) {
      std::string b = full;
      const std::string dims = u64s({6, 21});
      for (std::size_t p : find_all(b, dims)) b.replace(p, 16, u64s({d, d}));
      expect_format_error(b, {"dataset 'dense_1/dense_1/kernel:0' claims more values than the file's 18736 bytes"});
    }
  }
  {  // A layout whose values start 4 bytes before the end.
    std::string b = full;
    const std::size_t p = find_once(b, std::string("\x03\x01", 2) + u64s({8192}).substr(0, 8));
    put_u(b, p + 2, full.size() - 4, 8);
    expect_format_error(b, {"the values of dataset 'dense_1/dense_1/kernel:0'", "past the end"});
  }
  {  // A layout storing fewer bytes than the dataspace has values.
    std::string b = full;
    const std::size_t p = find_once(b, std::string("\x03\x01", 2) + u64s({8192, 504}));
    put_u(b, p + 10, 500, 8);
    expect_format_error(b, {"dataset 'dense_1/dense_1/kernel:0' stores 500 bytes for 126 float32 values"});
  }
  {  // Symbol table nodes and B-tree nodes claiming 65535 entries.
    std::string b = full;
    for (std::size_t p : find_all(b, "SNOD")) put_u(b, p + 6, 0xFFFF, 2);
    expect_format_error(
        b, {"a symbol table node of group '/' (looking up 'dense_1') holds 65535 entries (at most 2K = 8)"});
    b = full;
    for (std::size_t p : find_all(b, "TREE")) put_u(b, p + 6, 0xFFFF, 2);
    expect_format_error(b,
                        {"the B-tree of group '/' (looking up 'dense_1'): a node of 65535 entries (at most 2K = 32)"});
  }
  {  // Local heaps whose data segments claim 2^60 bytes.
    std::string b = full;
    for (std::size_t p : find_all(b, "HEAP")) put_u(b, p + 8, uint64_t(1) << 60, 8);
    expect_format_error(b, {"the local heap of group '/'", "past the end of the file"});
  }
  {  // The root header's first message claiming more bytes than its chunk has.
    std::string b = full;
    put_u(b, std::size_t(root) + 16 + 2, 0xFFF8, 2);
    expect_format_error(b, {"the object header of '/': a message runs past the end of its chunk"});
  }
  {  // A header message of a type the published files do not have (the modification times).
    std::string b = full;
    for (std::size_t p : find_all(b, std::string("\x12\x00\x08\x00", 4))) put_u(b, p, 0x99, 2);
    expect_format_error(b, {"holds a header message of type 153", "does not read it"});
  }
}

TEST(NbrdfHdf5, CyclesEndWithAFormatError) {
  const std::string& full = alum_h5();
  const uint64_t root = get_u64(full, kRootHeaderField);
  {  // The root header's continuation message pointing back at the chunk that holds it.
    std::string b = full;
    ASSERT_EQ(uint8_t(b[std::size_t(root) + 16]), 0x10);  // its first message is the continuation
    put_u(b, std::size_t(root) + 24, root + 16, 8);
    put_u(b, std::size_t(root) + 32, 24, 8);
    expect_format_error(b, {"the object header of '/' has more than 64 continuation chunks (a cycle?)"});
  }
  {  // Every group B-tree node made level 1, its children pointing at itself.
    std::string b = full;
    for (std::size_t p : find_all(b, "TREE")) {
      b[p + 5] = 1;
      for (uint64_t i = 0; i < uint64_t(uint8_t(b[p + 6])); ++i) put_u(b, p + 24 + std::size_t(i) * 16 + 8, p, 8);
    }
    expect_format_error(b, {"the B-tree of group '/' (looking up 'dense_1'): a node of level 1 where level 0 belongs"});
  }
  {  // A B-tree of 17 levels appended to the file, each node's 32 children all the next node (32^17
     // paths), the last level's all one symbol table node without the name looked up: the step budget ends it.
    std::string b = full;
    const uint64_t root_btree = get_u64(full, kRootHeaderField + 16);  // the root entry's scratch-pad copy
    const std::size_t stab = find_once(b, std::string("\x11\x00\x10\x00\x00\x00\x00\x00", 8) + u64s({root_btree}));
    const std::size_t base = b.size(), node_bytes = 24 + (2 * 32 + 1) * 8;
    for (int j = 0; j <= 16; ++j) {
      std::string node = "TREE" + std::string(node_bytes - 4, '\0');
      node[5] = char(16 - j);  // level
      put_u(node, 6, 32, 2);   // entries: 2K
      put_u(node, 8, ~uint64_t(0), 8);
      put_u(node, 16, ~uint64_t(0), 8);
      for (std::size_t i = 0; i < 32; ++i)
        put_u(node, 24 + i * 16 + 8, j < 16 ? base + std::size_t(j + 1) * node_bytes : base + 17 * node_bytes, 8);
      b += node;
    }
    // The symbol table node: 2K entries, each named "" (heap offset 0).
    b += "SNOD" + std::string(1, '\x01') + std::string(1, '\0') + std::string(1, '\x08') + std::string(1, '\0') +
         std::string(8 * 40, '\0');
    put_u(b, stab + 8, base, 8);
    put_u(b, kEofField, b.size(), 8);
    expect_format_error(b, {"the B-tree of group '/' (looking up 'dense_1') takes more than 65536 steps"});
  }
  {  // Every link in every group leading back to the root group: the lookup ends with the path.
    std::string b = full;
    for (std::size_t p : find_all(b, "SNOD"))
      for (std::size_t i = 0; i < std::size_t(uint8_t(b[p + 6])); ++i) put_u(b, p + 8 + i * 40 + 8, root, 8);
    expect_format_error(b, {"has no dataset 'dense_1/dense_1/kernel:0'"});
  }
}
