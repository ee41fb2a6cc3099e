#pragma once
// A database: a named, ordered set of materials from one source (docs/PIPELINE.md §0).
//   "builtin"                 the procedural database (builtin_database.h)
//   a folder of *.binary      MERL files, memory-mapped, read on demand
//   a folder of *.h5 + *.json neural-BRDF networks (nbrdf.h), tabulated on demand
#include <cstdint>
#include <string>
#include <vector>

#include "brdfmix/base/progress.h"
#include "brdfmix/io/material.h"
#include "brdfmix/slices/image_slice.h"

namespace brdfmix {

/// Identity of one source file, for content-keyed caches (size and modification time).
struct FileStamp {
  std::string path;
  std::uintmax_t size = 0;
  std::int64_t mtime_ns = 0;
};

class Database {
 public:
  /// Opens "builtin" or a folder (kind detected from its files). Throws IoError for a missing or
  /// unreadable folder, FormatError for an empty folder, a folder mixing kinds, or a bad file
  /// (the message names the file).
  static Database open(const std::string& path_or_builtin);
  /// A database over given materials (tests, created sets).
  Database(std::string kind, std::string path, std::vector<MaterialPtr> materials, std::vector<FileStamp> stamps);

  const std::string& kind() const { return kind_; }
  const std::string& path() const { return path_; }
  std::size_t size() const { return materials_.size(); }
  const std::vector<std::string>& names() const { return names_; }
  const std::vector<FileStamp>& stamps() const { return stamps_; }

  const MaterialPtr& material(std::size_t index) const;
  /// Throws InvalidArgument naming the closest existing name.
  const MaterialPtr& material(const std::string& name) const;
  /// -1 when absent.
  std::ptrdiff_t index_of(const std::string& name) const;

  /// The slice base: row i = image slice of material i, flattened HWC (#size by spec.features()).
  /// `out` must hold size() * spec.features() floats; `valid` (optional) size() * rows * cols.
  void slice_base(const SliceSpec& spec, float* out, uint8_t* valid, const ProgressCallback& progress = {}) const;

 private:
  std::string kind_, path_;
  std::vector<MaterialPtr> materials_;
  std::vector<std::string> names_;
  std::vector<FileStamp> stamps_;
};

/// The name in `names` nearest to `wanted` (case-insensitive edit distance); "" if names is empty.
std::string closest_name(const std::string& wanted, const std::vector<std::string>& names);

}  // namespace brdfmix
