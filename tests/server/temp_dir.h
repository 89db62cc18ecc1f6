// A fresh directory under $TMPDIR (or /tmp) for one test, removed with its contents afterwards
// (the shared tests/support/process_helpers.h TempDir, plus Sub()).
#pragma once

#include <filesystem>
#include <string>

#include "tests/support/process_helpers.h"

namespace weft::server::testing {

class TempDir : public weft::testing::TempDir {
 public:
  TempDir() : weft::testing::TempDir("weft_server_test_") {}
  std::string Sub(const std::string& name) const { return (std::filesystem::path(path()) / name).string(); }
};

}  // namespace weft::server::testing
