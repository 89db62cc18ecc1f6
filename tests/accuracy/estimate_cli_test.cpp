// `weft estimate` as a user or a script sees it (no server): sane JSON for the example at a tiny
// pilot budget, and exit code 2 with a message naming the flag for bad input. WEFT_PATH is the
// weft binary, WEFT_SOURCE_DIR the repository (for examples/).
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace weft {
namespace {

struct Result {
  int exit_code = -1;
  std::string out, err;
};

Result RunWeft(const std::string& args) {
  const auto dir = std::filesystem::temp_directory_path() / ("weft_estimate_test_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string out = (dir / "out").string(), err = (dir / "err").string();
  const std::string cmd = std::string("cd '") + WEFT_SOURCE_DIR + "' && '" + WEFT_PATH + "' estimate " + args +
                          " > '" + out + "' 2> '" + err + "'";
  const int st = std::system(cmd.c_str());
  Result r;
  r.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  r.out = slurp(out);
  r.err = slurp(err);
  std::filesystem::remove_all(dir);
  return r;
}

// The number after "key": in a flat JSON text (NaN if missing).
double JsonNumber(const std::string& json, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\"" + key + "\": (-?[0-9.eE+-]+)"))) return NAN;
  return std::stod(m[1]);
}

TEST(EstimateCli, PrintsSaneJsonForTheExample) {
  const Result r = RunWeft(
      "examples/cotton-thread.json --target 2% --json --threads 2 --pilot-seconds 0.1 --pilot-photons 16384");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const double target = JsonNumber(r.out, "target_error"), photons = JsonNumber(r.out, "photons");
  const double seconds = JsonNumber(r.out, "seconds"), c = JsonNumber(r.out, "error_constant");
  EXPECT_DOUBLE_EQ(target, 0.02) << r.out;
  EXPECT_EQ(JsonNumber(r.out, "workers"), 2) << r.out;
  ASSERT_TRUE(c > 0 && std::isfinite(c)) << r.out;
  // photons = ceil((C / target)^2).
  EXPECT_NEAR(photons, std::ceil(c * c / (target * target)), 1.0) << r.out;
  EXPECT_TRUE(seconds > 0 && std::isfinite(seconds)) << r.out;
  EXPECT_GT(JsonNumber(r.out, "seconds_per_photon"), 0) << r.out;
  EXPECT_GE(JsonNumber(r.out, "prepare_s"), 0) << r.out;
  EXPECT_NE(r.out.find("\"where\": \"local\""), std::string::npos) << r.out;
  // The pilot stops at its photon cap (4 rounds of 4096) and its error is far above 2 %.
  const std::string pilot = r.out.substr(r.out.find("\"pilot\""));
  EXPECT_EQ(JsonNumber(pilot, "photons"), 16384) << r.out;
  const double pilot_error = JsonNumber(pilot, "error");
  EXPECT_GT(pilot_error, 0.02) << r.out;
  EXPECT_GT(photons, 16384) << r.out;
  // C reproduces the pilot's last error to within the fit's averaging over its later rounds.
  EXPECT_NEAR(c / std::sqrt(16384.0), pilot_error, 0.1 * pilot_error) << r.out;
}

TEST(EstimateCli, BadTargetsExitTwoWithAClearMessage) {
  for (const char* t : {"0", "0%", "1.5", "150%", "-1%", "abc", "2%%", "%"}) {
    const Result r = RunWeft(std::string("examples/cotton-thread.json --target '") + t + "'");
    EXPECT_EQ(r.exit_code, 2) << t << ": " << r.err;
    EXPECT_NE(r.err.find("weft estimate: --target"), std::string::npos) << t << ": " << r.err;
  }
  const Result big = RunWeft("examples/cotton-thread.json --target 2");
  EXPECT_EQ(big.exit_code, 2);
  EXPECT_NE(big.err.find("did you mean 2%?"), std::string::npos) << big.err;
  const Result none = RunWeft("examples/cotton-thread.json");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("--target: required"), std::string::npos) << none.err;
}

TEST(EstimateCli, BadSpecsAndFlagsExitTwo) {
  const Result missing = RunWeft("no-such-file.json --target 2%");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("cannot read"), std::string::npos) << missing.err;
  const Result fabric = RunWeft("examples/fabric-red-cotton.json --target 2%");
  EXPECT_EQ(fabric.exit_code, 2);
  EXPECT_NE(fabric.err.find("thread jobs only"), std::string::npos) << fabric.err;
  const Result pilot = RunWeft("examples/cotton-thread.json --target 2% --pilot-seconds 0");
  EXPECT_EQ(pilot.exit_code, 2);
  EXPECT_NE(pilot.err.find("--pilot-seconds"), std::string::npos) << pilot.err;
  const Result threads = RunWeft("examples/cotton-thread.json --target 2% --threads 0");
  EXPECT_EQ(threads.exit_code, 2);
  EXPECT_NE(threads.err.find("--threads"), std::string::npos) << threads.err;
}

}  // namespace
}  // namespace weft
