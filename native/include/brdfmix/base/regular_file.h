#pragma once
// Opening files a user names: only regular files, and only the file named. The one portable check
// behind every reader (MERL .binary, NBRDF .h5 + .json, LUT sidecar + image, database folders).
// A FIFO, device, socket or folder is refused before a single byte is read, and the check can never
// block: on POSIX the file is opened with O_NONBLOCK and fstat'ed (a FIFO without a writer does not
// hang the open), on Windows CreateFileW + GetFileType (pipes and character devices refused).
#include <cstddef>
#include <cstdint>
#include <string>

namespace brdfmix {

/// A read-only handle on a regular file (move-only RAII). Throws IoError naming the file when it
/// cannot be opened or is not a regular file ("'x' is a FIFO, not a regular file").
class RegularFile {
 public:
  explicit RegularFile(const std::string& path);
  ~RegularFile();
  RegularFile(RegularFile&& other) noexcept;
  RegularFile& operator=(RegularFile&& other) noexcept;
  RegularFile(const RegularFile&) = delete;
  RegularFile& operator=(const RegularFile&) = delete;

  const std::string& path() const { return path_; }
  std::size_t size() const { return size_; }
  /// The first min(n, size()) bytes (from the start, whatever was read before).
  std::string read_prefix(std::size_t n) const;
  /// The whole file; throws FormatError when it is larger than max_bytes (nothing is allocated then).
  std::string read_all(std::size_t max_bytes) const;
  /// The POSIX file descriptor or the Windows HANDLE (for MappedFile); valid while this lives.
  std::intptr_t native_handle() const { return handle_; }

 private:
  void release() noexcept;
  std::string path_;
  std::size_t size_ = 0;
  std::intptr_t handle_ = -1;
};

/// Throws IoError unless `path` names a regular file (following symlinks). For readers that must
/// hand a path to a library (OpenImageIO); the check opens the file without blocking.
void require_regular_file(const std::string& path);

/// The whole content of a regular file of at most max_bytes (FormatError beyond, IoError if it
/// cannot be opened or is not a regular file).
std::string read_regular_file(const std::string& path, std::size_t max_bytes);

}  // namespace brdfmix
