// End-to-end test of `weft mie`: runs the built binary (path from the build, WEFT_BINARY) and
// checks its JSON against the library, the table output, and the one-line errors with exit 2.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/base/math.h"
#include "core/mie/mie.h"

namespace weft::mie {
namespace {

struct CliRun {
  int code = -1;
  std::string out;  // stdout and stderr together
};

CliRun Weft(const std::string& args) {
  CliRun r;
  const std::string cmd = std::string(WEFT_BINARY) + " mie " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// The number after "key": in a flat JSON object.
double JsonNumber(const std::string& json, const std::string& key) {
  const size_t at = json.find("\"" + key + "\":");
  if (at == std::string::npos) return NAN;
  return std::strtod(json.c_str() + at + key.size() + 3, nullptr);
}

// The array after "key": as doubles.
std::vector<double> JsonArray(const std::string& json, const std::string& key) {
  std::vector<double> v;
  size_t at = json.find("\"" + key + "\":[");
  if (at == std::string::npos) return v;
  const char* p = json.c_str() + at + key.size() + 4;
  while (*p && *p != ']') {
    char* end = nullptr;
    v.push_back(std::strtod(p, &end));
    if (end == p) break;
    p = end;
    if (*p == ',') ++p;
  }
  return v;
}

TEST(MieCli, JsonMatchesLibraryToFullPrecision) {
  const CliRun r = Weft("--m 1.55+0.01i --x 5.2128 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out.front(), '{');
  EXPECT_EQ(r.out.substr(r.out.size() - 2), "}\n");
  auto q = Compute({1.55, 0.01}, 5.2128);
  ASSERT_TRUE(q.ok());
  // %.17g round-trips doubles exactly.
  EXPECT_EQ(JsonNumber(r.out, "qext"), q->qext) << r.out;
  EXPECT_EQ(JsonNumber(r.out, "qsca"), q->qsca);
  EXPECT_EQ(JsonNumber(r.out, "qabs"), q->qabs);
  EXPECT_EQ(JsonNumber(r.out, "qback"), q->qback);
  EXPECT_EQ(JsonNumber(r.out, "g"), q->g);
  EXPECT_EQ(r.out.find("angles_deg"), std::string::npos);
}

TEST(MieCli, AnglesAddAmplitudesAndPhase) {
  const CliRun r = Weft("--m 1.55+0.01i --x 5.2128 --json --angles 0:180:10");
  ASSERT_EQ(r.code, 0) << r.out;
  const std::vector<double> deg = JsonArray(r.out, "angles_deg");
  ASSERT_EQ(deg.size(), 19u) << r.out;
  EXPECT_EQ(deg.front(), 0);
  EXPECT_EQ(deg.back(), 180);
  std::vector<double> mus;
  for (double d : deg) mus.push_back(d == 90 ? 0.0 : std::cos(d * kPi / 180));
  auto a = ComputeAngular({1.55, 0.01}, 5.2128, mus);
  ASSERT_TRUE(a.ok());
  const auto s1r = JsonArray(r.out, "s1_re"), s1i = JsonArray(r.out, "s1_im");
  const auto s2r = JsonArray(r.out, "s2_re"), s2i = JsonArray(r.out, "s2_im");
  const auto phase = JsonArray(r.out, "phase");
  ASSERT_EQ(s1r.size(), 19u);
  ASSERT_EQ(s1i.size(), 19u);
  ASSERT_EQ(s2r.size(), 19u);
  ASSERT_EQ(s2i.size(), 19u);
  ASSERT_EQ(phase.size(), 19u);
  for (size_t i = 0; i < deg.size(); ++i) {
    // The CLI computes mu from degrees itself: allow the last-bit difference of cos.
    const double scale = std::abs(a->amplitudes[i].s1) + std::abs(a->amplitudes[i].s2);
    EXPECT_NEAR(s1r[i], a->amplitudes[i].s1.real(), 1e-13 * scale) << deg[i];
    EXPECT_NEAR(s1i[i], a->amplitudes[i].s1.imag(), 1e-13 * scale) << deg[i];
    EXPECT_NEAR(s2r[i], a->amplitudes[i].s2.real(), 1e-13 * scale) << deg[i];
    EXPECT_NEAR(s2i[i], a->amplitudes[i].s2.imag(), 1e-13 * scale) << deg[i];
    EXPECT_NEAR(phase[i], a->phase[i], 1e-12 * a->phase[i]) << deg[i];
  }
}

TEST(MieCli, RadiusWavelengthHostGiveTheSizeParameter) {
  const CliRun r = Weft("--m 1.2 --radius-um 0.5 --wavelength-nm 550 --n-host 1.557 --json");
  ASSERT_EQ(r.code, 0) << r.out;
  auto q = Compute({1.2, 0}, kTwoPi * 1.557 * 0.5 / 0.55);
  ASSERT_TRUE(q.ok());
  EXPECT_NEAR(JsonNumber(r.out, "qsca"), q->qsca, 1e-14 * q->qsca) << r.out;
  EXPECT_EQ(JsonNumber(r.out, "qabs"), 0.0);
}

TEST(MieCli, TableIsReadable) {
  const CliRun r = Weft("--m 1.55 --x 5.2128 --angles 0:180:45");
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* s : {"Q_ext", "Q_sca", "Q_abs", "Q_back", "theta_deg", "Re S1", "Im S2"}) {
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  }
}

TEST(MieCli, BadInputIsOneLineAndExitTwo) {
  struct Bad {
    const char* args;
    const char* prefix;
  } bad[] = {
      {"--m 1.5 --x 0", "weft mie: --x:"},
      {"--m 1.5 --x -1", "weft mie: --x:"},
      {"--m 1.5 --x nan", "weft mie: --x:"},
      {"--m 1.5 --x inf", "weft mie: --x:"},
      {"--m 1.5 --x 3e4", "weft mie: --x:"},
      {"--m 1.5 --x abc", "weft mie: --x:"},
      {"--m 1.5-0.1i --x 1", "weft mie: --m:"},
      {"--m 1.5+0.1 --x 1", "weft mie: --m:"},
      {"--m nan --x 1", "weft mie: --m:"},
      {"--m 1.5+ki --x 1", "weft mie: --m:"},
      {"--m 1.5 --x 1 --angles 0:190:10", "weft mie: --angles:"},
      {"--m 1.5 --x 1 --angles 0:180:0", "weft mie: --angles:"},
      {"--m 1.5 --x 1 --angles 0:180", "weft mie: --angles:"},
      {"--m 1.5 --x 1 --angles a:b:c", "weft mie: --angles:"},
      {"--m 1.5 --x 1 --angles 90:10:10", "weft mie: --angles:"},
      {"--m 1.5 --radius-um -1 --wavelength-nm 500", "weft mie: --radius-um:"},
      {"--m 1.5 --radius-um 1", "weft mie: --wavelength-nm:"},
      {"--m 1.5 --radius-um 1 --wavelength-nm 0", "weft mie: --wavelength-nm:"},
      {"--m 1.5 --radius-um 1 --wavelength-nm 500 --n-host -1", "weft mie: --n-host:"},
      {"--m 1.5 --radius-um 1e4 --wavelength-nm 500", "weft mie: --radius-um:"},
      {"--m 1.5 --x 1 --radius-um 1 --wavelength-nm 500", "weft mie: --x:"},
      {"--x 1", "weft mie: --m:"},
      {"--m 1.5", "weft mie: --x:"},
  };
  for (const Bad& b : bad) {
    const CliRun r = Weft(b.args);
    EXPECT_EQ(r.code, 2) << b.args << "\n" << r.out;
    EXPECT_EQ(r.out.rfind(b.prefix, 0), 0u) << b.args << "\n" << r.out;
    EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << "not one line: " << b.args << "\n" << r.out;
  }
}

}  // namespace
}  // namespace weft::mie
