#include "brdfmix/io/merl_io.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <vector>

#include "brdfmix/base/atomic_file.h"
#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"

namespace brdfmix {
namespace {

constexpr std::size_t kDataOffset = kMerlHeaderBytes;

// MERL files are little-endian; doubles start at byte 12, so reads go through memcpy (unaligned).
inline double load_double(const unsigned char* p) {
  double v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

}  // namespace

bool decode_merl_value(double stored, int channel, float& physical) {
  // Valid: finite, not negative and, in physical units, within float32's range (beyond FLT_MAX the
  // table's float would be +inf, and the double-to-float conversion undefined).
  const double v = stored * merl::kChannelScale[channel];
  if (!(std::isfinite(stored) && stored >= 0.0 && v <= double(std::numeric_limits<float>::max()))) {
    physical = 0.0f;
    return false;
  }
  physical = float(v);
  return true;
}

void validate_merl(const unsigned char* data, std::size_t size, const std::string& path) {
  if (size < kMerlHeaderBytes)
    throw FormatError("'" + path + "' is not a MERL .binary file: " + std::to_string(size) +
                      " bytes, shorter than the 12-byte header");
  int32_t dims[3];
  std::memcpy(dims, data, sizeof dims);
  // Check the dimensions before any size arithmetic: a corrupt header must not make us allocate.
  if (dims[0] != merl::kThetaH || dims[1] != merl::kThetaD || dims[2] != merl::kPhiD)
    throw FormatError("'" + path + "' has header dimensions (" + std::to_string(dims[0]) + ", " +
                      std::to_string(dims[1]) + ", " + std::to_string(dims[2]) +
                      "); a MERL .binary file has (90, 90, 180)");
  if (size != kMerlFileBytes)
    throw FormatError("'" + path + "' has " + std::to_string(size) + " bytes; a MERL .binary file has " +
                      std::to_string(kMerlFileBytes) + " (" + (size < kMerlFileBytes ? "truncated" : "trailing data") +
                      ")");
}

namespace {

class MerlMaterial final : public Material {
 public:
  explicit MerlMaterial(const std::string& path)
      : file_(path), name_(std::filesystem::u8path(path).stem().u8string()) {}
  const std::string& name() const override { return name_; }
  std::string source() const override { return file_.path(); }
  std::string kind() const override { return "merl"; }
  TabularBrdf table() const override { return file_.table(); }
  SlicePlane slice_plane() const override { return file_.slice_plane(); }
  const MerlFile& file() const { return file_; }

 private:
  MerlFile file_;
  std::string name_;
};

}  // namespace

MerlFile::MerlFile(const std::string& path) : map_(path) { validate_merl(map_.data(), map_.size(), map_.path()); }

double MerlFile::stored(int c, std::size_t sample) const {
  return load_double(map_.data() + kDataOffset + (std::size_t(c) * merl::kSamples + sample) * sizeof(double));
}

TabularBrdf MerlFile::table() const {
  TabularBrdf t;
  const unsigned char* base = map_.data() + kDataOffset;
  parallel_for(
      merl::kSamples,
      [&](std::size_t begin, std::size_t end) {
        for (int c = 0; c < 3; ++c) {
          const unsigned char* src = base + std::size_t(c) * merl::kSamples * sizeof(double);
          float* dst = t.values.data() + std::size_t(c) * merl::kSamples;
          for (std::size_t s = begin; s < end; ++s)
            if (!decode_merl_value(load_double(src + s * sizeof(double)), c, dst[s])) t.valid[s] = 0;
        }
        // Invalid in any channel => invalid sample, stored as 0 in every channel.
        for (std::size_t s = begin; s < end; ++s)
          if (!t.valid[s])
            for (int c = 0; c < 3; ++c) t.values[std::size_t(c) * merl::kSamples + s] = 0.0f;
      },
      1 << 16);
  return t;
}

SlicePlane MerlFile::slice_plane() const {
  SlicePlane plane;
  for (int td = 0; td < merl::kThetaD; ++td)
    for (int th = 0; th < merl::kThetaH; ++th) {
      const std::size_t s = merl::sample_index(th, td, SlicePlane::kPhiDBin);
      const std::size_t px = std::size_t(td) * merl::kThetaH + th;
      float v[3];
      bool ok = true;
      for (int c = 0; c < 3; ++c) ok = decode_merl_value(stored(c, s), c, v[c]) && ok;
      plane.valid[px] = ok;
      for (int c = 0; c < 3; ++c) plane.rgb[px * 3 + c] = ok ? v[c] : 0.0f;
    }
  return plane;
}

TabularBrdf read_merl(const std::string& path) { return MerlFile(path).table(); }

void write_merl(const std::string& path, const TabularBrdf& table) {
  if (table.values.size() != merl::kValues || table.valid.size() != merl::kSamples)
    throw InvalidArgument("write_merl: the table does not have the MERL grid's size");
  write_merl(path, table.values.data(), table.valid.data());
}

void write_merl(const std::string& path, const float* values, const uint8_t* valid) {
  // Converted and written in blocks (1 MB of float64): no 35 MB staging buffer to zero, fault in and
  // free, so writing costs about what the file system takes for the bytes.
  constexpr std::size_t kBlock = std::size_t(1) << 17;
  write_file_atomically(path, [&](std::ostream& os) {
    const int32_t dims[3] = {merl::kThetaH, merl::kThetaD, merl::kPhiD};
    os.write(reinterpret_cast<const char*>(dims), sizeof dims);
    std::vector<double> block(kBlock);
    for (int c = 0; c < 3; ++c) {
      const double scale = merl::kChannelScale[c];
      const float* channel = values + std::size_t(c) * merl::kSamples;
      for (std::size_t begin = 0; begin < merl::kSamples; begin += kBlock) {
        const std::size_t n = std::min(kBlock, merl::kSamples - begin);
        for (std::size_t i = 0; i < n; ++i) {
          const float f = channel[begin + i];
          block[i] = (valid[begin + i] && std::isfinite(f)) ? double(f) / scale : -1.0;
        }
        os.write(reinterpret_cast<const char*>(block.data()), std::streamsize(n * sizeof(double)));
      }
    }
  });
}

MaterialPtr open_merl_material(const std::string& path) { return std::make_shared<MerlMaterial>(path); }

void export_merl(const Material& material, const std::string& path) {
  if (const auto* merl_material = dynamic_cast<const MerlMaterial*>(&material)) {
    // A MERL source is copied byte for byte: its float64 values survive unchanged.
    const MerlFile& f = merl_material->file();
    write_file_atomically(
        path,
        [&](std::ostream& os) { os.write(reinterpret_cast<const char*>(f.bytes()), std::streamsize(f.byte_size())); },
        {f.path()});
    return;
  }
  write_merl(path, material.table());
}

}  // namespace brdfmix
