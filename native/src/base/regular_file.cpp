// Regular-file checks (regular_file.h): one of the two platform-specific files of the core, with
// mapped_file.cpp.
#include "brdfmix/base/regular_file.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>

#include "brdfmix/base/error.h"

#if defined(_WIN32)
#define WIN32_LEAN_AND_MEAN
#include <windows.h>
#else
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#endif

namespace brdfmix {
namespace {

#if !defined(_WIN32)
const char* kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  return "not a regular file";
}
inline int fd_of(std::intptr_t h) { return int(h); }
#endif

[[noreturn]] void not_regular(const std::string& path, const std::string& kind) {
  throw IoError("'" + path + "' is " + kind + ", not a regular file; brdfmix reads only regular files");
}

}  // namespace

RegularFile::RegularFile(const std::string& path) : path_(path) {
#if defined(_WIN32)
  const std::wstring wide = std::filesystem::u8path(path).wstring();
  const DWORD attrs = GetFileAttributesW(wide.c_str());
  if (attrs != INVALID_FILE_ATTRIBUTES && (attrs & FILE_ATTRIBUTE_DIRECTORY)) not_regular(path, "a folder");
  HANDLE file =
      CreateFileW(wide.c_str(), GENERIC_READ, FILE_SHARE_READ, nullptr, OPEN_EXISTING, FILE_ATTRIBUTE_NORMAL, nullptr);
  if (file == INVALID_HANDLE_VALUE) throw IoError("cannot open '" + path + "'");
  const DWORD type = GetFileType(file);
  if (type != FILE_TYPE_DISK) {
    CloseHandle(file);
    not_regular(path, type == FILE_TYPE_PIPE   ? "a pipe"
                      : type == FILE_TYPE_CHAR ? "a character device"
                                               : "not a disk file");
  }
  LARGE_INTEGER size;
  if (!GetFileSizeEx(file, &size)) {
    CloseHandle(file);
    throw IoError("cannot read the size of '" + path + "'");
  }
  size_ = std::size_t(size.QuadPart);
  handle_ = reinterpret_cast<std::intptr_t>(file);
#else
  // O_NONBLOCK: opening a FIFO with no writer returns at once instead of waiting for one.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) throw IoError("cannot open '" + path + "': " + std::strerror(errno));
  struct stat st{};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    throw IoError("cannot read the size of '" + path + "': " + std::strerror(err));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    not_regular(path, kind_of(st.st_mode));
  }
  // Back to blocking reads (no effect on regular files, but reads then behave as usual).
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  size_ = std::size_t(st.st_size);
  handle_ = fd;
#endif
}

void RegularFile::release() noexcept {
  if (handle_ == -1) return;
#if defined(_WIN32)
  CloseHandle(reinterpret_cast<HANDLE>(handle_));
#else
  ::close(fd_of(handle_));
#endif
  handle_ = -1;
}

RegularFile::~RegularFile() { release(); }

RegularFile::RegularFile(RegularFile&& other) noexcept
    : path_(std::move(other.path_)), size_(other.size_), handle_(other.handle_) {
  other.handle_ = -1;
  other.size_ = 0;
}

RegularFile& RegularFile::operator=(RegularFile&& other) noexcept {
  if (this != &other) {
    release();
    path_ = std::move(other.path_);
    size_ = other.size_;
    handle_ = other.handle_;
    other.handle_ = -1;
    other.size_ = 0;
  }
  return *this;
}

std::string RegularFile::read_all(std::size_t max_bytes) const {
  if (size_ > max_bytes)
    throw FormatError("'" + path_ + "' has " + std::to_string(size_) + " bytes; the limit for this kind of file is " +
                      std::to_string(max_bytes));
  return read_prefix(size_);
}

std::string RegularFile::read_prefix(std::size_t n) const {
  const std::size_t want = std::min(n, size_);
#if defined(_WIN32)
  LARGE_INTEGER zero{};
  if (!SetFilePointerEx(reinterpret_cast<HANDLE>(handle_), zero, nullptr, FILE_BEGIN))
    throw IoError("cannot read '" + path_ + "'");
#else
  if (::lseek(fd_of(handle_), 0, SEEK_SET) < 0) throw IoError("cannot read '" + path_ + "': " + std::strerror(errno));
#endif
  std::string out(want, '\0');
  std::size_t done = 0;
  while (done < want) {
#if defined(_WIN32)
    DWORD got = 0;
    const DWORD chunk = DWORD(std::min<std::size_t>(want - done, 1u << 30));
    if (!ReadFile(reinterpret_cast<HANDLE>(handle_), &out[done], chunk, &got, nullptr))
      throw IoError("cannot read '" + path_ + "'");
    const std::size_t got_bytes = got;
#else
    const ssize_t got = ::read(fd_of(handle_), &out[done], want - done);
    if (got < 0) {
      if (errno == EINTR) continue;
      throw IoError("cannot read '" + path_ + "': " + std::strerror(errno));
    }
    const std::size_t got_bytes = std::size_t(got);
#endif
    if (got_bytes == 0) break;  // the file shrank while we read it
    done += got_bytes;
  }
  out.resize(done);
  return out;
}

void require_regular_file(const std::string& path) { RegularFile file(path); }

std::string read_regular_file(const std::string& path, std::size_t max_bytes) {
  return RegularFile(path).read_all(max_bytes);
}

}  // namespace brdfmix
