// `weft mie`: the optics of one homogeneous sphere (issue 2, "Mie theory"). Prints Q_ext, Q_sca,
// Q_abs, Q_back and g, and with --angles the amplitudes S1, S2 and the phase function.
// --m is the index relative to the host (k >= 0 absorbs); the size is either --x or
// --radius-um with --wavelength-nm (vacuum) and --n-host. Angles are in degrees here only.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "client/cli/command.h"
#include "core/base/math.h"
#include "core/mie/mie.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "mie";

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// "field: why" from core -> "--flag: why" for the user.
int CoreError(const Status& s, const std::string& field, const std::string& flag) {
  std::string msg = s.message();
  if (msg.rfind(field + ":", 0) == 0) msg = "--" + flag + msg.substr(field.size());
  return BadInput(kName, msg);
}

// Parses "A:B:STEP" (degrees, 0 <= A <= B <= 180, STEP > 0, B included when reached) or "A".
bool ParseAngles(const std::string& text, std::vector<double>* deg, std::string* why) {
  auto number = [](const std::string& s, double* v) {
    if (s.empty()) return false;
    char* end = nullptr;
    *v = std::strtod(s.c_str(), &end);
    return end != s.c_str() && *end == '\0' && std::isfinite(*v);
  };
  std::vector<std::string> parts;
  size_t start = 0;
  for (size_t i = 0; i <= text.size(); ++i) {
    if (i == text.size() || text[i] == ':') {
      parts.push_back(text.substr(start, i - start));
      start = i + 1;
    }
  }
  double a = 0, b = 0, step = 1;
  if (parts.size() == 1) {
    if (!number(parts[0], &a)) return *why = "'" + text + "' is not an angle or A:B:STEP", false;
    b = a;
  } else if (parts.size() == 3) {
    if (!number(parts[0], &a) || !number(parts[1], &b) || !number(parts[2], &step)) {
      return *why = "'" + text + "' is not A:B:STEP (e.g. 0:180:10)", false;
    }
  } else {
    return *why = "'" + text + "' is not A:B:STEP (e.g. 0:180:10)", false;
  }
  if (!(a >= 0 && b <= 180 && a <= b)) return *why = "need 0 <= A <= B <= 180 degrees, got '" + text + "'", false;
  if (!(step > 0)) return *why = "STEP must be > 0, got '" + text + "'", false;
  const double count = std::floor((b - a) / step * (1 + 1e-12)) + 1;
  if (count > 100000) return *why = "more than 100000 angles in '" + text + "'", false;
  deg->clear();
  for (int i = 0; i < static_cast<int>(count); ++i) deg->push_back(std::min(180.0, a + i * step));
  return true;
}

double CosDeg(double deg) {
  // Exact at the angles where the cosine is exactly representable.
  if (deg == 0) return 1;
  if (deg == 90) return 0;
  if (deg == 180) return -1;
  return std::cos(deg * kPi / 180.0);
}

std::string JsonArray(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + Num(v[i]);
  return s + "]";
}

int RunMieCommand(const Args& args) {
  if (!args.positional.empty()) return BadInput(kName, "unexpected argument '" + args.positional[0] + "'");
  if (!args.Has("m")) return BadInput(kName, "--m: the relative index n+ki is required (e.g. --m 1.55+0.01i)");
  const auto m = mie::ParseComplexIndex(args.Get("m"));
  if (!m.ok()) return CoreError(m.status(), "m", "m");

  double x = 0;
  const bool by_radius = args.Has("radius-um") || args.Has("wavelength-nm") || args.Has("n-host");
  if (args.Has("x") && by_radius) {
    return BadInput(kName, "--x: give either --x or --radius-um with --wavelength-nm (and --n-host), not both");
  }
  if (by_radius) {
    if (!args.Has("radius-um")) return BadInput(kName, "--radius-um: required with --wavelength-nm");
    if (!args.Has("wavelength-nm")) return BadInput(kName, "--wavelength-nm: required with --radius-um");
    const auto r = args.GetDouble("radius-um");
    if (!r) return kExitBadInput;
    const auto lambda = args.GetDouble("wavelength-nm");
    if (!lambda) return kExitBadInput;
    const auto n_host = args.GetDouble("n-host");
    if (!n_host) return kExitBadInput;
    if (!(std::isfinite(*r) && *r > 0)) return BadInput(kName, "--radius-um: must be finite and > 0, got " + args.Get("radius-um"));
    if (!(std::isfinite(*lambda) && *lambda > 0)) {
      return BadInput(kName, "--wavelength-nm: must be finite and > 0, got " + args.Get("wavelength-nm"));
    }
    if (!(std::isfinite(*n_host) && *n_host > 0)) return BadInput(kName, "--n-host: must be finite and > 0, got " + args.Get("n-host"));
    x = kTwoPi * *n_host * *r / (*lambda * 1e-3);
  } else {
    if (!args.Has("x")) return BadInput(kName, "--x: a size parameter (or --radius-um and --wavelength-nm) is required");
    const auto v = args.GetDouble("x");
    if (!v) return kExitBadInput;
    x = *v;
  }
  if (Status s = mie::ValidateMieInput(*m, x); !s.ok()) {
    if (s.message().rfind("x:", 0) != 0) return CoreError(s, "m", "m");
    if (!by_radius) return CoreError(s, "x", "x");
    // The user gave a radius: say which size parameter it made.
    return BadInput(kName, "--radius-um: gives x = 2 pi n_host r / lambda = " + Num(x) + ", which" +
                               s.message().substr(2));
  }

  std::vector<double> deg;
  if (args.Has("angles")) {
    std::string why;
    if (!ParseAngles(args.Get("angles"), &deg, &why)) return BadInput(kName, "--angles: " + why);
  }
  std::vector<double> mus;
  for (double d : deg) mus.push_back(CosDeg(d));
  const auto res = mie::ComputeAngular(*m, x, mus);
  if (!res.ok()) {
    std::fprintf(stderr, "weft %s: %s\n", kName, res.status().ToString().c_str());
    return kExitFailed;
  }
  const mie::MieResult& q = res->result;
  if (args.Has("json")) {
    std::string out = "{\"qext\":" + Num(q.qext) + ",\"qsca\":" + Num(q.qsca) + ",\"qabs\":" + Num(q.qabs) +
                      ",\"qback\":" + Num(q.qback) + ",\"g\":" + Num(q.g);
    if (!deg.empty()) {
      std::vector<double> s1r, s1i, s2r, s2i;
      for (const auto& a : res->amplitudes) {
        s1r.push_back(a.s1.real());
        s1i.push_back(a.s1.imag());
        s2r.push_back(a.s2.real());
        s2i.push_back(a.s2.imag());
      }
      out += ",\"angles_deg\":" + JsonArray(deg) + ",\"s1_re\":" + JsonArray(s1r) + ",\"s1_im\":" + JsonArray(s1i) +
             ",\"s2_re\":" + JsonArray(s2r) + ",\"s2_im\":" + JsonArray(s2i) + ",\"phase\":" + JsonArray(res->phase);
    }
    std::printf("%s}\n", out.c_str());
    return kExitOk;
  }
  std::printf("sphere: m = %.10g%+.10gi (relative to host), x = %.10g, %d terms\n", m->real(), m->imag(), x, q.terms);
  std::printf("  Q_ext  %.12g\n  Q_sca  %.12g\n  Q_abs  %.12g\n  Q_back %.12g\n  g      %.12g\n", q.qext, q.qsca,
              q.qabs, q.qback, q.g);
  std::printf("  albedo %.12g\n", q.qext > 0 ? q.qsca / q.qext : 0.0);
  if (!deg.empty()) {
    std::printf("\n%9s %15s %15s %15s %15s %15s\n", "theta_deg", "Re S1", "Im S1", "Re S2", "Im S2", "p (1/sr)");
    for (size_t i = 0; i < deg.size(); ++i) {
      const auto& a = res->amplitudes[i];
      std::printf("%9.4g %15.8g %15.8g %15.8g %15.8g %15.8g\n", deg[i], a.s1.real(), a.s1.imag(), a.s2.real(),
                  a.s2.imag(), res->phase[i]);
    }
    std::printf("\np is the unpolarised phase function, normalised to 1 over 4 pi sr.\n");
  }
  return kExitOk;
}

Command MakeMieCommand() {
  Command c;
  c.name = kName;
  c.summary = "Mie optics of one sphere: efficiencies, g, amplitudes and phase function";
  c.usage =
      "weft mie --m N+Ki (--x X | --radius-um R --wavelength-nm L [--n-host N]) [--angles A:B:STEP] [--json]";
  c.flags = {
      {"m", true, "particle index relative to the host, n+ki with k >= 0 absorbing (e.g. 1.55+0.01i)", ""},
      {"x", true, "size parameter 2 pi n_host r / lambda, in [1e-8, 2e4]", ""},
      {"radius-um", true, "sphere radius in um (instead of --x)", ""},
      {"wavelength-nm", true, "vacuum wavelength in nm (with --radius-um)", ""},
      {"n-host", true, "real refractive index of the host (with --radius-um)", "1"},
      {"angles", true, "scattering angles in degrees, A:B:STEP within [0, 180] or one angle", ""},
      {"json", false, "print one JSON object (full precision) instead of a table", ""},
  };
  c.run = RunMieCommand;
  return c;
}

WEFT_CLI_COMMAND(MakeMieCommand);

}  // namespace
}  // namespace weft::cli
