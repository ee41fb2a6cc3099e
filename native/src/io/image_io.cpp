// Image files: the only file that includes an image library. Writes are atomic (atomic_file.h).
//
// Libraries (both Debian-packaged, compiled into this file, nothing to load at run time):
//   tinyexr 1.0.1 (libtinyexr-dev, BSD-3-Clause)  float OpenEXR, ZIP-compressed, over zlib (static)
//   stb (libstb-dev, MIT / public domain)        stb_image (PNG read), stb_image_write (PNG write),
//                                                stb_truetype (label text)
// No JPEG: Debian's stb_image JPEG decoder (2022-09) lacks upstream's later bounds checks, and fuzzing
// found a heap overflow and a Huffman-decode assert (an out-of-bounds read once asserts are compiled
// out) in it; LUTs and thumbnails are lossless anyway, so a JPEG is refused by name.
// Why not OpenImageIO (what this file used before): Debian's libOpenImageIO pulls ~250 shared libraries
// (ffmpeg, GDAL, OpenCV...) into the wheel, and inside Blender a second OpenImageIO/OpenEXR next to
// Blender's own invites symbol clashes. OpenEXR + libpng + FreeType was the other candidate: nine
// shared libraries to vendor (OpenEXR, Iex, IlmThread, Imath, libpng, FreeType, Brotli x2, bzip2;
// 5.4 MB) for the same four functions. tinyexr + stb are compiled in here and need only zlib, linked
// statically with hidden symbols: no shared library at all. Measured in THIRD_PARTY.md (wheel size,
// dependency closure; Blender 3.4 / bpy 4.5 / bpy 5.2 read the EXRs, blender_tests/test_native_in_blender.py).
//
// EXR conventions kept from the OpenImageIO version, so files written before read the same:
// channels named R, G, B, A (then channel4, channel5...; one channel is Y), stored in the file in the
// sorted order OpenEXR requires, read back as R, G, B, A first, then the others in file order.
#include "brdfmix/io/image_io.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <numeric>

#include "brdfmix/base/atomic_file.h"
#include "brdfmix/base/error.h"
#include "brdfmix/base/regular_file.h"

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#pragma GCC diagnostic ignored "-Wtype-limits"
#pragma GCC diagnostic ignored "-Wshadow"
#if !defined(__clang__)
#pragma GCC diagnostic ignored "-Wclass-memaccess"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#endif
#define TINYEXR_USE_MINIZ 0  // zlib
#define TINYEXR_USE_THREAD 0
#define TINYEXR_USE_OPENMP 0
#define TINYEXR_IMPLEMENTATION
#include <tinyexr.h>
#include <zlib.h>
#define STBI_NO_STDIO  // files are read here, so every format goes through the same checks
#define STBI_ONLY_PNG
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>
#define STBI_WRITE_NO_STDIO
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>
#define STBTT_STATIC
#define STB_TRUETYPE_IMPLEMENTATION
#include <stb/stb_truetype.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace brdfmix {
namespace {

std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::u8path(path).extension().u8string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

// The whole file, through the regular-file check (a FIFO, device or folder is refused, never
// waited on), at most 1 GiB.
std::vector<unsigned char> file_bytes(const std::string& path, const char* what) {
  std::error_code ec;
  if (!std::filesystem::exists(std::filesystem::u8path(path), ec))
    throw IoError(std::string("cannot read ") + what + " '" + path + "': no such file or not readable");
  const std::string text = read_regular_file(path, std::size_t(1) << 30);
  return std::vector<unsigned char>(text.begin(), text.end());
}

void check_size(const std::string& path, long long w, long long h, long long channels, std::size_t max_values) {
  if (w < 1 || h < 1 || channels < 1) throw FormatError("cannot read image '" + path + "': it has an empty size");
  if (double(w) * double(h) * double(channels) > double(max_values))
    throw FormatError("image '" + path + "' is " + std::to_string(w) + " x " + std::to_string(h) + " x " +
                      std::to_string(channels) + "; the limit here is " + std::to_string(max_values) + " values");
}

// tinyexr error strings are malloc'ed; this owns one.
struct ExrError {
  const char* msg = nullptr;
  ~ExrError() {
    if (msg) FreeEXRErrorMessage(msg);
  }
  std::string text() const { return msg ? msg : "unknown tinyexr error"; }
};

std::string channel_name(int c, int channels) {
  if (channels == 1) return "Y";
  static const char* const rgba[] = {"R", "G", "B", "A"};
  return c < 4 ? rgba[c] : "channel" + std::to_string(c);
}

void write_exr(const std::string& path, const Image& image) {
  const int n = image.channels;
  const std::size_t npix = std::size_t(image.width) * image.height;
  // File order = names sorted by strcmp (OpenEXR keeps channels in a sorted map).
  std::vector<std::string> names(n);
  for (int c = 0; c < n; ++c) names[c] = channel_name(c, n);
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return names[a] < names[b]; });

  std::vector<std::vector<float>> planes(n, std::vector<float>(npix));
  for (std::size_t p = 0; p < npix; ++p)
    for (int c = 0; c < n; ++c) planes[c][p] = image.pixels[p * n + c];
  std::vector<EXRChannelInfo> infos(n);
  std::vector<int> types(n, TINYEXR_PIXELTYPE_FLOAT);
  std::vector<unsigned char*> pointers(n);
  for (int k = 0; k < n; ++k) {
    std::memset(&infos[k], 0, sizeof(EXRChannelInfo));
    std::strncpy(infos[k].name, names[order[k]].c_str(), sizeof(infos[k].name) - 1);
    infos[k].x_sampling = infos[k].y_sampling = 1;
    pointers[k] = reinterpret_cast<unsigned char*>(planes[order[k]].data());
  }
  EXRHeader header;
  InitEXRHeader(&header);
  header.num_channels = n;
  header.channels = infos.data();
  header.pixel_types = types.data();
  header.requested_pixel_types = types.data();
  header.compression_type = TINYEXR_COMPRESSIONTYPE_ZIP;
  EXRImage exr;
  InitEXRImage(&exr);
  exr.num_channels = n;
  exr.width = image.width;
  exr.height = image.height;
  exr.images = pointers.data();
  unsigned char* memory = nullptr;
  ExrError err;
  const std::size_t size = SaveEXRImageToMemory(&exr, &header, &memory, &err.msg);
  std::unique_ptr<unsigned char, decltype(&std::free)> owned(memory, &std::free);
  if (size == 0) throw IoError("cannot encode EXR for '" + path + "': " + err.text());
  write_file_atomically(
      path, [&](std::ostream& out) { out.write(reinterpret_cast<const char*>(memory), std::streamsize(size)); });
}

// tinyexr 1.0.1 asserts (ends the process, where asserts are on) on a `type` attribute that is
// unknown or contradicts whether the part is tiled (a `tiles` attribute in a file whose version has
// the tiled bit), and on a `tiles` attribute that is not 9 bytes: checked here first, on the raw
// attribute list (name\0 type\0 int32 size, value; an empty name ends it), every length bounded.
// tinyexr converts the header it has read so far even when an attribute fails to parse (a size-0
// value, an unknown compression...), so the type and tiles state must agree after every attribute,
// not only at the end: tinyexr may stop at any of them.
void check_exr_attributes(const std::string& path, const std::vector<unsigned char>& bytes, bool version_tiled) {
  const auto fail = [&](const std::string& why) {
    throw FormatError("cannot read image '" + path + "': " + why + " (save a single-part scanline or tiled EXR)");
  };
  const auto c_string = [&](std::size_t& at) {
    const auto* begin = bytes.data() + at;
    const auto* end = static_cast<const unsigned char*>(std::memchr(begin, 0, bytes.size() - at));
    if (!end) fail("the header is cut short");
    at += static_cast<std::size_t>(end - begin) + 1;
    return std::string(reinterpret_cast<const char*>(begin), static_cast<std::size_t>(end - begin));
  };
  std::string type, type_problem;
  bool tiled = false, tiled_type_before_tiles = false;
  std::size_t at = 8;  // after the magic number and the version field
  while (true) {
    if (at >= bytes.size()) fail("the header is cut short");
    const std::string name = c_string(at);
    if (name.empty()) break;  // end of the header
    c_string(at);             // the attribute's type name
    if (bytes.size() - at < 4) fail("the header is cut short");
    std::uint32_t size = 0;
    for (int i = 3; i >= 0; --i) size = (size << 8) | bytes[at + static_cast<std::size_t>(i)];
    at += 4;
    if (size > bytes.size() - at) fail("attribute '" + name + "' runs past the end of the file");
    // As tinyexr reads them: an empty `type` keeps the one before; `tiles` makes the part tiled only
    // when both tile sizes fit an int (else tinyexr fails, and converts the header untiled).
    if (name == "type" && size > 0 && bytes[at] != 0) {
      type.assign(reinterpret_cast<const char*>(bytes.data() + at), size);
      type = type.substr(0, type.find('\0'));
    } else if (name == "tiles" && version_tiled) {
      if (size != 9) fail("attribute 'tiles' has " + std::to_string(size) + " bytes, not 9");
      const auto u32 = [&](std::size_t o) {
        std::uint32_t v = 0;
        for (int i = 3; i >= 0; --i) v = (v << 8) | bytes[o + static_cast<std::size_t>(i)];
        return v;
      };
      const std::uint32_t int_max = 0x7fffffffu;
      if (u32(at) > int_max || u32(at + 4) > int_max) fail("attribute 'tiles' gives a tile size beyond 2^31 - 1");
      tiled = true;
    }
    at += size;
    // The first disagreement is kept (a damaged attribute later still gets its own message).
    if (!type.empty() && type_problem.empty()) {
      if (type != "scanlineimage" && type != "tiledimage")
        type_problem = "the part type '" + type + "' is not supported";
      else if (type == "tiledimage" && !tiled)
        tiled_type_before_tiles = true;
      else if (type == "scanlineimage" && tiled)
        type_problem = "the part type '" + type + "' contradicts its tiles attribute";
    }
  }
  if (!type_problem.empty()) fail(type_problem);
  if (tiled_type_before_tiles)
    fail(tiled ? "the part type 'tiledimage' comes before the tiles attribute"
               : "the part type 'tiledimage' contradicts its tiles attribute");
}

// What tinyexr 1.0.1's decoder assumes of a parsed header and does not check, checked here before
// LoadEXRImageFromMemory (each of these asserted, divided by zero or read outside the file):
//  - chunkCount sizes its scanline offset table (8 zeroed bytes a chunk) before any is read: it must
//    be the block count the size and compression give, as OpenEXR requires.
//  - a tiled header: a level mode of 0..2 (3 asserts), tile sizes 1..TINYEXR_DIMENSION_THRESHOLD
//    (0 divides by zero), every tile of every level decoded at the full tile size within the budget,
//    an offset table with no empty entry (tinyexr would rebuild it by walking the tiles without
//    bounds), and each tile's coordinates those of its place in the table (others made it decode 0
//    columns, which asserts, or place a tile outside the image).
// The layout comes from tinyexr's own functions (compiled into this file) so it is the one it decodes.
void check_exr_layout(const std::string& path, const EXRHeader& header, const std::vector<unsigned char>& bytes,
                      std::size_t max_values) {
  const auto fail = [&](const std::string& why) { throw FormatError("cannot read image '" + path + "': " + why); };
  const long long w = (long long)header.data_window.max_x - header.data_window.min_x + 1;
  const long long h = (long long)header.data_window.max_y - header.data_window.min_y + 1;
  if (w > TINYEXR_DIMENSION_THRESHOLD || h > TINYEXR_DIMENSION_THRESHOLD)
    fail("the data window is " + std::to_string(w) + " x " + std::to_string(h) + "; at most " +
         std::to_string(TINYEXR_DIMENSION_THRESHOLD) + " each way");
  // PIZ: Debian's tinyexr 1.0.1 copies past its buffer in DecompressPiz on damaged data (ASan, fuzz_lut_exr,
  // corpus/lut_exr/piz_decode_reads_past_its_buffer). brdfmix writes ZIP; a PIZ file is refused by name.
  if (header.compression_type == TINYEXR_COMPRESSIONTYPE_PIZ)
    fail("it is PIZ-compressed; brdfmix reads uncompressed, RLE and ZIP EXRs (save it with ZIP)");
  if (!header.tiled) {
    if (header.chunk_count <= 0) return;  // tinyexr counts the blocks itself
    const int lines = header.compression_type == TINYEXR_COMPRESSIONTYPE_ZIP ? 16 : 1;
    const long long blocks = (h + lines - 1) / lines;
    if (header.chunk_count != blocks)
      fail("chunkCount is " + std::to_string(header.chunk_count) + "; this image has " + std::to_string(blocks) +
           " blocks");
    return;
  }
  if (header.tile_level_mode < TINYEXR_TILE_ONE_LEVEL || header.tile_level_mode > TINYEXR_TILE_RIPMAP_LEVELS)
    fail("unknown tile level mode " + std::to_string(header.tile_level_mode));
  if (header.tile_size_x < 1 || header.tile_size_y < 1 || header.tile_size_x > TINYEXR_DIMENSION_THRESHOLD ||
      header.tile_size_y > TINYEXR_DIMENSION_THRESHOLD)
    fail("tiles of " + std::to_string(header.tile_size_x) + " x " + std::to_string(header.tile_size_y) + " pixels");
  std::vector<int> nx, ny;  // tiles across and down, per level
  tinyexr::PrecalculateTileInfo(nx, ny, &header);
  // Every tile of every level, at the full tile size: what tinyexr allocates (and a table entry and
  // an allocation per tile: at most kMaxTiles), counted before its offset table is made.
  double tiles = 0;
  for (std::size_t l = 0; l < nx.size(); ++l)
    for (std::size_t m = 0; m < ny.size(); ++m)
      if (header.tile_level_mode == TINYEXR_TILE_RIPMAP_LEVELS || l == m) tiles += double(nx[l]) * ny[m];
  const double kMaxTiles = double(1 << 20);
  if (tiles > kMaxTiles)
    fail("it has " + std::to_string((long long)tiles) + " tiles; at most " + std::to_string((long long)kMaxTiles));
  const double decoded = tiles * header.tile_size_x * header.tile_size_y * header.num_channels;
  const std::size_t budget = std::max<std::size_t>(max_values, std::size_t(1) << 22);
  if (decoded > double(budget))
    fail("its tiles (" + std::to_string(header.tile_size_x) + " x " + std::to_string(header.tile_size_y) +
         ", every level) decode to " + std::to_string((long long)decoded) + " values; the limit here is " +
         std::to_string(budget));
  tinyexr::OffsetData offsets;
  tinyexr::InitTileOffsets(offsets, &header, nx, ny);
  const std::size_t table_at = 8 + std::size_t(header.header_len);
  if (table_at > bytes.size()) fail("the header is cut short");
  const unsigned char* marker = bytes.data() + table_at;
  ExrError err;
  if (tinyexr::ReadOffsets(offsets, bytes.data(), marker, bytes.size(), &err.msg) != TINYEXR_SUCCESS) fail(err.text());
  const auto i32 = [&](std::size_t o) {
    std::uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | bytes[o + static_cast<std::size_t>(i)];
    return static_cast<std::int32_t>(v);
  };
  for (std::size_t l = 0; l < offsets.offsets.size(); ++l)
    for (std::size_t dy = 0; dy < offsets.offsets[l].size(); ++dy)
      for (std::size_t dx = 0; dx < offsets.offsets[l][dy].size(); ++dx) {
        const tinyexr::tinyexr_uint64 at = offsets.offsets[l][dy][dx];
        if (at == 0) fail("its tile offset table has an empty entry (brdfmix does not rebuild the table)");
        if (bytes.size() - at < 20) fail("a tile starts past the end of the file");
        const std::int32_t tx = i32(std::size_t(at)), ty = i32(std::size_t(at) + 4);
        if (tx != std::int32_t(dx) || ty != std::int32_t(dy))
          fail("tile (" + std::to_string(dx) + ", " + std::to_string(dy) + ") of level " + std::to_string(l) +
               " says it is tile (" + std::to_string(tx) + ", " + std::to_string(ty) + ")");
      }
}

Image read_exr(const std::string& path, const std::vector<unsigned char>& bytes, std::size_t max_values) {
  EXRVersion version;
  if (ParseEXRVersionFromMemory(&version, bytes.data(), bytes.size()) != TINYEXR_SUCCESS)
    throw FormatError("cannot read image '" + path + "': not an OpenEXR file");
  if (version.multipart || version.non_image)
    throw FormatError("cannot read image '" + path +
                      "': multi-part and deep EXR files are not supported (save a single-part scanline or tiled EXR)");
  check_exr_attributes(path, bytes, version.tiled != 0);
  EXRHeader header;
  InitEXRHeader(&header);
  ExrError err;
  // Owned before parsing: a header that fails half-way has allocated already (LeakSanitizer, fuzz_lut_exr).
  std::unique_ptr<EXRHeader, int (*)(EXRHeader*)> header_owner(&header, &FreeEXRHeader);
  if (ParseEXRHeaderFromMemory(&header, &version, bytes.data(), bytes.size(), &err.msg) != TINYEXR_SUCCESS)
    throw FormatError("cannot read image '" + path + "': " + err.text());
  // The size from the header, before tinyexr allocates the pixels.
  check_size(path, (long long)header.data_window.max_x - header.data_window.min_x + 1,
             (long long)header.data_window.max_y - header.data_window.min_y + 1, header.num_channels, max_values);
  // Half and float channels are read as float; tinyexr cannot convert UINT channels (it asserts).
  for (int c = 0; c < header.num_channels; ++c) {
    if (header.pixel_types[c] != TINYEXR_PIXELTYPE_HALF && header.pixel_types[c] != TINYEXR_PIXELTYPE_FLOAT)
      throw FormatError("cannot read image '" + path + "': channel '" + header.channels[c].name +
                        "' is not half or float (brdfmix reads colour data: save it as half or float)");
    header.requested_pixel_types[c] = TINYEXR_PIXELTYPE_FLOAT;
  }
  check_exr_layout(path, header, bytes, max_values);
  EXRImage exr;
  InitEXRImage(&exr);
  // tinyexr 1.0.1 frees a failed decode's channel planes only up to exr.num_channels, which it sets
  // on success alone: set it first, or a damaged file leaks its planes (LeakSanitizer, fuzz_lut_exr).
  exr.num_channels = header.num_channels;
  if (LoadEXRImageFromMemory(&exr, &header, bytes.data(), bytes.size(), &err.msg) != TINYEXR_SUCCESS)
    throw FormatError("cannot decode image '" + path + "': " + err.text());
  std::unique_ptr<EXRImage, int (*)(EXRImage*)> image_owner(&exr, &FreeEXRImage);

  // Output order: R, G, B, A when present, then the other channels in file order.
  const int n = header.num_channels;
  std::vector<int> order;
  for (const char* want : {"R", "G", "B", "A"})
    for (int c = 0; c < n; ++c)
      if (std::strcmp(header.channels[c].name, want) == 0) order.push_back(c);
  for (int c = 0; c < n; ++c)
    if (std::find(order.begin(), order.end(), c) == order.end()) order.push_back(c);

  Image image;
  image.width = exr.width;
  image.height = exr.height;
  image.channels = n;
  image.pixels.assign(std::size_t(exr.width) * exr.height * n, 0.0f);
  auto put = [&](float** planes, int src_w, int src_h, int x0, int y0) {
    for (int y = 0; y < src_h; ++y)
      for (int x = 0; x < src_w; ++x) {
        const int X = x0 + x, Y = y0 + y;
        if (X >= image.width || Y >= image.height) continue;
        float* dst = &image.pixels[(std::size_t(Y) * image.width + X) * n];
        for (int k = 0; k < n; ++k) dst[k] = planes[order[k]][std::size_t(y) * src_w + x];
      }
  };
  if (header.tiled) {
    for (int t = 0; t < exr.num_tiles; ++t) {
      const EXRTile& tile = exr.tiles[t];
      // tinyexr stores each tile at the full tile stride; its width/height are the valid part.
      std::vector<float*> planes(n);
      for (int c = 0; c < n; ++c) planes[c] = reinterpret_cast<float*>(tile.images[c]);
      for (int y = 0; y < tile.height; ++y)
        for (int x = 0; x < tile.width; ++x) {
          const int X = tile.offset_x * header.tile_size_x + x, Y = tile.offset_y * header.tile_size_y + y;
          if (X >= image.width || Y >= image.height) continue;
          float* dst = &image.pixels[(std::size_t(Y) * image.width + X) * n];
          for (int k = 0; k < n; ++k) dst[k] = planes[order[k]][std::size_t(y) * header.tile_size_x + x];
        }
    }
  } else {
    put(reinterpret_cast<float**>(exr.images), exr.width, exr.height, 0, 0);
  }
  return image;
}

Image read_8_or_16_bit(const std::string& path, const std::vector<unsigned char>& bytes, std::size_t max_values) {
  if (bytes.size() > std::size_t(INT32_MAX)) throw FormatError("cannot read image '" + path + "': file too large");
  const int len = int(bytes.size());
  int w = 0, h = 0, n = 0;
  if (stbi_info_from_memory(bytes.data(), len, &w, &h, &n)) check_size(path, w, h, n, max_values);
  Image image;
  if (stbi_is_16_bit_from_memory(bytes.data(), len)) {
    std::unique_ptr<stbi_us, void (*)(void*)> px(stbi_load_16_from_memory(bytes.data(), len, &w, &h, &n, 0),
                                                 &stbi_image_free);
    if (!px) throw FormatError("cannot read image '" + path + "': " + stbi_failure_reason());
    image.pixels.resize(std::size_t(w) * h * n);
    for (std::size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = px.get()[i] / 65535.0f;
  } else {
    std::unique_ptr<stbi_uc, void (*)(void*)> px(stbi_load_from_memory(bytes.data(), len, &w, &h, &n, 0),
                                                 &stbi_image_free);
    if (!px) throw FormatError("cannot read image '" + path + "': " + stbi_failure_reason() + " (read: .exr, .png)");
    image.pixels.resize(std::size_t(w) * h * n);
    for (std::size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = px.get()[i] / 255.0f;
  }
  image.width = w;
  image.height = h;
  image.channels = n;
  return image;
}

void append_to_stream(void* context, void* data, int size) {
  static_cast<std::ostream*>(context)->write(static_cast<const char*>(data), size);
}

void write_png(const std::string& path, const Image& image) {
  if (image.channels > 4)
    throw InvalidArgument("cannot write '" + path + "': " + std::to_string(image.channels) +
                          " channels; PNG holds 1 to 4 (use .exr)");
  std::vector<unsigned char> bytes(image.pixels.size());
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    const float v = image.pixels[i];
    bytes[i] = (v >= 1.0f) ? 255 : (v > 0.0f) ? (unsigned char)(v * 255.0f + 0.5f) : 0;  // NaN -> 0
  }
  write_file_atomically(path, [&](std::ostream& out) {
    const int ok = stbi_write_png_to_func(append_to_stream, &out, image.width, image.height, image.channels,
                                          bytes.data(), image.width * image.channels);
    if (!ok) throw IoError("cannot encode '" + path + "'");
  });
}

// UTF-8 -> code points (invalid bytes become U+FFFD).
std::vector<int> code_points(const std::string& s) {
  std::vector<int> out;
  for (std::size_t i = 0; i < s.size();) {
    const unsigned char c = (unsigned char)s[i];
    int len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    if (len == 0 || i + len > s.size()) {
      out.push_back(0xFFFD);
      ++i;
      continue;
    }
    int cp = len == 1 ? c : c & (0x7F >> len);
    for (int k = 1; k < len; ++k) cp = (cp << 6) | ((unsigned char)s[i + k] & 0x3F);
    out.push_back(cp);
    i += len;
  }
  return out;
}

}  // namespace

void write_image(const std::string& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0 || image.channels <= 0 ||
      image.pixels.size() != std::size_t(image.width) * image.height * image.channels)
    throw InvalidArgument("write_image: pixel buffer does not match " + std::to_string(image.width) + " x " +
                          std::to_string(image.height) + " x " + std::to_string(image.channels));
  const std::string ext = extension_of(path);
  if (ext == ".exr") {
    write_exr(path, image);
  } else if (ext == ".png") {
    write_png(path, image);
  } else {
    throw InvalidArgument("unsupported image extension '" + ext + "' for '" + path + "' (use .exr or .png)");
  }
}

Image read_image(const std::string& path, std::size_t max_values) {
  const std::vector<unsigned char> bytes = file_bytes(path, "image");
  static const unsigned char exr_magic[4] = {0x76, 0x2f, 0x31, 0x01};
  if (bytes.size() >= 4 && std::memcmp(bytes.data(), exr_magic, 4) == 0) return read_exr(path, bytes, max_values);
  if (bytes.size() >= 2 && bytes[0] == 0xFF && bytes[1] == 0xD8)
    throw FormatError("cannot read image '" + path + "': it is a JPEG; brdfmix reads .exr and .png (save it as one)");
  return read_8_or_16_bit(path, bytes, max_values);
}

void draw_text(Image& image, int x, int y, const std::string& text, int font_size, const float rgb[3],
               const std::string& font_path) {
  if (image.channels < 3) throw InvalidArgument("draw_text needs an RGB image");
  if (font_size <= 0) throw InvalidArgument("draw_text: font size must be positive, got " + std::to_string(font_size));
  if (font_path.empty()) throw InvalidArgument("draw_text: no font file given; pass a .ttf path (or set BRDFMIX_FONT)");
  const std::vector<unsigned char> ttf = file_bytes(font_path, "font");
  stbtt_fontinfo font;
  const int offset = ttf.empty() ? -1 : stbtt_GetFontOffsetForIndex(ttf.data(), 0);
  if (offset < 0 || !stbtt_InitFont(&font, ttf.data(), offset))
    throw FormatError("cannot draw text: '" + font_path + "' is not a TrueType font");
  // font_size is the em size in pixels (as FreeType's pixel size, which OpenImageIO used).
  const float scale = stbtt_ScaleForMappingEmToPixels(&font, float(font_size));
  const std::vector<int> cps = code_points(text);
  float pen = float(x);
  std::vector<unsigned char> coverage;
  for (std::size_t i = 0; i < cps.size(); ++i) {
    int advance = 0, lsb = 0;
    stbtt_GetCodepointHMetrics(&font, cps[i], &advance, &lsb);
    const float shift = pen - std::floor(pen);
    int x0, y0, x1, y1;
    stbtt_GetCodepointBitmapBoxSubpixel(&font, cps[i], scale, scale, shift, 0.0f, &x0, &y0, &x1, &y1);
    const int w = x1 - x0, h = y1 - y0;
    if (w > 0 && h > 0) {
      coverage.assign(std::size_t(w) * h, 0);
      stbtt_MakeCodepointBitmapSubpixel(&font, coverage.data(), w, h, w, scale, scale, shift, 0.0f, cps[i]);
      const int ox = int(std::floor(pen)) + x0, oy = y + y0;
      for (int gy = 0; gy < h; ++gy)
        for (int gx = 0; gx < w; ++gx) {
          const int px = ox + gx, py = oy + gy;
          if (px < 0 || py < 0 || px >= image.width || py >= image.height) continue;
          const float a = coverage[std::size_t(gy) * w + gx] / 255.0f;
          if (a <= 0.0f) continue;
          float* dst = &image.pixels[(std::size_t(py) * image.width + px) * image.channels];
          for (int c = 0; c < image.channels; ++c) {
            const float target = c < 3 ? rgb[c] : 1.0f;  // extra channels (alpha) become opaque
            dst[c] = dst[c] * (1.0f - a) + target * a;
          }
        }
    }
    pen += advance * scale;
    if (i + 1 < cps.size()) pen += scale * stbtt_GetCodepointKernAdvance(&font, cps[i], cps[i + 1]);
  }
}

}  // namespace brdfmix
