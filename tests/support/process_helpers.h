// Helpers for tests that start processes: a temporary directory removed at scope exit, and
// waiting by polling with a deadline (never sleeping for synchronisation).
#pragma once

#include <stdlib.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <system_error>
#include <thread>

#include <gtest/gtest.h>

namespace weft::testing {

// A fresh directory under $TMPDIR (or /tmp), named <prefix>XXXXXX; removed with its contents.
class TempDir {
 public:
  explicit TempDir(const std::string& prefix = "weft_test_") {
    const char* base = std::getenv("TMPDIR");
    std::string t = std::string(base ? base : "/tmp") + "/" + prefix + "XXXXXX";
    EXPECT_NE(mkdtemp(t.data()), nullptr);
    path_ = t;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Polls `cond` every 20 ms until it is true or `timeout` passes. Returns cond's last value.
inline bool PollUntil(const std::function<bool()>& cond, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (cond()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return cond();
}

}  // namespace weft::testing
