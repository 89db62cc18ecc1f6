// RenderBrdf: a Weft BRDF table (docs/format.md) as a renderer uses it: Eval per band or in RGB,
// importance Sample with its Pdf.
//
// Frame and directions: those of the table (TabulatedBrdf, docs/format.md): unit vectors in the
// table's local frame (for weft.fabric.v1: z = fabric normal, x = warp), both pointing *away* from
// the surface: wi towards the light, wo towards the viewer. A renderer rotates its world
// directions into this frame.
//
// Sampling. A renderer knows wo and wants wi. For every outgoing bin (to, po) the constructor
// builds a CDF over the incident bins (ti, pi) with weight
//     w = fbar(ti, pi, to, po) * |cos theta_i|_bin * Omega_i,
// fbar the mean of the bands' values in that bin, |cos theta_i|_bin the mean of |cos| over the
// bin and Omega_i its solid angle (so w is the bin's share of the reflected radiance under
// uniform light). Sample(wo, u) finds the outgoing bin holding wo, picks an incident bin from its
// CDF with u[0] (u[0] re-used, rescaled, inside the bin) and then a direction uniformly in solid
// angle within that bin: cos theta uniform between the bin's edges, phi uniform. Its density is
//     Pdf(wo, wi) = P(bin of wi | bin of wo) / Omega(bin of wi)   [1/sr]
// Eval uses the table's interpolation (multilinear by default), so the sampler is proportional to
// f |cos theta_i| only up to the variation of f inside a bin; weights f |cos| / pdf stay bounded.
// Early-outs shared by the triple: wo outside the outgoing theta range, or an outgoing bin whose
// row is all zero, makes Sample return nullopt, Pdf 0, and Eval 0 (Eval is 0 there since the row
// is zero or out of range); wi outside the incident range has Pdf 0 and Eval 0.
//
// RGB: linear sRGB (D65 white, IEC 61966-2-1) of the band values via core/spectral: the bands
// are treated as a spectral BRDF, integrated with the CIE 1931 observer under D65 (XyzIntegrator
// with the table's band grid; a white-constant f maps to (f, f, f) up to 2e-4).
//
// Thread safety: immutable after construction; all const methods may run concurrently.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/base/vec3.h"
#include "core/brdf/tabulated_brdf.h"
#include "core/spectral/colour.h"

namespace weft::render {

struct BrdfSample {
  Vec3 wi;         // sampled direction towards the light, table frame, unit
  double pdf = 0;  // solid-angle density of wi, 1/sr, > 0
  std::string ToString() const;
};

class RenderBrdf {
 public:
  // Takes the table (validated). Needs at least one band in [300, 1000] nm for RGB; a table
  // whose bands are outside that range still samples and evaluates per band (EvalRgb gives 0).
  static StatusOr<RenderBrdf> FromTable(TabulatedBrdf table,
                                        BrdfInterpolation interpolation = BrdfInterpolation::kMultilinear);
  // Loads a Weft EXR (core/io/exr_brdf.h).
  static StatusOr<RenderBrdf> Load(const std::string& path,
                                   BrdfInterpolation interpolation = BrdfInterpolation::kMultilinear);

  const TabulatedBrdf& table() const { return table_; }
  size_t bands() const { return table_.bands(); }

  // f(wi, wo) of one band, 1/sr (the table's value units).
  double Eval(const Vec3& wi, const Vec3& wo, size_t band) const;
  // f(wi, wo) in linear sRGB (per channel, 1/sr).
  Rgb EvalRgb(const Vec3& wi, const Vec3& wo) const;

  // u in [0, 1)^2. See the header note.
  std::optional<BrdfSample> Sample(const Vec3& wo, std::array<double, 2> u) const;
  double Pdf(const Vec3& wo, const Vec3& wi) const;

 private:
  RenderBrdf() = default;
  // Outgoing bin index (to * n_po + po) of wo, or -1.
  int OutgoingBin(const Vec3& wo) const;

  TabulatedBrdf table_;
  BrdfInterpolation interpolation_ = BrdfInterpolation::kMultilinear;
  // cdf_[o * n_in + i]: cumulative probability of incident bins 0..i for outgoing bin o (last = 1);
  // row_ok_[o]: the row had positive weight.
  std::vector<double> cdf_;
  std::vector<char> row_ok_;
  std::vector<double> in_solid_angle_;  // per incident bin
  bool has_rgb_ = false;
  std::vector<double> rgb_weights_;     // 3 x bands: linear sRGB per unit band value
};

}  // namespace weft::render
