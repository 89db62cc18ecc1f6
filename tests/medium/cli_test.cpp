// Runs the built `weft` binary: `weft medium FILE.json [--json] [--bands ...]`, its output and
// its exit codes (0 done, 2 bad input with a one-line error naming the field).
#include <array>
#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace {

struct RunResult {
  int code = -1;
  std::string out;  // stdout and stderr
};

RunResult Weft(const std::string& args) {
  const std::string cmd = std::string(WEFT_BIN) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  RunResult r;
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string Example(const std::string& name) { return std::string(WEFT_EXAMPLES_DIR) + "/" + name; }

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

TEST(MediumCli, TablePerBand) {
  const RunResult r = Weft("medium " + Example("red-cotton.json") + " --bands 450,550,650");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("sigma_s_1/um"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("mfp_um"), std::string::npos);
  EXPECT_NE(r.out.find("\n       550 "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wax, minerals, air pores"), std::string::npos) << r.out;
}

TEST(MediumCli, JsonHasEveryBandAndQuantity) {
  const RunResult r = Weft("medium " + Example("direct-hg.json") + " --json --bands 500,600");
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* key : {"\"wavelength_nm\":500", "\"wavelength_nm\":600", "\"sigma_s_per_um\":0.1,",
                          "\"sigma_a_per_um\"", "\"sigma_t_per_um\"", "\"albedo\"", "\"g\":0.8,",
                          "\"mean_free_path_um\"", "\"mie_calls\":0"}) {
    EXPECT_NE(r.out.find(key), std::string::npos) << key << " in " << r.out;
  }
  EXPECT_EQ(r.out.back(), '\n');
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1);  // one line
}

TEST(MediumCli, ThreadsDoNotChangeTheOutput) {
  const std::string args = "medium " + Example("air-bubbles.json") + " --json --bands 400,500,600,700";
  const RunResult one = Weft(args + " --threads 1"), two = Weft(args + " --threads 2");
  ASSERT_EQ(one.code, 0) << one.out;
  EXPECT_EQ(one.out, two.out);
  EXPECT_EQ(Weft(args + " --threads 0").code, 2);
}

TEST(MediumCli, BadInputIsOneLineNamingTheFieldAndExit2) {
  const std::string bad = WriteTemp("bad_radius.json",
      R"({"particles": [{"n": {"values": [1.5]}, "radius_um": -1, "volume_fraction": 0.01}]})");
  RunResult r = Weft("medium " + bad);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.out, "weft medium: medium.particles[0].radius_um: must be > 0, got -1\n");

  r = Weft("medium " + Example("direct-hg.json") + " --bands 450,abc");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.out.rfind("weft medium: --bands:", 0), 0u) << r.out;

  r = Weft("medium " + Example("direct-hg.json") + " --bands 200");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.out.rfind("weft medium: --bands[0]: must be in [300, 1000] nm", 0), 0u) << r.out;

  r = Weft("medium /nonexistent/medium.json");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("cannot read"), std::string::npos);

  r = Weft("medium");
  EXPECT_EQ(r.code, 2);

  const std::string unknown = WriteTemp("unknown.json", R"({"hostIndex": 1.5, "colour": 3})");
  r = Weft("medium " + unknown);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.out, "weft medium: medium.colour: unknown field\n");
}

}  // namespace
