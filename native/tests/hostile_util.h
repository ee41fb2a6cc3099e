#pragma once
// Helpers of the hostile-file tests (hostile_files_test.cpp, hostile_database_test.cpp).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "brdfmix/io/merl_io.h"
#include "test_util.h"

namespace brdfmix_test {

/// Expects f() to throw E with every fragment in its message.
template <typename E>
void expect_throw(const std::function<void()>& f, const std::vector<std::string>& fragments) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const E& e) {
    const std::string msg = e.what();
    for (const auto& fr : fragments)
      EXPECT_NE(msg.find(fr), std::string::npos) << "expected '" << fr << "' in: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

inline void make_fifo(const std::string& path) { ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0) << path; }

/// A MERL file whose stored values are all `value` (header correct).
inline void write_constant_merl(const std::string& path, double value) {
  std::vector<char> bytes(brdfmix::kMerlFileBytes);
  const int32_t dims[3] = {brdfmix::merl::kThetaH, brdfmix::merl::kThetaD, brdfmix::merl::kPhiD};
  std::memcpy(bytes.data(), dims, sizeof dims);
  for (std::size_t i = 0; i < brdfmix::merl::kValues; ++i)
    std::memcpy(&bytes[brdfmix::kMerlHeaderBytes + i * 8], &value, 8);
  write_bytes(path, bytes);
}

}  // namespace brdfmix_test
