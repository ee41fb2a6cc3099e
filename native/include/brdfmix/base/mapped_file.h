#pragma once
// Read-only memory mapping of a whole file: the one portable interface over mmap (POSIX) and
// CreateFileMapping (Windows). Move-only RAII.
#include <cstddef>
#include <string>

namespace brdfmix {

class MappedFile {
 public:
  /// Maps `path` read-only; throws IoError naming the file when it cannot.
  explicit MappedFile(const std::string& path);
  ~MappedFile();
  MappedFile(MappedFile&& other) noexcept;
  MappedFile& operator=(MappedFile&& other) noexcept;
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  const unsigned char* data() const { return data_; }
  std::size_t size() const { return size_; }
  const std::string& path() const { return path_; }

 private:
  void release() noexcept;
  std::string path_;
  const unsigned char* data_ = nullptr;
  std::size_t size_ = 0;
  void* handle_ = nullptr;  // Windows mapping handle; unused on POSIX
};

}  // namespace brdfmix
