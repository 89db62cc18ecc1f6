#include "core/medium/tabulated_phase.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/base/math.h"

namespace weft {
namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// mu = cos(theta) written so that 1 - mu and 1 + mu keep their digits near the poles.
double CosFromTheta(double theta) {
  if (theta <= 0.5 * kPi) return 1.0 - 2.0 * Sqr(std::sin(0.5 * theta));
  return -1.0 + 2.0 * Sqr(std::sin(0.5 * (kPi - theta)));
}

// Start grid: uniform in theta, plus geometric nodes towards both poles.
std::vector<double> StartGrid(const TabulationOptions& o) {
  std::vector<double> mus;
  const int n0 = o.initial_intervals;
  const double step = kPi / n0;
  for (int j = 0; j <= n0; ++j) mus.push_back(CosFromTheta(step * j));
  for (double t = step / 1.5; t >= o.min_theta; t /= 1.5) {
    mus.push_back(CosFromTheta(t));
    mus.push_back(CosFromTheta(kPi - t));
  }
  mus.push_back(-1.0);
  mus.push_back(1.0);
  std::sort(mus.begin(), mus.end());
  mus.erase(std::unique(mus.begin(), mus.end()), mus.end());
  return mus;
}

Status CheckValues(const std::vector<double>& mus, const std::vector<double>& values) {
  if (values.size() != mus.size()) {
    return Internal("phase source returned " + std::to_string(values.size()) + " values for " +
                    std::to_string(mus.size()) + " angles");
  }
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i]) || values[i] < 0) {
      return InvalidArgument("phase", "source value at mu = " + Num(mus[i]) +
                                          " must be finite and >= 0, got " + Num(values[i]));
    }
  }
  return Status::Ok();
}

}  // namespace

std::string TabulationReport::ToString() const {
  return "TabulationReport(nodes=" + std::to_string(nodes) + ", passes=" + std::to_string(passes) +
         ", evaluations=" + std::to_string(evaluations) + ", batches=" + std::to_string(batches) +
         ", source_integral=" + Num(source_integral) + ", estimated_error=" + Num(estimated_error) +
         ")";
}

StatusOr<TabulatedPhase> TabulatedPhase::FromSamples(std::vector<double> mus,
                                                     std::vector<double> values,
                                                     const std::string& field) {
  if (mus.size() < 2) return InvalidArgument(field + ".mu", "needs at least 2 nodes");
  if (values.size() != mus.size()) {
    return InvalidArgument(field + ".values", "must have as many entries as mu (" +
                                                  std::to_string(mus.size()) + "), got " +
                                                  std::to_string(values.size()));
  }
  if (mus.front() != -1.0 || mus.back() != 1.0) {
    return InvalidArgument(field + ".mu", "must run from exactly -1 to exactly 1");
  }
  for (size_t i = 1; i < mus.size(); ++i) {
    if (!(mus[i] > mus[i - 1])) {
      return InvalidArgument(field + ".mu[" + std::to_string(i) + "]",
                             "must be strictly increasing, got " + Num(mus[i]) + " after " +
                                 Num(mus[i - 1]));
    }
  }
  double sum = 0;
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i]) || values[i] < 0) {
      return InvalidArgument(field + ".values[" + std::to_string(i) + "]",
                             "must be finite and >= 0, got " + Num(values[i]));
    }
    sum += values[i];
  }
  if (!(sum > 0)) return InvalidArgument(field + ".values", "must not all be 0");
  TabulatedPhase t;
  t.mus_ = std::move(mus);
  t.values_ = std::move(values);
  t.Finish();
  return t;
}

void TabulatedPhase::Finish() {
  const size_t n = mus_.size();
  // Normalise: 2 pi * trapezoid integral (exact for the piecewise-linear interpolant).
  double integral = 0;
  for (size_t i = 0; i + 1 < n; ++i) {
    integral += 0.5 * (mus_[i + 1] - mus_[i]) * (values_[i] + values_[i + 1]);
  }
  integral *= kTwoPi;
  for (double& v : values_) v /= integral;
  // CDF over mu of the density q = 2 pi p, and 1 - g = integral of (1 - mu) q dmu.
  cdf_.assign(n, 0.0);
  double acc = 0, one_minus_g = 0;
  for (size_t i = 0; i + 1 < n; ++i) {
    const double h = mus_[i + 1] - mus_[i];
    const double qa = kTwoPi * values_[i], qb = kTwoPi * values_[i + 1];
    acc += 0.5 * h * (qa + qb);
    cdf_[i + 1] = acc;
    const double da = 1.0 - mus_[i], db = 1.0 - mus_[i + 1];
    one_minus_g += h / 6.0 * (qa * (2 * da + db) + qb * (da + 2 * db));
  }
  for (double& c : cdf_) c /= acc;  // acc is 1 up to round-off; make the last entry exactly 1
  cdf_.back() = 1.0;
  g_ = 1.0 - one_minus_g / acc;
  // Guide table with ~2 entries per interval.
  const size_t k = 2 * (n - 1);
  guide_.resize(k + 1);
  size_t i = 0;
  for (size_t j = 0; j <= k; ++j) {
    const double u = static_cast<double>(j) / static_cast<double>(k);
    while (i + 2 < n && cdf_[i + 1] <= u) ++i;
    guide_[j] = static_cast<unsigned>(i);
  }
}

double TabulatedPhase::Eval(double mu) const {
  if (!(mu >= -1.0 && mu <= 1.0)) return 0.0;
  size_t i = std::upper_bound(mus_.begin(), mus_.end(), mu) - mus_.begin();
  i = std::min(std::max<size_t>(i, 1), mus_.size() - 1) - 1;
  const double t = (mu - mus_[i]) / (mus_[i + 1] - mus_[i]);
  return values_[i] + (values_[i + 1] - values_[i]) * t;
}

double TabulatedPhase::Cdf(double mu) const {
  if (!(mu > -1.0)) return 0.0;
  if (mu >= 1.0) return 1.0;
  size_t i = std::upper_bound(mus_.begin(), mus_.end(), mu) - mus_.begin() - 1;
  const double h = mus_[i + 1] - mus_[i];
  const double s = mu - mus_[i];
  const double qa = kTwoPi * values_[i], qb = kTwoPi * values_[i + 1];
  return std::min(1.0, cdf_[i] + qa * s + (qb - qa) * s * s / (2 * h));
}

double TabulatedPhase::SampleCosTheta(double u) const {
  // The interval with cdf_[i] <= u < cdf_[i + 1] (never one of zero mass), searched forward from
  // the guide entry below u (guide_[j] is the interval holding j / K <= u).
  u = Clamp(u, 0.0, 1.0);
  const size_t k = guide_.size() - 1;
  size_t i = guide_[std::min(static_cast<size_t>(u * static_cast<double>(k)), k)];
  while (i > 0 && cdf_[i] > u) --i;  // only if rounding of u * K overshot
  while (i + 2 < cdf_.size() && cdf_[i + 1] <= u) ++i;
  const double h = mus_[i + 1] - mus_[i];
  const double qa = kTwoPi * values_[i], qb = kTwoPi * values_[i + 1];
  const double a = std::max(0.0, u - cdf_[i]);
  // Solve qa s + (qb - qa) s^2 / (2h) = a for s in [0, h], in the form that does not cancel
  // when qb ~ qa (s = a / qa) or qa = 0.
  const double disc = qa * qa + 2.0 * (qb - qa) * a / h;
  const double denom = qa + std::sqrt(std::max(0.0, disc));
  const double s = denom > 0 ? Clamp(2.0 * a / denom, 0.0, h) : 0.0;
  return std::min(mus_[i] + s, mus_[i + 1]);
}

std::string TabulatedPhase::ToString() const {
  return "TabulatedPhase(nodes=" + std::to_string(mus_.size()) + ", g=" + Num(g_) +
         ", p(1)=" + Num(values_.back()) + ", p(-1)=" + Num(values_.front()) + ")";
}

StatusOr<TabulatedPhase> TabulatedPhase::FromFunction(const PhaseBatchFunction& source,
                                                      const TabulationOptions& options,
                                                      TabulationReport* report) {
  if (!(options.tolerance > 0 && options.tolerance <= 0.1)) {
    return InvalidArgument("tabulation.tolerance", "must be in (0, 0.1], got " + Num(options.tolerance));
  }
  if (options.initial_intervals < 16) {
    return InvalidArgument("tabulation.initial_intervals",
                           "must be >= 16, got " + std::to_string(options.initial_intervals));
  }
  if (!(options.min_theta > 0 && options.min_theta <= 1e-2)) {
    return InvalidArgument("tabulation.min_theta", "must be in (0, 0.01], got " + Num(options.min_theta));
  }
  TabulationReport rep;
  auto evaluate = [&](const std::vector<double>& mus, std::vector<double>* values) -> Status {
    values->clear();
    ++rep.batches;
    rep.evaluations += static_cast<long long>(mus.size());
    WEFT_RETURN_IF_ERROR(source(mus, values));
    return CheckValues(mus, *values);
  };

  std::vector<double> mus = StartGrid(options), f;
  if (static_cast<int>(mus.size()) > options.max_nodes) {
    return ResourceExhausted("tabulation: the start grid (" + std::to_string(mus.size()) +
                             " nodes) exceeds max_nodes " + std::to_string(options.max_nodes));
  }
  WEFT_RETURN_IF_ERROR(evaluate(mus, &f));

  // Per interval [i, i+1]: whether its midpoint has been evaluated, and that value.
  std::vector<char> checked(mus.size() - 1, 0);
  std::vector<double> fmid(mus.size() - 1, 0.0);
  double total_err = 0, integral = 0;
  for (;;) {
    // Evaluate the midpoints not yet known, in one batch.
    std::vector<double> ask;
    std::vector<size_t> which;
    for (size_t i = 0; i + 1 < mus.size(); ++i) {
      if (!checked[i]) {
        ask.push_back(0.5 * (mus[i] + mus[i + 1]));
        which.push_back(i);
      }
    }
    if (!ask.empty()) {
      std::vector<double> got;
      WEFT_RETURN_IF_ERROR(evaluate(ask, &got));
      for (size_t j = 0; j < which.size(); ++j) {
        fmid[which[j]] = got[j];
        checked[which[j]] = 1;
      }
    }
    // Simpson minus trapezoid per interval: the trapezoid's error estimate.
    const size_t ni = mus.size() - 1;
    std::vector<double> err(ni);
    total_err = 0;
    integral = 0;
    for (size_t i = 0; i < ni; ++i) {
      const double h = mus[i + 1] - mus[i];
      const double lin = 0.5 * (f[i] + f[i + 1]);
      err[i] = kTwoPi * h * std::fabs(fmid[i] - lin) * (2.0 / 3.0);
      total_err += err[i];
      integral += kTwoPi * h * (f[i] + 4 * fmid[i] + f[i + 1]) / 6.0;
    }
    if (!(integral > 0)) return InvalidArgument("phase", "source integrates to 0 over the sphere");
    ++rep.passes;
    if (total_err <= options.tolerance * integral) break;

    // Split every interval above an equal share of the error budget (always the worst one).
    const double threshold = 0.5 * options.tolerance * integral / static_cast<double>(ni);
    const double worst = *std::max_element(err.begin(), err.end());
    std::vector<double> nmus, nf, nfmid;
    std::vector<char> nchecked;
    nmus.reserve(2 * mus.size());
    size_t splits = 0;
    for (size_t i = 0; i < ni; ++i) {
      nmus.push_back(mus[i]);
      nf.push_back(f[i]);
      const double mid = 0.5 * (mus[i] + mus[i + 1]);
      const bool splittable = mid > mus[i] && mid < mus[i + 1];
      if (splittable && (err[i] > threshold || err[i] == worst)) {
        ++splits;
        nmus.push_back(mid);
        nf.push_back(fmid[i]);
        nchecked.insert(nchecked.end(), {0, 0});
        nfmid.insert(nfmid.end(), {0.0, 0.0});
      } else {
        nchecked.push_back(1);
        nfmid.push_back(fmid[i]);
      }
    }
    nmus.push_back(mus.back());
    nf.push_back(f.back());
    if (splits == 0) {
      return ResourceExhausted("tabulation: intervals at double resolution still miss the tolerance (" +
                               Num(total_err / integral) + " > " + Num(options.tolerance) + ")");
    }
    if (static_cast<int>(nmus.size() + nmus.size() - 1) > options.max_nodes) {
      return ResourceExhausted("tabulation: reaching tolerance " + Num(options.tolerance) +
                               " needs more than max_nodes " + std::to_string(options.max_nodes) +
                               " nodes (estimated error now " + Num(total_err / integral) + ")");
    }
    mus.swap(nmus);
    f.swap(nf);
    fmid.swap(nfmid);
    checked.swap(nchecked);
  }

  // The table: every node plus every evaluated midpoint (more accurate than the estimate says).
  std::vector<double> tmus, tvals;
  tmus.reserve(2 * mus.size());
  for (size_t i = 0; i + 1 < mus.size(); ++i) {
    tmus.push_back(mus[i]);
    tvals.push_back(f[i]);
    const double mid = 0.5 * (mus[i] + mus[i + 1]);
    if (mid > mus[i] && mid < mus[i + 1]) {
      tmus.push_back(mid);
      tvals.push_back(fmid[i]);
    }
  }
  tmus.push_back(mus.back());
  tvals.push_back(f.back());
  auto table = FromSamples(std::move(tmus), std::move(tvals), "phase");
  if (!table.ok()) return table.status();
  rep.nodes = static_cast<int>(table->size());
  rep.source_integral = integral;
  rep.estimated_error = total_err / integral;
  if (report) *report = rep;
  return table;
}

StatusOr<TabulatedPhase> TabulatedPhase::Mix(const std::vector<const TabulatedPhase*>& components,
                                             const std::vector<double>& weights) {
  if (components.empty() || components.size() != weights.size()) {
    return InvalidArgument("phase.mix", "needs one weight per component and at least one component");
  }
  std::vector<double> mus;
  double wsum = 0;
  for (size_t i = 0; i < components.size(); ++i) {
    if (!components[i]) return InvalidArgument("phase.mix", "null component");
    if (!std::isfinite(weights[i]) || weights[i] < 0) {
      return InvalidArgument("phase.mix.weights[" + std::to_string(i) + "]",
                             "must be finite and >= 0, got " + Num(weights[i]));
    }
    wsum += weights[i];
    mus.insert(mus.end(), components[i]->mus_.begin(), components[i]->mus_.end());
  }
  if (!(wsum > 0)) return InvalidArgument("phase.mix.weights", "must not all be 0");
  std::sort(mus.begin(), mus.end());
  mus.erase(std::unique(mus.begin(), mus.end()), mus.end());
  std::vector<double> values(mus.size(), 0.0);
  for (size_t i = 0; i < components.size(); ++i) {
    if (weights[i] == 0) continue;
    const double w = weights[i] / wsum;
    for (size_t j = 0; j < mus.size(); ++j) values[j] += w * components[i]->Eval(mus[j]);
  }
  return FromSamples(std::move(mus), std::move(values), "phase.mix");
}

StatusOr<TabulatedPhase> TabulatedPhase::FromScalarFunction(const std::function<double(double)>& source,
                                                            const TabulationOptions& options,
                                                            TabulationReport* report) {
  return FromFunction(
      [&source](const std::vector<double>& mus, std::vector<double>* values) {
        values->resize(mus.size());
        for (size_t i = 0; i < mus.size(); ++i) (*values)[i] = source(mus[i]);
        return Status::Ok();
      },
      options, report);
}

}  // namespace weft
