#include "core/medium/medium.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/base/math.h"
#include "core/mie/mie.h"

namespace weft {
namespace {

std::atomic<long long> g_mie_calls{0};

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string AtBand(double v, double wl) { return Num(v) + " at " + Num(wl) + " nm"; }

// One node of the size quadrature: radius (um) and its share of the particles.
struct SizeNode {
  double r = 0, w = 0;
};

// Mie efficiencies of one size node.
struct NodeOptics {
  double r = 0, w = 0, x = 0;
  double c_sca = 0, c_abs = 0, g = 0;  // um^2, um^2, 1
};

class MieCounter {
 public:
  explicit MieCounter(MediumStats* stats) : stats_(stats) {}
  void Count(long long angles) {
    ++stats_->mie_calls;
    stats_->mie_angles += angles;
    g_mie_calls.fetch_add(1, std::memory_order_relaxed);
  }

 private:
  MediumStats* stats_;
};

// Solves the efficiencies over the size quadrature of one population at one band. Log-normal:
// trapezoid nodes in ln r, spaced ln(sigma_g) / nodes_per_sigma; 5 sigma below the median and
// upwards until the node's share of the extinction falls below 1e-7 (the C ~ r^2 ... r^6 weighting
// moves the extinction-weighted distribution up by 2 ... 6 ln^2 sigma_g), at least 5 sigma.
StatusOr<std::vector<NodeOptics>> SolveSizes(const ParticlePopulation& p, std::complex<double> m,
                                             double n_host, double wl_nm, int nodes_per_sigma,
                                             const std::string& field, MieCounter* counter) {
  const double k0 = kTwoPi * n_host / (wl_nm * 1e-3);  // x = k0 r, r in um
  auto solve = [&](double r, double w, NodeOptics* out) -> Status {
    const double x = k0 * r;
    Status valid = mie::ValidateMieInput(m, x);
    if (!valid.ok()) {
      return InvalidArgument(field, "the Mie problem at " + Num(wl_nm) + " nm (m = " + Num(m.real()) +
                                        (m.imag() >= 0 ? "+" : "") + Num(m.imag()) + "i, x = " + Num(x) +
                                        ") is out of range: " + valid.message());
    }
    auto res = mie::Compute(m, x);
    counter->Count(0);
    if (!res.ok()) return InvalidArgument(field, "Mie at " + Num(wl_nm) + " nm: " + res.status().message());
    const double area = kPi * r * r;
    *out = {r, w, x, res->qsca * area, res->qabs * area, res->g};
    return Status::Ok();
  };

  std::vector<NodeOptics> nodes;
  if (p.size.kind == ParticleSize::Kind::kMonodisperse) {
    NodeOptics n;
    WEFT_RETURN_IF_ERROR(solve(p.size.radius_um, 1.0, &n));
    nodes.push_back(n);
    return nodes;
  }
  const double s = std::log(p.size.sigma_g), mu = std::log(p.size.median_radius_um);
  const double h = s / nodes_per_sigma;
  const int j_min = -5 * nodes_per_sigma, j_floor = 5 * nodes_per_sigma;
  const int j_cap = 60 * nodes_per_sigma;  // never reached for sigma_g <= 4 before x > 2e4
  double ext_sum = 0;
  for (int j = j_min; j <= j_cap; ++j) {
    const double t = j * h;
    const double w = std::exp(-0.5 * Sqr(t / s));
    NodeOptics n;
    WEFT_RETURN_IF_ERROR(solve(std::exp(mu + t), w, &n));
    const double ext = w * (n.c_sca + n.c_abs);
    nodes.push_back(n);
    ext_sum += ext;
    if (j >= j_floor && ext <= 1e-7 * ext_sum) break;
    if (j == j_cap) return Internal("log-normal quadrature did not converge");
  }
  double wsum = 0;
  for (const auto& n : nodes) wsum += n.w;
  for (auto& n : nodes) n.w /= wsum;
  return nodes;
}

Status CheckSpectrumValue(double v, double wl, const std::string& field, bool strictly_positive) {
  if (!std::isfinite(v) || (strictly_positive ? !(v > 0) : v < 0)) {
    return InvalidArgument(field, std::string("must be ") + (strictly_positive ? "> 0" : ">= 0") +
                                      " at every band, got " + AtBand(v, wl));
  }
  return Status::Ok();
}

}  // namespace

double MeanRadiusCubed(const ParticleSize& size) {
  if (size.kind == ParticleSize::Kind::kMonodisperse) return size.radius_um * size.radius_um * size.radius_um;
  const double s = std::log(size.sigma_g);
  return std::pow(size.median_radius_um, 3) * std::exp(4.5 * s * s);
}

double NumberDensityFromVolumeFraction(const ParticleSize& size, double volume_fraction) {
  return volume_fraction / (4.0 / 3.0 * kPi * MeanRadiusCubed(size));
}

long long TotalMieCalls() { return g_mie_calls.load(std::memory_order_relaxed); }

double BandOptics::MeanFreePath() const {
  return sigma_t > 0 ? 1.0 / sigma_t : std::numeric_limits<double>::infinity();
}

std::string BandOptics::ToString() const {
  return "BandOptics(" + Num(wavelength_nm) + " nm, sigma_s=" + Num(sigma_s) + "/um, sigma_a=" +
         Num(sigma_a) + "/um, sigma_t=" + Num(sigma_t) + "/um, albedo=" + Num(albedo) + ", g=" + Num(g) +
         ", phase=" + (phase ? phase->ToString() : "null") + ")";
}

std::string MediumStats::ToString() const {
  return "MediumStats(mie_calls=" + std::to_string(mie_calls) + ", mie_angles=" + std::to_string(mie_angles) +
         ", phase_tables=" + std::to_string(phase_tables) + ")";
}

Status ValidateMedium(const MediumDescription& medium, const std::string& field) {
  if (!std::isfinite(medium.host_index) || medium.host_index < 1.0 || medium.host_index > 4.0) {
    return InvalidArgument(field + ".host_index", "must be in [1, 4], got " + Num(medium.host_index));
  }
  if (medium.direct && !medium.particles.empty()) {
    return InvalidArgument(field + ".direct", "a direct medium cannot also have particles (got " +
                                                  std::to_string(medium.particles.size()) + ")");
  }
  for (size_t i = 0; i < medium.particles.size(); ++i) {
    const ParticlePopulation& p = medium.particles[i];
    const std::string f = field + ".particles[" + std::to_string(i) + "]";
    const ParticleSize& s = p.size;
    if (s.kind == ParticleSize::Kind::kMonodisperse) {
      if (!std::isfinite(s.radius_um) || !(s.radius_um > 0)) {
        return InvalidArgument(f + ".radius_um", "must be > 0, got " + Num(s.radius_um));
      }
    } else {
      if (!std::isfinite(s.median_radius_um) || !(s.median_radius_um > 0)) {
        return InvalidArgument(f + ".log_normal.median_radius_um", "must be > 0, got " + Num(s.median_radius_um));
      }
      if (!std::isfinite(s.sigma_g) || !(s.sigma_g > 1.0) || s.sigma_g > 4.0) {
        return InvalidArgument(f + ".log_normal.sigma_g",
                               "must be in (1, 4] (1 is monodisperse: use radius_um), got " + Num(s.sigma_g));
      }
    }
    const Concentration& c = p.concentration;
    if (c.kind == Concentration::Kind::kNumberDensity) {
      if (!std::isfinite(c.value) || !(c.value > 0)) {
        return InvalidArgument(f + ".number_density_per_um3", "must be > 0, got " + Num(c.value));
      }
    } else if (!std::isfinite(c.value) || !(c.value > 0) || c.value > 0.74) {
      return InvalidArgument(f + ".volume_fraction", "must be in (0, 0.74], got " + Num(c.value));
    }
  }
  return Status::Ok();
}

StatusOr<MediumOptics> ComputeMediumOptics(const MediumDescription& medium, const SpectralGrid& grid,
                                           const MediumComputeOptions& options) {
  const std::string& field = options.field;
  WEFT_RETURN_IF_ERROR(ValidateMedium(medium, field));
  if (options.lognormal_nodes_per_sigma < 4) {
    return InvalidArgument("lognormal_nodes_per_sigma",
                           "must be >= 4, got " + std::to_string(options.lognormal_nodes_per_sigma));
  }
  std::vector<size_t> bands = options.bands;
  if (bands.empty()) {
    for (size_t b = 0; b < grid.size(); ++b) bands.push_back(b);
  }
  {
    std::vector<char> seen(grid.size(), 0);
    for (size_t b : bands) {
      if (b >= grid.size()) {
        return InvalidArgument("bands", "index " + std::to_string(b) + " is outside the grid of " +
                                            std::to_string(grid.size()) + " bands");
      }
      if (seen[b]) return InvalidArgument("bands", "index " + std::to_string(b) + " is listed twice");
      seen[b] = 1;
    }
  }

  MediumOptics out;
  out.grid = grid;
  MieCounter counter(&out.stats);
  const double nh = medium.host_index;
  for (size_t b : bands) {
    const double wl = grid[b];
    BandOptics band;
    band.band_index = b;
    band.wavelength_nm = wl;
    const double mua_host = medium.host_absorption_per_um(wl);
    WEFT_RETURN_IF_ERROR(CheckSpectrumValue(mua_host, wl, field + ".host_absorption_per_um", false));

    if (medium.direct) {
      const DirectOptics& d = *medium.direct;
      const double ss = d.sigma_s_per_um(wl), sa = d.sigma_a_per_um(wl), g = d.g(wl);
      WEFT_RETURN_IF_ERROR(CheckSpectrumValue(ss, wl, field + ".direct.sigma_s_per_um", false));
      WEFT_RETURN_IF_ERROR(CheckSpectrumValue(sa, wl, field + ".direct.sigma_a_per_um", false));
      if (!std::isfinite(g) || !(g > -1.0 && g < 1.0)) {
        return InvalidArgument(field + ".direct.g", "must be in (-1, 1) at every band, got " + AtBand(g, wl));
      }
      band.sigma_s = ss;
      band.sigma_a = sa + mua_host;
      band.phase = std::make_shared<HenyeyGreensteinPhase>(g);
    } else {
      band.sigma_a = mua_host;
      std::vector<TabulatedPhase> tables;
      std::vector<double> table_weights;
      for (size_t i = 0; i < medium.particles.size(); ++i) {
        const ParticlePopulation& p = medium.particles[i];
        const std::string f = field + ".particles[" + std::to_string(i) + "]";
        const double np = p.n(wl), kp = p.k(wl);
        WEFT_RETURN_IF_ERROR(CheckSpectrumValue(np, wl, f + ".n", true));
        WEFT_RETURN_IF_ERROR(CheckSpectrumValue(kp, wl, f + ".k", false));
        const std::complex<double> m(np / nh, kp / nh);
        auto nodes = SolveSizes(p, m, nh, wl, options.lognormal_nodes_per_sigma, f, &counter);
        if (!nodes.ok()) return nodes.status();
        double c_sca = 0, c_abs = 0, g_num = 0, x_num = 0;
        for (const auto& n : *nodes) {
          c_sca += n.w * n.c_sca;
          c_abs += n.w * n.c_abs;
          g_num += n.w * n.c_sca * n.g;
          x_num += n.w * n.c_sca * n.x;
        }
        const double number = p.concentration.kind == Concentration::Kind::kNumberDensity
                                  ? p.concentration.value
                                  : NumberDensityFromVolumeFraction(p.size, p.concentration.value);
        PopulationBand pb;
        pb.number_density_per_um3 = number;
        pb.relative_index = m;
        pb.size_parameter = kTwoPi * nh *
                            (p.size.kind == ParticleSize::Kind::kMonodisperse ? p.size.radius_um
                                                                               : p.size.median_radius_um) /
                            (wl * 1e-3);
        pb.sigma_s = number * c_sca;
        pb.sigma_a = number * c_abs;
        pb.g = c_sca > 0 ? g_num / c_sca : 0.0;
        band.sigma_s += pb.sigma_s;
        band.sigma_a += pb.sigma_a;
        band.populations.push_back(pb);
        if (!(pb.sigma_s > 0)) continue;  // m = 1: no scattering, no phase function

        // The size-averaged Mie phase function, weighted by each node's C_sca.
        std::vector<NodeOptics> scat;
        for (const auto& n : *nodes) {
          if (n.w * n.c_sca > 1e-8 * c_sca) scat.push_back(n);
        }
        auto source = [&](const std::vector<double>& mus, std::vector<double>* values) -> Status {
          values->assign(mus.size(), 0.0);
          for (const auto& n : scat) {
            auto ang = mie::ComputeAngular(m, n.x, mus);
            counter.Count(static_cast<long long>(mus.size()));
            if (!ang.ok()) return ang.status();
            const double w = n.w * n.c_sca / c_sca;
            for (size_t j = 0; j < mus.size(); ++j) (*values)[j] += w * ang->phase[j];
          }
          return Status::Ok();
        };
        TabulationOptions topt = options.tabulation;
        // Resolve the lobes (angular spacing ~ pi / x) from the start, at the scattering-weighted
        // mean x (size averaging smooths the lobes of the other sizes; refinement adds the rest).
        const double x_eff = x_num / c_sca;
        topt.initial_intervals = std::max(topt.initial_intervals,
                                          static_cast<int>(std::min(8.0 * x_eff, topt.max_nodes / 4.0)));
        auto table = TabulatedPhase::FromFunction(source, topt);
        if (!table.ok()) {
          return Status(table.status().code(),
                        f + ": phase function at " + Num(wl) + " nm: " + table.status().message());
        }
        ++out.stats.phase_tables;
        tables.push_back(std::move(*table));
        table_weights.push_back(pb.sigma_s);
      }
      if (tables.size() == 1) {
        band.phase = std::make_shared<TabulatedPhase>(std::move(tables[0]));
      } else if (tables.size() > 1) {
        std::vector<const TabulatedPhase*> ptrs;
        for (const auto& t : tables) ptrs.push_back(&t);
        auto mixed = TabulatedPhase::Mix(ptrs, table_weights);
        if (!mixed.ok()) return mixed.status();
        band.phase = std::make_shared<TabulatedPhase>(std::move(*mixed));
      } else {
        band.phase = std::make_shared<IsotropicPhase>();
      }
    }
    band.sigma_t = band.sigma_s + band.sigma_a;
    band.albedo = band.sigma_t > 0 ? band.sigma_s / band.sigma_t : 0.0;
    band.g = band.sigma_s > 0 ? band.phase->MeanCosine() : 0.0;
    out.bands.push_back(std::move(band));
  }
  return out;
}

}  // namespace weft
