#include "proto/convert/thread_convert.h"

#include <cmath>
#include <cstdio>
#include <optional>

#include <google/protobuf/util/json_util.h>

#include "core/base/math.h"
#include "proto/convert/json_errors.h"
#include "proto/convert/medium_convert.h"
#include "proto/convert/spectral_convert.h"

namespace weft::convert {

StatusOr<weft::v1::JobSpec> ParseJobSpecJson(const std::string& json) {
  weft::v1::JobSpec spec;
  google::protobuf::util::JsonParseOptions opts;
  opts.ignore_unknown_fields = false;
  const auto st = google::protobuf::util::JsonStringToMessage(json, &spec, opts);
  if (!st.ok()) return InvalidArgument("job", "not a valid JobSpec JSON: " + OneLine(std::string(st.message())));
  return spec;
}

StatusOr<BrdfGrid> ThreadGridFromResolution(double res, const std::string& field) {
  if (!(std::isfinite(res) && res >= 1 && res <= 90))
    return InvalidArgument(field, "must be in [1, 90] degrees, got " + std::to_string(res));
  const double n = 90.0 / res;
  if (std::abs(n - std::round(n)) > 1e-9)
    return InvalidArgument(field, "must divide 90 exactly, got " + std::to_string(res));
  const int nt = static_cast<int>(std::round(n));
  return BrdfGrid::ThreadGrid(nt, 4 * nt);
}

namespace {

std::string FormatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// A thread-frame direction from degrees; theta in [0, max_theta_deg], phi finite (mod 360).
StatusOr<Vec3> DirectionFromProto(const weft::v1::ThreadDirection& d, double max_theta_deg, const std::string& field) {
  if (!(d.theta_deg() >= 0 && d.theta_deg() <= max_theta_deg))
    return InvalidArgument(field + ".theta_deg", "must be in [0, " + FormatNumber(max_theta_deg) + "], got " +
                                                     FormatNumber(d.theta_deg()));
  if (!std::isfinite(d.phi_deg())) return InvalidArgument(field + ".phi_deg", "must be finite");
  return DirectionFromAngles(d.theta_deg() * kPi / 180, std::fmod(d.phi_deg(), 360.0) * kPi / 180);
}

ResponseCurve CurveFromProto(const weft::v1::ResponseCurve& c) {
  return {{c.wavelengths_nm().begin(), c.wavelengths_nm().end()}, {c.values().begin(), c.values().end()}};
}

}  // namespace

StatusOr<RgbBandWeights> RgbWeightsFromProto(const weft::v1::RgbResponse& msg, const SpectralGrid& grid,
                                             const std::string& field) {
  const bool standard = msg.standard() != weft::v1::RgbResponse::STANDARD_UNSPECIFIED;
  const bool curves[3] = {msg.has_red(), msg.has_green(), msg.has_blue()};
  const char* names[3] = {"red", "green", "blue"};
  for (int j = 0; j < 3; ++j) {
    if (standard && curves[j])
      return InvalidArgument(field + "." + names[j], "exclusive with " + field + ".standard");
    if (!standard && !curves[j])
      return InvalidArgument(field + "." + names[j], "required (three curves, or " + field + ".standard)");
  }
  Illuminant ill = standard ? Illuminant::kD65 : Illuminant::kE;
  if (!msg.illuminant().empty()) {
    auto p = ParseIlluminant(msg.illuminant(), field + ".illuminant");
    if (!p.ok()) return p.status();
    ill = *p;
  }
  RgbResponse resp;
  if (standard) {
    resp = StandardRgbResponse(msg.standard() == weft::v1::RgbResponse::CIE_XYZ ? StandardResponse::kCieXyz
                                                                               : StandardResponse::kLinearSrgb,
                               ill);
  } else {
    resp.curves = {CurveFromProto(msg.red()), CurveFromProto(msg.green()), CurveFromProto(msg.blue())};
    resp.illuminant = ill;
  }
  return ComputeRgbBandWeights(grid, resp, field);
}

StatusOr<ConvertedThreadJob> ThreadJobFromProto(const weft::v1::JobSpec& spec) {
  ConvertedThreadJob out;
  thread::ThreadJob& job = out.job;
  if (!spec.has_thread()) return InvalidArgument("thread", "required");
  const auto& th = spec.thread();
  job.model.radius_um = th.radius_um();
  if (!(std::isfinite(th.radius_um()) && th.radius_um() > 0))
    return InvalidArgument("thread.radius_um", "must be > 0, got " + std::to_string(th.radius_um()));

  auto medium = MediumFromProto(th.medium(), "thread.medium");
  if (!medium.ok()) return medium.status();
  auto grid = SpectralGridFromProto(spec.spectral_grid(), "spectral_grid");
  if (!grid.ok()) return grid.status();

  // Bands: all, the ones effects.band_wavelengths_nm names, or those effects.rgb needs.
  MediumComputeOptions mopt;
  mopt.field = "thread.medium";
  const auto& fx = spec.effects();
  std::optional<RgbBandWeights> rgb;
  if (fx.has_rgb()) {
    if (fx.band_wavelengths_nm_size() > 0)
      return InvalidArgument("effects.rgb", "exclusive with effects.band_wavelengths_nm (rgb decides the bands)");
    auto w = RgbWeightsFromProto(fx.rgb(), *grid, "effects.rgb");
    if (!w.ok()) return w.status();
    mopt.bands = w->NeededBands();
    rgb = w->Restricted(mopt.bands);
  }
  for (int i = 0; i < fx.band_wavelengths_nm_size(); ++i) {
    const double wl = fx.band_wavelengths_nm(i);
    // The nearest band within 1e-9 nm (on grids finer than that, the nearest, not the last).
    size_t idx = grid->size();
    for (size_t b = 0; b < grid->size(); ++b)
      if (std::abs((*grid)[b] - wl) < 1e-9 && (idx == grid->size() || std::abs((*grid)[b] - wl) < std::abs((*grid)[idx] - wl)))
        idx = b;
    if (idx == grid->size())
      return InvalidArgument("effects.band_wavelengths_nm[" + std::to_string(i) + "]",
                             "not a band of the spectral grid: " + std::to_string(wl));
    mopt.bands.push_back(idx);
  }
  auto optics = ComputeMediumOptics(*medium, *grid, mopt);
  if (!optics.ok()) return optics.status();
  out.optics = std::move(optics).value();
  job.model.n_host = medium->host_index;
  for (const BandOptics& b : out.optics.bands) {
    thread::ThreadBand tb;
    tb.wavelength_nm = b.wavelength_nm;
    tb.sigma_s = b.sigma_s;
    tb.sigma_a = b.sigma_a;
    tb.phase = b.phase;
    job.model.bands.push_back(tb);
  }

  // Surface.
  const auto& s = th.surface();
  job.model.surface.roughness = s.has_roughness() ? s.roughness() : 0.3;
  job.model.surface.model = s.distribution() == weft::v1::ThreadSurface::GGX ? MicrofacetModel::kGgx
                                                                              : MicrofacetModel::kBeckmann;
  job.model.surface.index = s.has_index() ? s.index() : medium->host_index;

  // Grid and effects.
  auto g = ThreadGridFromResolution(
      spec.output_grid().has_resolution_deg() ? spec.output_grid().resolution_deg() : 10.0,
      "output_grid.resolution_deg");
  if (!g.ok()) return g.status();
  job.grid = *g;
  job.effects.surface = fx.has_surface() ? fx.surface() : true;
  switch (fx.volume()) {
    case weft::v1::ThreadEffects::NONE: job.effects.volume = thread::VolumeEffect::kNone; break;
    case weft::v1::ThreadEffects::SINGLE: job.effects.volume = thread::VolumeEffect::kSingle; break;
    default: job.effects.volume = thread::VolumeEffect::kMultiple; break;
  }
  job.effects.transmission = fx.has_transmission() ? fx.transmission() : true;
  for (int i = 0; i < fx.incident_directions_size(); ++i) {
    auto w = DirectionFromProto(fx.incident_directions(i), 180, "effects.incident_directions[" + std::to_string(i) + "]");
    if (!w.ok()) return w.status();
    job.effects.incident_directions.push_back(*w);
  }
  for (int i = 0; i < fx.pairs_size(); ++i) {
    const std::string f = "effects.pairs[" + std::to_string(i) + "]";
    if (!fx.pairs(i).has_wi()) return InvalidArgument(f + ".wi", "required");
    if (!fx.pairs(i).has_wo()) return InvalidArgument(f + ".wo", "required");
    auto wi = DirectionFromProto(fx.pairs(i).wi(), 180, f + ".wi");
    if (!wi.ok()) return wi.status();
    auto wo = DirectionFromProto(fx.pairs(i).wo(), 90, f + ".wo");
    if (!wo.ok()) return wo.status();
    job.effects.pairs.push_back({*wi, *wo});
  }
  job.effects.rgb = std::move(rgb);

  // Accuracy, seed, estimator.
  const auto& acc = spec.accuracy();
  job.accuracy.photons = acc.has_photons() ? acc.photons() : 1'000'000;
  if (job.accuracy.photons < 16) return InvalidArgument("accuracy.photons", "must be >= 16");
  if (!(acc.target_error() >= 0 && acc.target_error() < 1))
    return InvalidArgument("accuracy.target_error", "must be in [0, 1) (0: off)");
  if (!(acc.time_budget_s() >= 0 && std::isfinite(acc.time_budget_s())))
    return InvalidArgument("accuracy.time_budget_s", "must be >= 0 (0: off)");
  job.accuracy.target_error = acc.target_error();
  job.accuracy.time_budget_s = acc.time_budget_s();
  job.seed = spec.has_seed() ? spec.seed() : 1;
  job.estimator = spec.estimator() == weft::v1::JobSpec::VSF ? thread::Estimator::kVsf : thread::Estimator::kBeam;
  job.spectral = spec.spectral_sampling() == weft::v1::JobSpec::INDEPENDENT ? thread::SpectralMode::kIndependent
                                                                            : thread::SpectralMode::kShared;
  if (spec.has_forced_exits()) {
    if (spec.forced_exits() > 64) return InvalidArgument("forced_exits", "must be in [0, 64]");
    if (spec.forced_exits() > 0 && job.estimator != thread::Estimator::kBeam)
      return InvalidArgument("forced_exits", "only the BEAM estimator supports forced exits");
    job.forced_exits = static_cast<int>(spec.forced_exits());
  } else {
    job.forced_exits = job.estimator == thread::Estimator::kBeam ? 2 : 0;
  }
  WEFT_RETURN_IF_ERROR(job.Validate());
  return out;
}

}  // namespace weft::convert
