#include "brdfmix/base/atomic_file.h"

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>

#include "brdfmix/base/error.h"

namespace fs = std::filesystem;

namespace brdfmix {

std::string temporary_path_beside(const std::string& path) {
  static std::atomic<unsigned long> counter{0};
  const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
  const fs::path p = fs::u8path(path);
  const std::string leaf = "." + p.filename().u8string() + ".tmp-" + std::to_string(stamp) + "-" +
                           std::to_string(counter.fetch_add(1));
  return (p.parent_path() / fs::u8path(leaf)).u8string();
}

void commit_temporary(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  fs::rename(fs::u8path(tmp), fs::u8path(path), ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(fs::u8path(tmp), ignored);
    throw IoError("cannot write '" + path + "': " + ec.message());
  }
}

void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  const std::string tmp = temporary_path_beside(path);
  {
    std::ofstream out(fs::u8path(tmp), std::ios::binary | std::ios::trunc);
    if (!out) throw IoError("cannot write '" + path + "': cannot create a file in its folder");
    try {
      write(out);
      out.flush();
      if (!out) throw IoError("cannot write '" + path + "': write failed (disk full?)");
    } catch (...) {
      out.close();
      std::error_code ignored;
      fs::remove(fs::u8path(tmp), ignored);
      throw;
    }
  }
  commit_temporary(tmp, path);
}

}  // namespace brdfmix
