#include "brdfmix/base/atomic_file.h"

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>

#include "brdfmix/base/error.h"

#if defined(_WIN32)
#include <process.h>
#define BRDFMIX_GETPID _getpid
#else
#include <unistd.h>
#define BRDFMIX_GETPID getpid
#endif

namespace fs = std::filesystem;

namespace brdfmix {
namespace {

// Unique in the folder: the process id (other processes), the clock and a counter (this one).
std::string temporary_path_beside(const std::string& path, const std::string& extension) {
  static std::atomic<unsigned long> counter{0};
  const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
  const fs::path p = fs::u8path(path);
  const std::string leaf = "." + p.filename().u8string() + ".tmp-" + std::to_string(long(BRDFMIX_GETPID())) + "-" +
                           std::to_string(stamp) + "-" + std::to_string(counter.fetch_add(1)) + extension;
  return (p.parent_path() / fs::u8path(leaf)).u8string();
}

void remove_quietly(const std::string& tmp) {
  std::error_code ignored;
  fs::remove(fs::u8path(tmp), ignored);
}

void commit_temporary(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  fs::rename(fs::u8path(tmp), fs::u8path(path), ec);
  if (ec) {
    remove_quietly(tmp);
    throw IoError("cannot write '" + path + "': " + ec.message());
  }
}

}  // namespace

void refuse_output_equal_to_input(const std::string& output, const std::vector<std::string>& inputs) {
  std::error_code ec;
  const fs::path out = fs::u8path(output);
  const fs::path out_norm = fs::absolute(out, ec).lexically_normal();
  for (const auto& input : inputs) {
    const fs::path in = fs::u8path(input);
    bool same = fs::absolute(in, ec).lexically_normal() == out_norm;
    std::error_code eq_ec;
    if (!same && fs::exists(out, eq_ec) && fs::exists(in, eq_ec)) same = fs::equivalent(out, in, eq_ec) && !eq_ec;
    if (same)
      throw InvalidArgument("the output '" + output + "' is the input '" + input +
                            "': choose another output path (brdfmix never replaces its own input)");
  }
}

void write_path_atomically(const std::string& path, const std::string& extension,
                           const std::function<void(const std::string& tmp)>& write_to,
                           const std::vector<std::string>& inputs) {
  refuse_output_equal_to_input(path, inputs);
  const std::string tmp = temporary_path_beside(path, extension);
  try {
    write_to(tmp);
  } catch (...) {
    remove_quietly(tmp);
    throw;
  }
  commit_temporary(tmp, path);
}

void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write,
                           const std::vector<std::string>& inputs) {
  write_path_atomically(
      path, "",
      [&](const std::string& tmp) {
        std::ofstream out(fs::u8path(tmp), std::ios::binary | std::ios::trunc);
        if (!out) throw IoError("cannot write '" + path + "': cannot create a file in its folder");
        write(out);
        out.flush();
        if (!out) throw IoError("cannot write '" + path + "': write failed (disk full?)");
      },
      inputs);
}

}  // namespace brdfmix
