// libFuzzer target: JSON spec -> proto -> core (thread jobs and media). See fuzz_checks.h for the
// properties; a broken one aborts so libFuzzer keeps the input. Build: docs/stability.md.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "tests/fuzz/fuzz_checks.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const weft::Status st =
      weft::fuzz::CheckSpecInput(std::string_view(reinterpret_cast<const char*>(data), size));
  if (!st.ok()) {
    std::fprintf(stderr, "%s\n", st.ToString().c_str());
    std::abort();
  }
  return 0;
}
