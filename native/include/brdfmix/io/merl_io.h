#pragma once
// MERL .binary files (docs/PIPELINE.md §0): three int32 (90, 90, 180), then 3 x 1,458,000 float64,
// channel-major, index = phi_d + 180 * (theta_d + 90 * theta_h), stored = physical / channel scale.
// Negative, NaN or infinite stored values, and values beyond float32 once scaled, mark missing samples.
#include <memory>
#include <string>

#include "brdfmix/base/mapped_file.h"
#include "brdfmix/io/material.h"

namespace brdfmix {

constexpr std::size_t kMerlHeaderBytes = 3 * sizeof(int32_t);
constexpr std::size_t kMerlFileBytes = kMerlHeaderBytes + merl::kValues * sizeof(double);

/// Checks a MERL file's header and size (FormatError naming `path`); reads no sample.
void validate_merl(const unsigned char* data, std::size_t size, const std::string& path);

/// A stored value of channel c in physical units; false (physical = 0) when it marks a missing
/// sample: negative, NaN, infinite, or beyond float32's range once scaled.
bool decode_merl_value(double stored, int channel, float& physical);

/// A memory-mapped, validated MERL file. Validation reads only the header and the size; the
/// samples are decoded on demand.
class MerlFile {
 public:
  /// Throws IoError (cannot open) or FormatError (truncated, wrong dims, size mismatch).
  explicit MerlFile(const std::string& path);
  const std::string& path() const { return map_.path(); }
  /// Stored (unscaled) float64 value of channel c at a flat sample index.
  double stored(int c, std::size_t sample) const;
  /// Full table in physical units with the validity mask.
  TabularBrdf table() const;
  /// The phi_d = 90 deg plane only (8,100 samples).
  SlicePlane slice_plane() const;
  /// The file's bytes, unchanged (exporting a MERL material copies them bit-exactly).
  const unsigned char* bytes() const { return map_.data(); }
  std::size_t byte_size() const { return map_.size(); }

 private:
  MappedFile map_;
};

/// Reads a table (same as MerlFile(path).table()).
TabularBrdf read_merl(const std::string& path);

/// Writes a table as a MERL .binary (invalid samples written as -1), atomically. A table read from
/// such a file writes back bit-exactly.
void write_merl(const std::string& path, const TabularBrdf& table);
/// The same from a table's arrays: values #merl::kValues channel-major, valid #merl::kSamples.
void write_merl(const std::string& path, const float* values, const uint8_t* valid);

/// A Material over a MERL file.
MaterialPtr open_merl_material(const std::string& path);

/// Writes any material as a MERL .binary, atomically: a MERL-file material is copied byte for byte
/// (bit-exact), any other is tabulated and written with write_merl.
void export_merl(const Material& material, const std::string& path);

}  // namespace brdfmix
