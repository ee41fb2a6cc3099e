#pragma once
// brdfmix's own reader of the HDF5 subset the published NBRDF weights files use (Keras 2.2 through
// h5py, default settings): superblock version 0 with 8-byte offsets and lengths, version 1 object
// headers (with continuation chunks), groups as symbol tables (version 1 B-tree of group nodes,
// symbol table nodes, local heap), datasets of little-endian IEEE float32 with a version 1
// dataspace and a contiguous version 3 layout. Everything else is refused with a FormatError naming
// the file and the field; the features that would read other files (external links and storage,
// virtual datasets, filters) are named as such.
//
// Why not libhdf5: it is not made for hostile input (a damaged file kept HDF5 1.10.8 in H5Dopen2
// for good). This reader works on bytes already in memory: every offset and length is checked
// against them before use, every loop and the B-tree descent have a bound, and values are
// allocated only for a dataset whose stored bytes are in the file.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace brdfmix {

/// A float32 dataset found by Hdf5Subset::find_dataset: its shape, and where its values are.
struct Hdf5Dataset {
  std::string path;
  std::vector<uint64_t> dims;  ///< the dataspace's current dimensions (C order)
  uint64_t offset = 0;         ///< first byte of the contiguous values in the file
  uint64_t count = 0;          ///< number of values (product of dims, at most the file's size / 4)
  uint64_t stored = 0;         ///< bytes stored at offset (in the file; read_values checks = count * 4)
};

/// The HDF5 bytes of one file, read-only. Not a general HDF5 reader: see the file comment.
class Hdf5Subset {
 public:
  /// Checks the superblock. `bytes` must outlive the reader; `where` names the file in errors
  /// (e.g. "NBRDF weights file 'x.h5'"). Throws FormatError.
  Hdf5Subset(const std::string& bytes, std::string where);

  /// Looks up `path` ("a/b/c", relative to the root group, each component a hard link in a
  /// symbol-table group) and checks its header: float32 LE, contiguous, stored in the file. Throws
  /// FormatError: missing ("has no dataset"), a soft / external link, not a dataset, external
  /// storage, virtual, filtered, chunked or compact storage, not floating point, another float
  /// format, damaged structures.
  Hdf5Dataset find_dataset(const std::string& path) const;

  /// The values of a dataset find_dataset returned: count floats (allocated from the validated
  /// count). Throws FormatError when the stored bytes are not count * 4.
  std::vector<float> read_values(const Hdf5Dataset& d) const;

 private:
  struct Message;
  struct Header;
  [[noreturn]] void corrupt(const std::string& field) const;
  uint64_t uint(uint64_t at, unsigned size, const char* field) const;
  void need(uint64_t at, uint64_t size, const char* field) const;
  Header read_header(uint64_t address, const std::string& object) const;
  uint64_t find_link(const Header& group, const std::string& group_name, const std::string& name,
                     const std::string& path, const std::string& prefix) const;
  void search_btree(uint64_t node, int level, const std::string& name, uint64_t heap_data, uint64_t heap_size,
                    const std::string& group, const std::string& prefix, std::size_t& budget, uint64_t& found) const;

  const std::string& b_;
  std::string where_;
  int leaf_k_ = 0, internal_k_ = 0;
  uint64_t root_ = 0;
};

}  // namespace brdfmix
