// `weft medium FILE.json`: what a job will simulate (issue 2, "Media, phase functions and
// sampling"). Reads a medium (proto/weft/v1/medium.proto, Protobuf JSON mapping; the file may be
// a Medium or a job spec with a "medium" member), computes the per-band optics and prints sigma_s,
// sigma_a, sigma_t (1/um), albedo, g and the mean free path (um) per band.
// Bands: --bands 450,550,650 (nm), else the file's "spectral_grid", else the default 33 bands.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "client/cli/command.h"
#include "core/medium/medium.h"
#include "core/spectral/spectrum.h"
#include "proto/convert/medium_convert.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "medium";

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string JsonNumber(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

// "450,550,650" -> wavelengths; prints the error itself.
bool ParseBands(const std::string& text, std::vector<double>* out) {
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v)) {
      BadInput(kName, "--bands: '" + item + "' is not a wavelength in nm (expected e.g. 450,550,650)");
      return false;
    }
    out->push_back(v);
  }
  if (out->empty()) {
    BadInput(kName, "--bands: needs at least one wavelength");
    return false;
  }
  return true;
}

void PrintJson(const weft::v1::Medium& msg, const MediumDescription& desc, const MediumOptics& o) {
  std::ostringstream j;
  j << "{\"host_index\":" << JsonNumber(desc.host_index) << ",\"bands\":[";
  for (size_t i = 0; i < o.bands.size(); ++i) {
    const BandOptics& b = o.bands[i];
    j << (i ? "," : "") << "{\"wavelength_nm\":" << JsonNumber(b.wavelength_nm)
      << ",\"sigma_s_per_um\":" << JsonNumber(b.sigma_s) << ",\"sigma_a_per_um\":" << JsonNumber(b.sigma_a)
      << ",\"sigma_t_per_um\":" << JsonNumber(b.sigma_t) << ",\"albedo\":" << JsonNumber(b.albedo)
      << ",\"g\":" << JsonNumber(b.g) << ",\"mean_free_path_um\":" << JsonNumber(b.MeanFreePath());
    if (!b.populations.empty()) {
      j << ",\"populations\":[";
      for (size_t p = 0; p < b.populations.size(); ++p) {
        const PopulationBand& pb = b.populations[p];
        j << (p ? "," : "") << "{\"name\":" << JsonString(desc.particles[p].name)
          << ",\"m\":[" << JsonNumber(pb.relative_index.real()) << "," << JsonNumber(pb.relative_index.imag())
          << "],\"x\":" << JsonNumber(pb.size_parameter)
          << ",\"number_density_per_um3\":" << JsonNumber(pb.number_density_per_um3)
          << ",\"sigma_s_per_um\":" << JsonNumber(pb.sigma_s) << ",\"sigma_a_per_um\":" << JsonNumber(pb.sigma_a)
          << ",\"g\":" << JsonNumber(pb.g) << "}";
      }
      j << "]";
    }
    j << "}";
  }
  j << "],\"mie_calls\":" << o.stats.mie_calls << ",\"phase_tables\":" << o.stats.phase_tables << "}";
  std::cout << j.str() << "\n";
}

void PrintTable(const weft::v1::Medium& msg, const MediumDescription& desc, const MediumOptics& o) {
  if (!msg.description().empty()) std::cout << msg.description() << "\n";
  std::cout << "host index " << Fmt(desc.host_index) << "; ";
  if (desc.direct) {
    std::cout << "direct medium (Henyey-Greenstein phase function)\n";
  } else {
    std::cout << desc.particles.size() << " particle population(s)";
    for (size_t p = 0; p < desc.particles.size(); ++p) {
      const auto& pp = desc.particles[p];
      std::cout << (p ? ", " : ": ") << (pp.name.empty() ? "#" + std::to_string(p) : pp.name);
    }
    std::cout << "\n";
  }
  std::printf("%10s %13s %13s %13s %9s %9s %13s\n", "lambda_nm", "sigma_s_1/um", "sigma_a_1/um",
              "sigma_t_1/um", "albedo", "g", "mfp_um");
  for (const BandOptics& b : o.bands) {
    std::printf("%10.6g %13.6g %13.6g %13.6g %9.6f %9.6f %13.6g\n", b.wavelength_nm, b.sigma_s, b.sigma_a,
                b.sigma_t, b.albedo, b.g, b.MeanFreePath());
  }
  std::printf("(%lld Mie solutions, %d phase tables)\n", o.stats.mie_calls, o.stats.phase_tables);
}

int RunMediumCommand(const Args& args) {
  if (args.positional.size() != 1) {
    return BadInput(kName, args.positional.empty() ? "needs a FILE.json (see `weft medium --help`)"
                                                   : "takes one FILE.json, got " +
                                                         std::to_string(args.positional.size()) + " arguments");
  }
  const std::string path = args.positional[0];
  std::ifstream in(path, std::ios::binary);
  if (!in) return BadInput(kName, path + ": cannot read the file");
  std::stringstream buf;
  buf << in.rdbuf();

  auto doc = convert::ParseMediumJson(buf.str());
  if (!doc.ok()) return BadInput(kName, doc.status().message());
  auto desc = convert::MediumFromProto(doc->medium, "medium");
  if (!desc.ok()) return BadInput(kName, desc.status().message());

  StatusOr<SpectralGrid> grid = SpectralGrid();
  if (args.Has("bands")) {
    std::vector<double> wl;
    if (!ParseBands(args.Get("bands"), &wl)) return kExitBadInput;
    grid = SpectralGrid::FromWavelengths(std::move(wl), "--bands");
  } else if (doc->wavelengths_nm && !doc->wavelengths_nm->empty()) {
    grid = SpectralGrid::FromWavelengths(*doc->wavelengths_nm, "spectral_grid.wavelengths_nm");
  }
  if (!grid.ok()) return BadInput(kName, grid.status().message());

  MediumComputeOptions options;
  const auto threads = args.GetInt("threads");
  if (!threads) return kExitBadInput;
  if (*threads < 1 || *threads > 256) return BadInput(kName, "--threads: must be in [1, 256], got " + args.Get("threads"));
  options.threads = static_cast<int>(*threads);
  auto optics = ComputeMediumOptics(*desc, *grid, options);
  if (!optics.ok()) {
    if (optics.status().code() == StatusCode::kInvalidArgument) return BadInput(kName, optics.status().message());
    std::cerr << "weft " << kName << ": " << optics.status().ToString() << "\n";
    return kExitFailed;
  }
  if (args.Has("json")) {
    PrintJson(doc->medium, *desc, *optics);
  } else {
    PrintTable(doc->medium, *desc, *optics);
  }
  return kExitOk;
}

Command MakeMediumCommand() {
  Command c;
  c.name = kName;
  c.summary = "show a medium's per-band optics (sigma_s, sigma_a, sigma_t, albedo, g, mean free path)";
  c.usage = "weft medium FILE.json [--json] [--bands 450,550,650] [--threads N]";
  c.flags = {
      {"json", false, "print JSON instead of a table", ""},
      {"bands", true, "comma-separated band centres in nm (default: the file's spectral_grid, else 390..710 step 10)", ""},
      {"threads", true, "worker threads for the bands (same result for any count)", "1"},
  };
  c.run = RunMediumCommand;
  return c;
}

}  // namespace

WEFT_CLI_COMMAND(MakeMediumCommand);

}  // namespace weft::cli
