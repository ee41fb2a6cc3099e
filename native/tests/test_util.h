#pragma once
// Helpers shared by the C++ tests: temporary folders and synthetic tables.
#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "brdfmix/brdf/tabular_brdf.h"

namespace brdfmix_test {

/// A fresh folder under the system temp dir, removed with the object.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "brdfmix") {
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    path_ = std::filesystem::temp_directory_path() / (tag + "-" + std::to_string(stamp));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / std::filesystem::u8path(name)).u8string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// A table of random positive values with every 97th sample invalid.
/// The unit half vector h of the directions wi and wo (written out here, apart from the code under
/// test); returns wo.h (= wi.h).
inline double half_vector(const double wi[3], const double wo[3], double h[3]) {
  for (int k = 0; k < 3; ++k) h[k] = wi[k] + wo[k];
  const double len = std::sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
  for (int k = 0; k < 3; ++k) h[k] /= len;
  return wo[0] * h[0] + wo[1] * h[1] + wo[2] * h[2];
}

inline brdfmix::TabularBrdf random_table(unsigned seed) {
  brdfmix::TabularBrdf t;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 3.0f);
  for (auto& v : t.values) v = u(rng);
  for (std::size_t s = 0; s < brdfmix::merl::kSamples; s += 97) {
    t.valid[s] = 0;
    for (int c = 0; c < 3; ++c) t.at(c, s) = 0.0f;
  }
  return t;
}

/// #n by #d points with independent standard normal coordinates (the same for a given seed).
inline Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> random_points(int n, int d,
                                                                                            std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> P(n, d);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) P(i, j) = g(rng);
  return P;
}

inline std::vector<char> file_bytes(const std::string& path) {
  std::ifstream in(std::filesystem::u8path(path), std::ios::binary);
  return std::vector<char>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline void write_bytes(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream out(std::filesystem::u8path(path), std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

}  // namespace brdfmix_test
