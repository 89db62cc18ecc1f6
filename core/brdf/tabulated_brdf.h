// A tabulated BRDF/BSDF: values and standard errors on a 4-D angular grid, per spectral band.
//
// Frames. Directions are unit vectors in the table's local frame, both pointing *away* from the
// surface: wi towards the light, wo towards the viewer. theta is the polar angle from local +z,
// phi the azimuth from local +x towards +y, in radians. Which physical frame the table lives in is
// named by `BrdfMetadata::convention`; the two the project uses:
//   kThreadConvention  z = outward surface normal at the exit point B, x = thread tangent along the
//                      axis, y = z cross x. Incident directions over the whole sphere (light can
//                      cross the thread: theta_in in [0, pi]); outgoing over the upper hemisphere.
//   kFabricConvention  z = fabric normal (up), x = along the warp. Incident over the upper
//                      hemisphere; outgoing over the whole sphere (theta_out > pi/2: transmission).
// Other conventions are allowed (any non-empty name); docs/format.md describes the file format.
//
// Grid. Four axes (theta_in, phi_in, theta_out, phi_out), each a strictly increasing list of bin
// edges in radians. A theta axis covers any sub-range of [0, pi]. A phi axis covers one full turn,
// [e0, e0 + 2 pi] with e0 in [-2 pi, 2 pi] (so a bin may be centred on phi = 0), and is periodic.
// Bin centres are the midpoints of the edges in angle.
//
// Values. f in the table's value units (normally 1/sr: outgoing radiance per unit incident
// irradiance, the normalisation of the volume part being fixed by the convention), and one standard
// error per value. They are stored as 32-bit floats: Monte Carlo errors are many orders above float
// rounding, and a float table is what a renderer loads, so the EXR file holds exactly these bits
// (round trips are bit-identical). Derived quantities (Eval, integrals) are computed in double.
// Layout: index = (((ti * n_phi_in + pi) * n_theta_out + to) * n_phi_out + po) * n_bands + band.
//
// Thread safety: a value type; const methods may be called concurrently, mutation needs exclusive
// access.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "core/base/status.h"
#include "core/base/vec3.h"

namespace weft {

inline constexpr char kThreadConvention[] = "weft.thread.exit_frame.v1";
inline constexpr char kFabricConvention[] = "weft.fabric.v1";

// One angular axis of the grid.
class BrdfAxis {
 public:
  enum class Kind { kTheta, kPhi };

  BrdfAxis() = default;
  // Validates the edges as documented above; `field` names the axis in errors.
  static StatusOr<BrdfAxis> Theta(std::vector<double> edges_rad, const std::string& field = "theta");
  static StatusOr<BrdfAxis> Phi(std::vector<double> edges_rad, const std::string& field = "phi");
  // n equal bins over [lo, hi] (theta) or over [offset, offset + 2 pi] (phi). REQUIRES: valid input
  // (checked: aborts otherwise, these are for code-built grids).
  static BrdfAxis UniformTheta(double lo_rad, double hi_rad, int n);
  static BrdfAxis UniformPhi(int n, double offset_rad = 0.0);

  Kind kind() const { return kind_; }
  bool periodic() const { return kind_ == Kind::kPhi; }
  const std::vector<double>& edges() const { return edges_; }
  size_t bins() const { return edges_.empty() ? 0 : edges_.size() - 1; }
  double lo() const { return edges_.front(); }
  double hi() const { return edges_.back(); }
  double centre(size_t i) const { return 0.5 * (edges_[i] + edges_[i + 1]); }
  // The bin holding angle `a` (radians): theta outside [lo, hi] gives -1; phi is wrapped first.
  // An angle on an inner edge belongs to the upper bin; theta == hi to the last bin.
  int Find(double a) const;
  // Index of an inner edge at pi/2 (within 1e-12) of a theta axis, else -1.
  int horizon_edge() const { return horizon_; }
  bool operator==(const BrdfAxis& o) const = default;
  std::string ToString() const;

 private:
  BrdfAxis(Kind kind, std::vector<double> edges);
  Kind kind_ = Kind::kTheta;
  std::vector<double> edges_;
  int horizon_ = -1;
};

struct BrdfGrid {
  BrdfAxis theta_in, phi_in, theta_out, phi_out;

  // Checks the kinds (theta, phi, theta, phi) and that each axis has at least one bin.
  Status Validate() const;
  size_t incident_bins() const { return theta_in.bins() * phi_in.bins(); }
  size_t outgoing_bins() const { return theta_out.bins() * phi_out.bins(); }
  bool operator==(const BrdfGrid& o) const = default;
  // Uniform grids for the two conventions: n_theta bins per hemisphere, n_phi around.
  static BrdfGrid ThreadGrid(int n_theta_hemisphere, int n_phi);
  static BrdfGrid FabricGrid(int n_theta_hemisphere, int n_phi);
};

struct BrdfMetadata {
  std::vector<double> wavelengths_nm;  // band centres, strictly increasing, > 0
  std::string convention;              // frame/convention name, e.g. kThreadConvention
  std::string value_units = "1/sr";
  std::string job_spec_json;           // the full job spec, free JSON text (may be empty)
  std::string model_version;           // e.g. "weft 0.1.0 thread-engine 6"
  // Photons launched per incident bin (ti * n_phi_in + pi); empty if not tracked.
  std::vector<uint64_t> photons_per_incident_bin;
  // Named error estimates, e.g. {"energy_weighted_rel_error": 0.027}. Keys: non-empty, no control
  // characters; values finite.
  std::map<std::string, double> error_estimates;

  uint64_t total_photons() const;
  bool operator==(const BrdfMetadata& o) const = default;
};

// Reflectance (upper hemisphere, theta_out < pi/2) and transmittance (lower hemisphere) for one
// incident bin and band, with standard errors.
struct HemisphericalResult {
  double reflectance = 0, reflectance_stderr = 0;
  double transmittance = 0, transmittance_stderr = 0;
  std::string ToString() const;
};

enum class BrdfInterpolation {
  kMultilinear,  // 4-D linear interpolation between bin centres (see Eval)
  kNearest,      // the value of the bin holding (wi, wo)
};

class TabulatedBrdf {
 public:
  TabulatedBrdf() = default;
  // A table of zeros (values and errors) with the given grid and metadata, both validated.
  static StatusOr<TabulatedBrdf> Create(BrdfGrid grid, BrdfMetadata metadata);
  // A table from values and standard errors in the layout above; sizes and contents validated.
  static StatusOr<TabulatedBrdf> Create(BrdfGrid grid, BrdfMetadata metadata, std::vector<float> values,
                                        std::vector<float> stderrs);

  const BrdfGrid& grid() const { return grid_; }
  const BrdfMetadata& metadata() const { return metadata_; }
  BrdfMetadata& mutable_metadata() { return metadata_; }
  size_t bands() const { return metadata_.wavelengths_nm.size(); }
  size_t size() const { return values_.size(); }

  size_t Index(size_t ti, size_t pi, size_t to, size_t po, size_t band) const {
    return (((ti * grid_.phi_in.bins() + pi) * grid_.theta_out.bins() + to) * grid_.phi_out.bins() + po) *
               bands() + band;
  }
  float value(size_t ti, size_t pi, size_t to, size_t po, size_t band) const {
    return values_[Index(ti, pi, to, po, band)];
  }
  float stderr_at(size_t ti, size_t pi, size_t to, size_t po, size_t band) const {
    return stderrs_[Index(ti, pi, to, po, band)];
  }
  // Flat views in the documented layout; the shape cannot change.
  std::span<const float> values() const { return values_; }
  std::span<const float> stderrs() const { return stderrs_; }
  std::span<float> mutable_values() { return values_; }
  std::span<float> mutable_stderrs() { return stderrs_; }

  // Checks grid, metadata, sizes, and that values and errors are finite and >= 0.
  Status Validate() const;

  // f(wi, wo) for one band; wi, wo unit vectors in the table frame.
  // kMultilinear: linear in each of the four angles between adjacent bin centres, periodic in phi,
  //   clamped in theta (between an axis end and the first/last centre the value is held constant).
  //   When pi/2 is an inner edge of a theta axis, interpolation does not cross it: a query with
  //   theta <= pi/2 uses only the centres above the horizon (clamped at the last of them), one with
  //   theta > pi/2 only those below, so reflection and transmission (or light from above and from
  //   below) are never blended.
  //   On a bin centre it returns the stored value (up to float->double, exactly).
  // kNearest: the stored value of the bin holding the directions.
  // Either mode returns 0 when theta_in or theta_out lies outside its axis range (for example wo
  // below the horizon of an upper-hemisphere table): the table says nothing about it.
  double Eval(const Vec3& wi, const Vec3& wo, size_t band,
              BrdfInterpolation mode = BrdfInterpolation::kMultilinear) const;
  // The same from angles (radians).
  double EvalAngles(double theta_i, double phi_i, double theta_o, double phi_o, size_t band,
                    BrdfInterpolation mode = BrdfInterpolation::kMultilinear) const;

  // f in the plane of incidence, as in the source's validation figure. The light is at
  // (theta_i, phi_i); theta_o_signed in [-pi, pi] is a signed polar angle of wo in that plane:
  // negative on the light's side (phi_o = phi_i), positive on the specular side (phi_o = phi_i + pi);
  // |theta_o_signed| <= pi/2 is reflection, beyond it transmission (tables with a lower hemisphere).
  // Note f = (radiance factor) / pi for a BRDF in 1/sr.
  double EvalInPlane(double theta_i, double phi_i, double theta_o_signed, size_t band,
                     BrdfInterpolation mode = BrdfInterpolation::kMultilinear) const;

  // Integral of f |cos theta_o| d omega_o over the upper (R) and lower (T) outgoing hemispheres for
  // incident bin (ti, pi), with f constant on each bin (the table's own quadrature): each bin
  // contributes f times the exact integral of |cos theta| over its solid angle (a bin straddling
  // pi/2 is split). The quadrature is exact for piecewise-constant f, in particular for a constant
  // BRDF. Standard errors add the bins' errors in quadrature, i.e. treat bins as independent; for
  // bins filled from one multinomial photon budget the covariances are negative, so this is an upper
  // bound.
  HemisphericalResult Hemispherical(size_t ti, size_t pi, size_t band) const;

  // The energy-weighted relative error of one band over the whole table:
  // sqrt(sum_b w_b (stderr_b / f_b)^2) with w_b = f_b |cos theta_o| d omega_o / sum of the same
  // (bins with f_b = 0 carry no weight). 0 for an all-zero table.
  double EnergyWeightedRelativeError(size_t band) const;

  // Direction at the centre of a bin pair, in the table frame.
  Vec3 IncidentDirection(size_t ti, size_t pi) const;
  Vec3 OutgoingDirection(size_t to, size_t po) const;

  std::string ToString() const;  // shape and metadata summary, not the values

 private:
  TabulatedBrdf(BrdfGrid grid, BrdfMetadata metadata, std::vector<float> values, std::vector<float> stderrs)
      : grid_(std::move(grid)), metadata_(std::move(metadata)), values_(std::move(values)),
        stderrs_(std::move(stderrs)) {}

  BrdfGrid grid_;
  BrdfMetadata metadata_;
  std::vector<float> values_, stderrs_;
};

// Direction <-> angles in a local frame (z polar axis, phi from +x towards +y, phi in [0, 2 pi)).
Vec3 DirectionFromAngles(double theta, double phi);
void AnglesFromDirection(const Vec3& w, double* theta, double* phi);

// Validates metadata on its own (used by readers before the values exist).
Status ValidateBrdfMetadata(const BrdfMetadata& m, size_t incident_bins);

}  // namespace weft
