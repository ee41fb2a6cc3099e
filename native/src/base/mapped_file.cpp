// The only platform-specific file of the core: read-only whole-file memory mapping.
#include "brdfmix/base/mapped_file.h"

#include <filesystem>

#include "brdfmix/base/error.h"

#if defined(_WIN32)
#define WIN32_LEAN_AND_MEAN
#include <windows.h>
#else
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#endif

namespace brdfmix {

MappedFile::MappedFile(const std::string& path) : path_(path) {
#if defined(_WIN32)
  const std::wstring wide = std::filesystem::u8path(path).wstring();
  HANDLE file = CreateFileW(wide.c_str(), GENERIC_READ, FILE_SHARE_READ, nullptr, OPEN_EXISTING,
                            FILE_ATTRIBUTE_NORMAL, nullptr);
  if (file == INVALID_HANDLE_VALUE) throw IoError("cannot open '" + path + "'");
  LARGE_INTEGER size;
  if (!GetFileSizeEx(file, &size)) {
    CloseHandle(file);
    throw IoError("cannot read the size of '" + path + "'");
  }
  size_ = std::size_t(size.QuadPart);
  if (size_ > 0) {
    HANDLE mapping = CreateFileMappingW(file, nullptr, PAGE_READONLY, 0, 0, nullptr);
    CloseHandle(file);
    if (!mapping) throw IoError("cannot map '" + path + "'");
    data_ = static_cast<const unsigned char*>(MapViewOfFile(mapping, FILE_MAP_READ, 0, 0, 0));
    if (!data_) {
      CloseHandle(mapping);
      throw IoError("cannot map '" + path + "'");
    }
    handle_ = mapping;
  } else {
    CloseHandle(file);
  }
#else
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) throw IoError("cannot open '" + path + "': " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    throw IoError("cannot read the size of '" + path + "': " + std::strerror(err));
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    throw IoError("'" + path + "' is a folder, not a file");
  }
  size_ = std::size_t(st.st_size);
  if (size_ > 0) {
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (p == MAP_FAILED) {
      const int err = errno;
      ::close(fd);
      throw IoError("cannot map '" + path + "': " + std::strerror(err));
    }
    data_ = static_cast<const unsigned char*>(p);
  }
  ::close(fd);  // the mapping keeps the file alive
#endif
}

void MappedFile::release() noexcept {
  if (!data_) return;
#if defined(_WIN32)
  UnmapViewOfFile(data_);
  if (handle_) CloseHandle(static_cast<HANDLE>(handle_));
#else
  ::munmap(const_cast<unsigned char*>(data_), size_);
#endif
  data_ = nullptr;
  handle_ = nullptr;
  size_ = 0;
}

MappedFile::~MappedFile() { release(); }

MappedFile::MappedFile(MappedFile&& other) noexcept
    : path_(std::move(other.path_)), data_(other.data_), size_(other.size_), handle_(other.handle_) {
  other.data_ = nullptr;
  other.handle_ = nullptr;
  other.size_ = 0;
}

MappedFile& MappedFile::operator=(MappedFile&& other) noexcept {
  if (this != &other) {
    release();
    path_ = std::move(other.path_);
    data_ = other.data_;
    size_ = other.size_;
    handle_ = other.handle_;
    other.data_ = nullptr;
    other.handle_ = nullptr;
    other.size_ = 0;
  }
  return *this;
}

}  // namespace brdfmix
