#include "brdfmix/io/nbrdf_hdf5.h"

#include <cstring>
#include <utility>

#include "brdfmix/base/error.h"

namespace brdfmix {

namespace {

constexpr uint64_t kUndefined = ~uint64_t(0);  // HDF5's "undefined address": all bits set
// Bounds that no sane weights file nears (the published ones: 2 chunks, 6 messages, 2 nodes per
// group) and that end every cycle a damaged file can build; with them a lookup's work is bounded
// whatever the file's K values (up to 65535) say.
constexpr std::size_t kMaxChunks = 64;      // object header chunks (continuation messages)
constexpr std::size_t kMaxMessages = 4096;  // messages of one object header
constexpr std::size_t kMaxSteps = 65536;    // B-tree nodes, children and symbols read per group lookup
constexpr unsigned kMaxBtreeLevel = 16;     // levels strictly decrease: the descent's depth bound
constexpr std::size_t kMaxPathComponents = 16;
constexpr unsigned kMaxRank = 8;

// Header message types (HDF5 file format specification, section IV.A.2).
enum : uint16_t {
  kNil = 0x0,
  kDataspace = 0x1,
  kLinkInfo = 0x2,
  kDatatype = 0x3,
  kFillValueOld = 0x4,
  kFillValue = 0x5,
  kLink = 0x6,
  kExternalFiles = 0x7,
  kLayout = 0x8,
  kGroupInfo = 0xA,
  kFilterPipeline = 0xB,
  kAttribute = 0xC,
  kModifiedOld = 0xE,
  kContinuation = 0x10,
  kSymbolTable = 0x11,
  kModified = 0x12,
};

// The messages the published files hold, those whose refusal below names the feature, and the
// ones without effect on a dataset's values (fill value: a contiguous dataset here is written in
// full; attributes and times are not read).
bool known_message(uint16_t type) {
  switch (type) {
    case kNil:
    case kDataspace:
    case kLinkInfo:
    case kDatatype:
    case kFillValueOld:
    case kFillValue:
    case kLink:
    case kExternalFiles:
    case kLayout:
    case kGroupInfo:
    case kFilterPipeline:
    case kAttribute:
    case kModifiedOld:
    case kContinuation:
    case kSymbolTable:
    case kModified:
      return true;
    default:
      return false;
  }
}

std::string quote(const std::string& s) { return "'" + s + "'"; }

}  // namespace

struct Hdf5Subset::Message {
  uint16_t type;
  uint8_t flags;
  uint64_t at;    // first byte of the message's data in the file
  uint64_t size;  // bytes of data (all inside the file and its chunk)
};

struct Hdf5Subset::Header {
  std::vector<Message> messages;
  const Message* find(uint16_t type) const {
    for (const Message& m : messages)
      if (m.type == type) return &m;
    return nullptr;
  }
  std::size_t count(uint16_t type) const {
    std::size_t n = 0;
    for (const Message& m : messages) n += m.type == type;
    return n;
  }
};

void Hdf5Subset::corrupt(const std::string& field) const {
  throw FormatError(where_ + " is a truncated or corrupt HDF5 file: " + field + "; download it again");
}

void Hdf5Subset::need(uint64_t at, uint64_t size, const char* field) const {
  const uint64_t n = b_.size();
  if (at > n || size > n - at)
    corrupt(std::string(field) + " (" + std::to_string(size) + " bytes at byte " + std::to_string(at) +
            ") is past the end of the file (" + std::to_string(n) + " bytes)");
}

uint64_t Hdf5Subset::uint(uint64_t at, unsigned size, const char* field) const {
  need(at, size, field);
  uint64_t v = 0;
  for (unsigned i = 0; i < size; ++i) v |= uint64_t(static_cast<unsigned char>(b_[std::size_t(at + i)])) << (8 * i);
  return v;
}

Hdf5Subset::Hdf5Subset(const std::string& bytes, std::string where) : b_(bytes), where_(std::move(where)) {
  static const char kSignature[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  if (b_.size() < 8 || std::memcmp(b_.data(), kSignature, 8) != 0)
    throw FormatError(where_ + " is not an HDF5 file (no HDF5 signature: another format, or cut short)");
  const auto unsupported = [&](const std::string& what) {
    throw FormatError(where_ + ": " + what +
                      "; brdfmix reads the HDF5 subset of the published weights files (superblock version 0, "
                      "8-byte offsets, no user block)");
  };
  const uint64_t version = uint(8, 1, "the superblock version");
  if (version != 0) unsupported("HDF5 superblock version " + std::to_string(version));
  need(0, 96, "the superblock");
  if (uint(9, 1, "") != 0 || uint(10, 1, "") != 0 || uint(12, 1, "") != 0)
    unsupported("the superblock's free-space, root-entry or shared-header version is not 0");
  if (uint(13, 1, "") != 8 || uint(14, 1, "") != 8)
    unsupported("offsets of " + std::to_string(uint(13, 1, "")) + " and lengths of " + std::to_string(uint(14, 1, "")) +
                " bytes");
  leaf_k_ = int(uint(16, 2, ""));
  internal_k_ = int(uint(18, 2, ""));
  if (leaf_k_ == 0 || internal_k_ == 0) corrupt("the superblock's B-tree K values are 0");
  if (uint(24, 8, "") != 0) unsupported("a base address of " + std::to_string(uint(24, 8, "")) + " (a user block)");
  const uint64_t eof = uint(40, 8, "");
  if (eof == kUndefined) corrupt("the superblock has no end-of-file address");
  if (eof > b_.size())
    throw FormatError(where_ + " is truncated: its superblock gives " + std::to_string(eof) + " bytes, the file has " +
                      std::to_string(b_.size()) + "; download it again");
  if (uint(48, 8, "") != kUndefined) unsupported("a driver information block");
  root_ = uint(64, 8, "");
}

Hdf5Subset::Header Hdf5Subset::read_header(uint64_t address, const std::string& object) const {
  const std::string what = "the object header of " + quote(object);
  need(address, 16, what.c_str());
  const uint64_t version = uint(address, 1, "");
  if (version != 1)
    throw FormatError(where_ + ": " + what +
                      (b_.compare(std::size_t(address), 4, "OHDR") == 0 ? std::string(" is version 2 (HDF5 1.8 format)")
                                                                        : " has version " + std::to_string(version)) +
                      "; brdfmix reads the version 1 headers of the published weights files");
  Header h;
  std::vector<std::pair<uint64_t, uint64_t>> chunks = {{address + 16, uint(address + 8, 4, "")}};
  // The chunk list grows as continuations are met; its bound ends continuation cycles.
  for (std::size_t c = 0; c < chunks.size(); ++c) {
    const uint64_t start = chunks[c].first, end = start + chunks[c].second;
    need(start, chunks[c].second, (what + ", a chunk").c_str());
    uint64_t pos = start;
    while (end - pos >= 8) {  // fewer than 8 bytes left: alignment padding
      Message m{uint16_t(uint(pos, 2, "")), uint8_t(uint(pos + 4, 1, "")), pos + 8, uint(pos + 2, 2, "")};
      if (m.size > end - m.at) corrupt(what + ": a message runs past the end of its chunk");
      if (!known_message(m.type))
        throw FormatError(where_ + ": " + what + " holds a header message of type " + std::to_string(m.type) +
                          ", which the published weights files do not use; brdfmix does not read it");
      if (m.type == kContinuation) {
        if (m.size < 16) corrupt(what + ": a continuation message is too short");
        if (chunks.size() >= kMaxChunks)
          corrupt(what + " has more than " + std::to_string(kMaxChunks) + " continuation chunks (a cycle?)");
        chunks.emplace_back(uint(m.at, 8, ""), uint(m.at + 8, 8, ""));
      }
      h.messages.push_back(m);
      if (h.messages.size() > kMaxMessages)
        corrupt(what + " has more than " + std::to_string(kMaxMessages) + " messages");
      pos = m.at + m.size;
    }
  }
  return h;
}

void Hdf5Subset::search_btree(uint64_t node, int level, const std::string& name, uint64_t heap_data, uint64_t heap_size,
                              const std::string& group, const std::string& prefix, std::size_t& budget,
                              uint64_t& found) const {
  const std::string of_group = " of group " + quote(group) + " (looking up " + quote(prefix) + ")";
  const std::string what = "the B-tree" + of_group;
  const auto step = [&] {
    if (budget == 0) corrupt(what + " takes more than " + std::to_string(kMaxSteps) + " steps to search (a cycle?)");
    --budget;
  };
  step();
  need(node, 24, what.c_str());
  if (b_.compare(std::size_t(node), 4, "TREE") != 0 || uint(node + 4, 1, "") != 0)
    corrupt(what + ": no group B-tree node at byte " + std::to_string(node));
  const int node_level = int(uint(node + 5, 1, ""));
  if ((level >= 0 && node_level != level) || node_level > int(kMaxBtreeLevel))
    corrupt(what + ": a node of level " + std::to_string(node_level) + " where level " + std::to_string(level) +
            " belongs");
  const uint64_t entries = uint(node + 6, 2, "");
  if (entries > 2 * uint64_t(internal_k_))
    corrupt(what + ": a node of " + std::to_string(entries) +
            " entries (at most 2K = " + std::to_string(2 * internal_k_) + ")");
  // Keys (heap offsets) and children alternate after the 24-byte node header: key0 child0 key1 ...
  need(node + 24, (2 * entries + 1) * 8, what.c_str());
  for (uint64_t i = 0; i < entries && found == kUndefined; ++i) {
    step();
    const uint64_t child = uint(node + 24 + i * 16 + 8, 8, "");
    if (node_level > 0) {
      search_btree(child, node_level - 1, name, heap_data, heap_size, group, prefix, budget, found);
      continue;
    }
    const std::string snod = "a symbol table node" + of_group;
    need(child, 8, snod.c_str());
    if (b_.compare(std::size_t(child), 4, "SNOD") != 0 || uint(child + 4, 1, "") != 1)
      corrupt(snod + ": no version 1 symbol table node at byte " + std::to_string(child));
    const uint64_t symbols = uint(child + 6, 2, "");
    if (symbols > 2 * uint64_t(leaf_k_))
      corrupt(snod + " holds " + std::to_string(symbols) + " entries (at most 2K = " + std::to_string(2 * leaf_k_) +
              ")");
    need(child + 8, symbols * 40, snod.c_str());
    for (uint64_t j = 0; j < symbols; ++j) {
      step();
      const uint64_t entry = child + 8 + j * 40;
      const uint64_t name_offset = uint(entry, 8, "");
      if (name_offset >= heap_size) corrupt(snod + ": a link name outside the group's local heap");
      // The name and its NUL compared in place: an entry costs the looked-up name's length at most.
      if (heap_size - name_offset < name.size() + 1 ||
          std::memcmp(b_.data() + heap_data + name_offset, name.c_str(), name.size() + 1) != 0)
        continue;
      if (uint(entry + 16, 4, "") == 2)  // cache type 2: a soft link (the scratch pad holds its target)
        throw FormatError(where_ + ": " + quote(prefix) +
                          " is a soft link; brdfmix reads only datasets stored in the file itself (hard links)");
      found = uint(entry + 8, 8, "");
      return;
    }
  }
}

uint64_t Hdf5Subset::find_link(const Header& group, const std::string& group_name, const std::string& name,
                               const std::string& path, const std::string& prefix) const {
  const Message* stab = group.find(kSymbolTable);
  if (!stab) {
    // HDF5 1.8 groups (link messages) are what libhdf5 turns a group into to store an external or
    // user-defined link: name the link when it is the one looked up, refuse the format otherwise.
    for (const Message& m : group.messages) {
      if (m.type != kLink || m.size < 3) continue;
      const uint64_t end = m.at + m.size;
      const uint64_t flags = uint(m.at + 1, 1, "");
      uint64_t p = m.at + 2, type = 0;
      if (flags & 0x8) type = uint(p++, 1, "");
      p += (flags & 0x4 ? 8 : 0) + (flags & 0x10 ? 1 : 0);
      const unsigned length_size = 1u << (flags & 3);
      if (p + length_size > end) continue;
      const uint64_t length = uint(p, length_size, "");
      p += length_size;
      if (length > end - p || b_.compare(std::size_t(p), std::size_t(length), name) != 0 || length != name.size())
        continue;
      if (type != 0)
        throw FormatError(where_ + ": " + quote(prefix) + " is " +
                          (type == 1    ? "a soft link"
                           : type == 64 ? "an external link"
                                        : "a user-defined link") +
                          "; brdfmix reads only datasets stored in the file itself (hard links)");
    }
    if (group.find(kLink) || group.find(kLinkInfo))
      throw FormatError(where_ + ": group " + quote(group_name) +
                        " stores its links as HDF5 1.8 link messages; brdfmix reads the symbol-table groups of "
                        "the published weights files");
    throw FormatError(where_ + ": " + quote(group_name) + " (on the way to '" + path + "') is not a group");
  }
  if (stab->size < 16) corrupt("the symbol table message of " + quote(group_name) + " is too short");
  const uint64_t btree = uint(stab->at, 8, ""), heap = uint(stab->at + 8, 8, "");
  const std::string heap_what = "the local heap of group " + quote(group_name);
  need(heap, 32, heap_what.c_str());
  if (b_.compare(std::size_t(heap), 4, "HEAP") != 0 || uint(heap + 4, 1, "") != 0)
    corrupt(heap_what + ": no version 0 local heap at byte " + std::to_string(heap));
  const uint64_t heap_size = uint(heap + 8, 8, ""), heap_data = uint(heap + 24, 8, "");
  need(heap_data, heap_size, heap_what.c_str());
  std::size_t budget = kMaxSteps;
  uint64_t found = kUndefined;
  search_btree(btree, -1, name, heap_data, heap_size, group_name, prefix, budget, found);
  return found;
}

Hdf5Dataset Hdf5Subset::find_dataset(const std::string& path) const {
  std::vector<std::string> parts;
  for (std::size_t start = 0; start <= path.size();) {
    const std::size_t slash = std::min(path.find('/', start), path.size());
    parts.push_back(path.substr(start, slash - start));
    if (parts.back().empty() || parts.size() > kMaxPathComponents)
      throw InvalidArgument("Hdf5Subset::find_dataset: '" + path + "' is not a relative path of at most " +
                            std::to_string(kMaxPathComponents) + " names");
    start = slash + 1;
  }
  uint64_t address = root_;
  std::string prefix, group_name = "/";
  for (const std::string& part : parts) {
    const Header group = read_header(address, group_name);
    prefix += (prefix.empty() ? "" : "/") + part;
    address = find_link(group, group_name, part, path, prefix);
    if (address == kUndefined)
      throw FormatError(where_ + " has no dataset '" + path +
                        "' (a weights file holds dense_N/dense_N/kernel:0 and bias:0 for each Dense layer)");
    group_name = prefix;
  }
  const Header h = read_header(address, path);
  const std::string ds = where_ + ": dataset '" + path + "'";
  if (h.find(kSymbolTable) || h.find(kLinkInfo))
    throw FormatError(where_ + ": '" + path + "' is a group, not a dataset");
  const auto one = [&](uint16_t type, const char* name, uint64_t min_size) {
    const std::size_t n = h.count(type);
    if (n != 1) corrupt("dataset '" + path + "' has " + std::to_string(n) + " " + name + " messages (1 belongs)");
    const Message* m = h.find(type);
    if (m->size < min_size) corrupt("the " + std::string(name) + " message of dataset '" + path + "' is too short");
    if (m->flags & 0x2)
      throw FormatError(ds + " has a shared " + name + "; brdfmix reads only datasets that describe themselves");
    return m;
  };
  // Where the values are, first: another file, a view of other files, or transformed bytes.
  if (const Message* ext = h.find(kExternalFiles))
    throw FormatError(
        ds + " uses external storage (" +
        (ext->size >= 8 ? std::to_string(uint(ext->at + 6, 2, "")) + " other file(s)" : std::string("unreadable")) +
        "); brdfmix reads only values stored in the file");
  const Message* layout = one(kLayout, "layout", 2);
  const uint64_t layout_version = uint(layout->at, 1, ""), layout_class = uint(layout->at + 1, 1, "");
  if (layout_version == 4 && layout_class == 3)
    throw FormatError(ds +
                      " is a virtual dataset (its values live in other files); brdfmix reads only values stored in "
                      "the file");
  if (const Message* filters = h.find(kFilterPipeline)) {
    // Version 1 pads 6 bytes after the filter count; version 2 does not.
    const uint64_t id_at = filters->at + (uint(filters->at, 1, "") == 1 ? 8 : 2);
    throw FormatError(ds + " uses HDF5 filter " +
                      (id_at + 2 <= filters->at + filters->size ? std::to_string(uint(id_at, 2, "")) : "(unreadable)") +
                      " (compressed or transformed values); brdfmix reads only unfiltered contiguous datasets");
  }
  if (layout_version != 3 || layout_class != 1)
    throw FormatError(ds + " has " +
                      (layout_version != 3 ? "a version " + std::to_string(layout_version) + " layout message"
                       : layout_class == 0 ? std::string("compact storage")
                       : layout_class == 2 ? std::string("chunked storage")
                                           : "storage class " + std::to_string(layout_class)) +
                      "; brdfmix reads only the contiguous datasets of the published weights files");
  // The values' type: little-endian IEEE float32, bit for bit the description h5py writes.
  const Message* type = one(kDatatype, "datatype", 8);
  if ((uint(type->at, 1, "") & 0xF) != 1) throw FormatError(ds + " is not floating point");
  static const unsigned char kFloat32Le[20] = {0x11, 0x20, 0x1f, 0x00, 4, 0,  0,   0, 0, 0,
                                               32,   0,    23,   8,    0, 23, 127, 0, 0, 0};
  if (type->size < 20 || b_.compare(std::size_t(type->at), 20, reinterpret_cast<const char*>(kFloat32Le), 20) != 0)
    throw FormatError(ds + " is floating point of " + std::to_string(uint(type->at + 4, 4, "")) +
                      " bytes but not little-endian IEEE float32, the type brdfmix reads");
  // The shape: a version 1 simple dataspace.
  const Message* space = one(kDataspace, "dataspace", 8);
  const uint64_t space_version = uint(space->at, 1, ""), rank = uint(space->at + 1, 1, "");
  const uint64_t space_flags = uint(space->at + 2, 1, "");
  if (space_version != 1 || (space_flags & 0x2) || rank > kMaxRank)
    throw FormatError(ds + " has a dataspace of version " + std::to_string(space_version) + ", rank " +
                      std::to_string(rank) + (space_flags & 0x2 ? ", permuted" : "") +
                      "; brdfmix reads version 1 dataspaces of rank at most " + std::to_string(kMaxRank));
  if (space->size < 8 + rank * 8 * (space_flags & 0x1 ? 2 : 1))
    corrupt("the dataspace message of dataset '" + path + "' is too short for rank " + std::to_string(rank));
  Hdf5Dataset out;
  out.path = path;
  out.count = 1;
  // Values beyond what the file's bytes can hold are refused before the product can overflow.
  const uint64_t max_count = b_.size() / 4;
  for (uint64_t i = 0; i < rank; ++i) {
    const uint64_t dim = uint(space->at + 8 + i * 8, 8, "");
    out.dims.push_back(dim);
    if (dim != 0 && out.count > max_count / dim)
      corrupt("dataset '" + path + "' claims more values than the file's " + std::to_string(b_.size()) +
              " bytes can hold");
    out.count *= dim;
  }
  if (layout->size < 18) corrupt("the layout message of dataset '" + path + "' is too short");
  out.offset = uint(layout->at + 2, 8, "");
  out.stored = uint(layout->at + 10, 8, "");
  if (out.offset == kUndefined) throw FormatError(ds + " has no stored values (it was created but never written)");
  need(out.offset, out.stored, ("the values of dataset '" + path + "'").c_str());
  return out;
}

std::vector<float> Hdf5Subset::read_values(const Hdf5Dataset& d) const {
  if (d.count > b_.size() / 4) corrupt("dataset '" + d.path + "' claims more values than the file holds");
  // Checked here rather than in find_dataset, as libhdf5 does: a caller comparing shapes first
  // reports a dataspace edited without its storage as the wrong shape it is.
  if (d.stored != d.count * 4)
    corrupt("dataset '" + d.path + "' stores " + std::to_string(d.stored) + " bytes for " + std::to_string(d.count) +
            " float32 values");
  need(d.offset, d.stored, ("the values of dataset '" + d.path + "'").c_str());
  std::vector<float> values(std::size_t(d.count));
  const unsigned char* p = reinterpret_cast<const unsigned char*>(b_.data()) + d.offset;
  for (std::size_t i = 0; i < values.size(); ++i, p += 4) {
    const uint32_t bits = uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
    std::memcpy(&values[i], &bits, 4);  // little-endian IEEE float32, whatever the host's byte order
  }
  return values;
}

}  // namespace brdfmix
