// Replays every committed fuzz corpus file (tests/fuzz/corpus/{spec,mie}/) through the same
// property checks as the libFuzzer targets, so the normal suite (gcc, no libFuzzer) keeps every
// seed and every input the fuzzers found from regressing.
#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/fuzz/fuzz_checks.h"

namespace weft::fuzz {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> Files(const std::string& sub) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(fs::path(WEFT_FUZZ_CORPUS_DIR) / sub))
    if (e.is_regular_file()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(FuzzCorpus, SpecSeedsAndFindingsHoldTheProperties) {
  const auto files = Files("spec");
  ASSERT_GE(files.size(), 8u);
  for (const auto& f : files) {
    const Status st = CheckSpecInput(Read(f));
    EXPECT_TRUE(st.ok()) << f.filename() << ": " << st.ToString();
  }
}

TEST(FuzzCorpus, MieSeedsAndFindingsHoldTheProperties) {
  const auto files = Files("mie");
  ASSERT_GE(files.size(), 8u);
  for (const auto& f : files) {
    const Status st = CheckMieInput(Read(f));
    EXPECT_TRUE(st.ok()) << f.filename() << ": " << st.ToString();
  }
}

// The checks themselves must be able to fail (otherwise the fuzzers prove nothing).
TEST(FuzzCorpus, RejectionCheckCatchesBadMessages) {
  EXPECT_TRUE(CheckRejection(InvalidArgument("thread.radius_um", "must be > 0"), "t").ok());
  EXPECT_FALSE(CheckRejection(InvalidArgument("thread.radius_um", "two\nlines"), "t").ok());
  EXPECT_FALSE(CheckRejection(Status(StatusCode::kInvalidArgument, "no field named"), "t").ok());
  EXPECT_FALSE(CheckRejection(Status(StatusCode::kInvalidArgument, ": why"), "t").ok());
  EXPECT_FALSE(CheckRejection(Status(StatusCode::kInvalidArgument, " x: why"), "t").ok());
  // A user's JSON key with spaces is echoed verbatim in the path (found by fuzz_spec).
  EXPECT_TRUE(CheckRejection(InvalidArgument("medium.dir   ect", "unknown field"), "t").ok());
  EXPECT_FALSE(CheckRejection(Internal("boom"), "t").ok());
}

TEST(FuzzCorpus, MieOutputCheckCatchesBrokenBounds) {
  const std::complex<double> m(1.5, 0.01);
  const std::vector<double> mus = {0.0, 1.0};
  auto r = mie::ComputeAngular(m, 3.0, mus);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(CheckMieOutput(m, 3.0, mus, *r).ok());
  auto bad = *r;
  bad.result.qsca = bad.result.qext * 1.01;
  EXPECT_FALSE(CheckMieOutput(m, 3.0, mus, bad).ok());
  bad = *r;
  bad.result.g = 1.0 + 1e-9;
  EXPECT_FALSE(CheckMieOutput(m, 3.0, mus, bad).ok());
  bad = *r;
  bad.phase[0] = -1e-30;
  EXPECT_FALSE(CheckMieOutput(m, 3.0, mus, bad).ok());
  bad = *r;
  bad.amplitudes[1].s1 *= 1.001;  // breaks the optical theorem
  EXPECT_FALSE(CheckMieOutput(m, 3.0, mus, bad).ok());
  bad = *r;
  bad.result.qabs = std::nan("");
  EXPECT_FALSE(CheckMieOutput(m, 3.0, mus, bad).ok());
}

TEST(FuzzCorpus, TopLevelChecksAcceptCleanRejections) {
  EXPECT_TRUE(CheckMieInput("garbage").ok());     // fewer than 3 numbers: nothing to check
  EXPECT_TRUE(CheckMieInput("1.5 nan 3").ok());   // rejected cleanly, naming m
  EXPECT_TRUE(CheckMieInput("1.5 0 -1").ok());    // rejected cleanly, naming x
  EXPECT_TRUE(CheckSpecInput("{\"thread\": {\"radius_um\": -1}}").ok());
  EXPECT_TRUE(CheckSpecInput("not json").ok());
}

}  // namespace
}  // namespace weft::fuzz
