// Read-only whole-file memory mapping (one of the two platform-specific files of the core, with
// regular_file.cpp, whose RegularFile opens the file).
#include "brdfmix/base/mapped_file.h"

#include <cstdint>

#include "brdfmix/base/error.h"
#include "brdfmix/base/regular_file.h"

#if defined(_WIN32)
#define WIN32_LEAN_AND_MEAN
#include <windows.h>
#else
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#endif

namespace brdfmix {

MappedFile::MappedFile(const std::string& path) : path_(path) {
  const RegularFile file(path);  // refuses FIFOs, devices, sockets and folders without blocking
  size_ = file.size();
  if (size_ == 0) return;
#if defined(_WIN32)
  HANDLE mapping =
      CreateFileMappingW(reinterpret_cast<HANDLE>(file.native_handle()), nullptr, PAGE_READONLY, 0, 0, nullptr);
  if (!mapping) throw IoError("cannot map '" + path + "'");
  data_ = static_cast<const unsigned char*>(MapViewOfFile(mapping, FILE_MAP_READ, 0, 0, 0));
  if (!data_) {
    CloseHandle(mapping);
    throw IoError("cannot map '" + path + "'");
  }
  handle_ = mapping;
#else
  const int fd = int(file.native_handle());
  void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
  if (p == MAP_FAILED) throw IoError("cannot map '" + path + "': " + std::strerror(errno));
  data_ = static_cast<const unsigned char*>(p);
#endif
  // `file` closes its handle here; the mapping keeps the file alive.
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
