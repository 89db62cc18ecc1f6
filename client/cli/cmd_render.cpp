// `weft render BRDF.exr --out DIR [--size N] [--exposure X]`: pictures of a fabric from its BSDF
// table (kFabricConvention, e.g. DIR/brdf.exr of a fabric `weft run`), like the source's photographs
// of red cotton lit from outside and from inside (docs/fabric.md, "Pictures").
//
// Scene: a curved (draped) patch, the cloth bent over a cylinder whose axis runs along the warp
// (x): surface normal n(y) = (0, sin b, cos b), b = asin(y / R), seen orthographically from +z.
// Two panels side by side: lit from the front (a distant light above the cloth, towards
// (0.3, -0.3, 1)) and from behind (a distant light below it, towards (0.3, 0.3, -1)); a flat strip at
// the bottom of each panel shows the flat tile under the same light. Local frame at each point:
// z = n, x = the warp (1, 0, 0), y = z x x. Front: reflection f(wi, wo). Behind: the table holds
// incidence from above only, so the transmission is read by reciprocity, f_T(wi, wo) = f_T(wo, wi)
// (same medium on both sides): incident = the view direction, outgoing = the light direction.
// Colour: the per-band radiance factor pi f |cos theta_light| as a reflectance-like spectrum under
// D65, spectrum -> XYZ (CIE 1931, core/spectral) -> linear sRGB; EXR (linear) and PNG (sRGB,
// Reinhard tone map with the given exposure).
#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "client/cli/command.h"
#include "core/base/math.h"
#include "core/brdf/tabulated_brdf.h"
#include "core/io/exr_brdf.h"
#include "core/io/png_image.h"
#include "core/spectral/colour.h"
#include "core/spectral/spectrum.h"

namespace weft::cli {
namespace {

constexpr const char* kName = "render";

int Render(const Args& args) {
  if (args.positional.size() != 1) return BadInput(kName, "exactly one BSDF file is required: weft render BRDF.exr --out DIR");
  if (args.Get("out").empty()) return BadInput(kName, "--out: an output directory is required");
  int size = 256;
  if (args.Has("size")) {
    const auto s = args.GetInt("size");
    if (!s) return kExitBadInput;
    if (*s < 16 || *s > 4096) return BadInput(kName, "--size: must be in [16, 4096], got " + args.Get("size"));
    size = static_cast<int>(*s);
  }
  double exposure = 4.0;
  if (args.Has("exposure")) {
    try {
      exposure = std::stod(args.Get("exposure"));
    } catch (...) {
      exposure = -1;
    }
    if (!(exposure > 0) || !std::isfinite(exposure))
      return BadInput(kName, "--exposure: must be a number > 0, got " + args.Get("exposure"));
  }
  auto table = ReadBrdfExr(args.positional[0]);
  if (!table.ok()) return BadInput(kName, args.positional[0] + ": " + table.status().message());
  if (table->metadata().convention != kFabricConvention)
    return BadInput(kName, args.positional[0] + ": needs a fabric BSDF (convention " + kFabricConvention + "), got " +
                               table->metadata().convention);
  auto sg = SpectralGrid::FromWavelengths(table->metadata().wavelengths_nm);
  if (!sg.ok()) return BadInput(kName, sg.status().message());
  const XyzIntegrator xyz(*sg, Illuminant::kD65);
  const size_t K = table->bands();

  const int w = 2 * size, h = size;
  ImageF img{w, h, std::vector<float>(static_cast<size_t>(w) * h * 3, 0.0f)};
  const Vec3 view(0, 0, 1);
  const Vec3 lights[2] = {Normalize(Vec3(0.3, -0.3, 1)), Normalize(Vec3(0.3, 0.3, -1))};
  std::vector<double> spectrum(K);
  const int flat_rows = size / 5;
  for (int panel = 0; panel < 2; ++panel)
    for (int py = 0; py < h; ++py)
      for (int px = 0; px < size; ++px) {
        // Step 1: the surface normal (curved patch above, flat strip below).
        Vec3 n(0, 0, 1);
        if (py < h - flat_rows) {
          const double yy = 2.0 * (px + 0.5) / size - 1.0;  // patch bent across y, in [-1, 1]
          const double b = std::asin(std::clamp(yy * 0.95, -1.0, 1.0));
          n = Vec3(0, std::sin(b), std::cos(b));
        }
        const Frame f = Frame::FromNormalTangent(n, Vec3(1, 0, 0));
        const Vec3 wo = f.ToLocal(view), wl = f.ToLocal(lights[panel]);
        // Step 2: per-band radiance factor.
        for (size_t k = 0; k < K; ++k) {
          double v = 0;
          if (wl.z > 0 && wo.z > 0) v = table->Eval(wl, wo, k);                    // reflection
          else if (wl.z < 0 && wo.z > 0) v = table->Eval(wo, wl, k);               // transmission (reciprocity)
          spectrum[k] = kPi * v * std::abs(wl.z);
        }
        // Step 3: colour.
        const Rgb rgb = XyzToLinearSrgb(xyz.Apply(spectrum));
        float* p = &img.rgb[(static_cast<size_t>(py) * w + panel * size + px) * 3];
        p[0] = static_cast<float>(std::max(0.0, rgb.r));
        p[1] = static_cast<float>(std::max(0.0, rgb.g));
        p[2] = static_cast<float>(std::max(0.0, rgb.b));
      }
  const std::filesystem::path out = args.Get("out");
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    std::cerr << "weft render: --out: cannot create " << out << ": " << ec.message() << "\n";
    return kExitIo;
  }
  ToneMap tm;
  tm.op = ToneMap::Op::kReinhard;
  tm.exposure = exposure;
  for (auto [s, name] : {std::pair{WriteExrRgb(img, (out / "render.exr").string()), "render.exr"},
                         std::pair{WritePngSrgb(img, (out / "render.png").string(), tm), "render.png"}})
    if (!s.ok()) {
      std::cerr << "weft render: " << name << ": " << s.ToString() << "\n";
      return kExitIo;
    }
  // Channel ratios at the flat strip under the front light, as the source reports (B/R, G/R).
  const float* c = &img.rgb[(static_cast<size_t>(h - 2) * w + size / 2) * 3];
  std::printf("front-lit flat cloth, linear sRGB: R %.4f G %.4f B %.4f (B/R %.3f, G/R %.3f)\n", c[0], c[1], c[2],
              c[0] > 0 ? c[2] / c[0] : 0.0, c[0] > 0 ? c[1] / c[0] : 0.0);
  std::printf("wrote %s, %s (left: lit from the front, right: from behind)\n", (out / "render.exr").c_str(),
              (out / "render.png").c_str());
  return kExitOk;
}

Command MakeRenderCommand() {
  Command c;
  c.name = kName;
  c.summary = "pictures of a fabric BSDF: draped patch and flat cloth lit from the front and from behind";
  c.usage = "weft render BRDF.exr --out DIR [--size N] [--exposure X]";
  c.flags = {{"out", true, "output directory (created if missing)", ""},
             {"size", true, "panel height in pixels", "256"},
             {"exposure", true, "tone-map exposure for the PNG", "4"}};
  c.run = Render;
  return c;
}

}  // namespace

WEFT_CLI_COMMAND(MakeRenderCommand);

}  // namespace weft::cli
