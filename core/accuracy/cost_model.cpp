#include "core/accuracy/cost_model.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace weft::accuracy {
namespace {

std::string Fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}

}  // namespace

std::string RunSample::ToString() const {
  return Fmt("RunSample{photons=%.0f, seconds=%.4g, error=%.4g}", photons, seconds, error);
}
std::string LineFit::ToString() const {
  return Fmt("LineFit{intercept=%.6g, slope=%.6g, points=%.0f}", intercept, slope, points);
}
std::string PowerFit::ToString() const {
  return Fmt("PowerFit{constant=%.6g, exponent=%.4f, points=%.0f}", constant, exponent, points);
}
std::string CostModel::ToString() const {
  return Fmt("CostModel{C=%.6g, setup_s=%.4g, seconds_per_photon=%.4g, threads=%.0f}", error_constant, setup_s,
             seconds_per_photon, threads) +
         Fmt(" slope %.3f", fitted_exponent);
}
std::string Prediction::ToString() const {
  return Fmt("Prediction{target=%.4g, photons=%.4g, seconds=%.4g, workers=%.0f}", target_error, photons, seconds,
             workers);
}

StatusOr<LineFit> FitLine(const std::vector<double>& xs, const std::vector<double>& ys) {
  if (xs.size() != ys.size()) return InvalidArgument("samples", "x and y differ in length");
  const size_t n = xs.size();
  if (n < 2) return InvalidArgument("samples", "a line needs at least 2 points, got " + std::to_string(n));
  double mx = 0, my = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(xs[i]) || !std::isfinite(ys[i])) return InvalidArgument("samples", "non-finite point");
    mx += xs[i];
    my += ys[i];
  }
  mx /= n;
  my /= n;
  double sxx = 0, sxy = 0;
  for (size_t i = 0; i < n; ++i) {
    sxx += (xs[i] - mx) * (xs[i] - mx);
    sxy += (xs[i] - mx) * (ys[i] - my);
  }
  if (!(sxx > 0)) return InvalidArgument("samples", "a line needs at least 2 distinct x");
  LineFit f;
  f.slope = sxy / sxx;
  f.intercept = my - f.slope * mx;
  f.points = static_cast<int>(n);
  return f;
}

StatusOr<PowerFit> FitPowerLaw(const std::vector<double>& xs, const std::vector<double>& ys) {
  if (xs.size() != ys.size()) return InvalidArgument("samples", "x and y differ in length");
  std::vector<double> lx, ly;
  for (size_t i = 0; i < xs.size(); ++i)
    if (xs[i] > 0 && ys[i] > 0 && std::isfinite(xs[i]) && std::isfinite(ys[i])) {
      lx.push_back(std::log(xs[i]));
      ly.push_back(std::log(ys[i]));
    }
  auto l = FitLine(lx, ly);
  if (!l.ok()) return l.status();
  PowerFit p;
  p.constant = std::exp(l->intercept);
  p.exponent = l->slope;
  p.points = l->points;
  return p;
}

StatusOr<double> FitInverseSqrt(const std::vector<double>& xs, const std::vector<double>& ys) {
  if (xs.size() != ys.size()) return InvalidArgument("samples", "x and y differ in length");
  double num = 0, den = 0;
  for (size_t i = 0; i < xs.size(); ++i) {
    if (!(xs[i] > 0 && ys[i] > 0 && std::isfinite(xs[i]) && std::isfinite(ys[i]))) continue;
    num += xs[i] * ys[i] * std::sqrt(xs[i]);
    den += xs[i];
  }
  if (!(den > 0)) return InvalidArgument("samples", "no point with x > 0 and y > 0");
  return num / den;
}

bool CostModel::PreAsymptotic() const { return fitted_exponent < 0 ? fitted_exponent > kPreAsymptoticSlope : false; }

double CostModel::PhotonsFor(double target_error) const {
  if (!(target_error > 0)) return 0;
  return std::max(1.0, (error_constant / target_error) * (error_constant / target_error));
}

double CostModel::PhotonsUpperFor(double target_error) const {
  if (!PreAsymptotic() || !(fitted_constant > 0) || !(target_error > 0)) return PhotonsFor(target_error);
  const double n = std::pow(fitted_constant / target_error, -1.0 / fitted_exponent);
  return std::max(PhotonsFor(target_error), std::min(n, 1e30));
}

double CostModel::ErrorAt(double photons) const {
  return photons > 0 ? error_constant / std::sqrt(photons) : 0.0;
}

double CostModel::SecondsFor(double photons, int workers, double photons_per_task) const {
  const double w = std::max(1, workers);
  const double per_worker_photon = seconds_per_photon * std::max(1, threads);  // one thread's cost
  if (photons_per_task > 0) {
    // Every task is a run of its own (set-up included); a round of `workers` tasks side by side
    // costs one task, and a job smaller than a task costs its photons.
    const double tasks = std::ceil(photons / photons_per_task);
    const double rounds = std::ceil(tasks / w);
    return rounds * setup_s + per_worker_photon * std::min(photons, rounds * photons_per_task);
  }
  return setup_s + per_worker_photon * photons / w;
}

StatusOr<CostModel> FitCostModel(const std::vector<RunSample>& samples, int threads) {
  if (threads < 1) return InvalidArgument("threads", "must be >= 1");
  std::vector<double> n, t;
  std::vector<const RunSample*> with_error;
  for (const RunSample& s : samples) {
    if (!(s.photons > 0) || !std::isfinite(s.seconds)) continue;
    n.push_back(s.photons);
    t.push_back(s.seconds);
    if (s.error > 0 && std::isfinite(s.error)) with_error.push_back(&s);
  }
  if (with_error.empty()) return InvalidArgument("pilot", "no error estimate yet (no photon reached the table)");
  auto line = FitLine(n, t);
  if (!line.ok())
    return InvalidArgument("pilot", "needs at least 2 rounds with different photon counts to fit the time; got " +
                                        std::to_string(n.size()));
  CostModel m;
  m.threads = threads;
  m.seconds_per_photon = line->slope;
  m.setup_s = std::max(0.0, line->intercept);
  if (!(m.seconds_per_photon > 0)) {
    // Noise (or a clock step) made the slope non-positive: fall back to the mean rate of the run.
    const double tn = t.back(), nn = n.back();
    m.seconds_per_photon = tn / nn;
    m.setup_s = 0;
  }
  std::vector<double> ex, ey;
  for (size_t i = with_error.size() / 2; i < with_error.size(); ++i) {
    ex.push_back(with_error[i]->photons);
    ey.push_back(with_error[i]->error);
  }
  auto c = FitInverseSqrt(ex, ey);
  if (!c.ok()) return InvalidArgument("pilot", c.status().message());
  m.error_constant = *c;
  if (auto p = FitPowerLaw(ex, ey); p.ok()) {
    m.fitted_exponent = p->exponent;
    m.fitted_constant = p->constant;
  }
  return m;
}

Prediction Predict(const CostModel& model, double target_error, int workers, double photons_per_task) {
  Prediction p;
  p.target_error = target_error;
  p.workers = std::max(1, workers);
  p.photons = model.PhotonsFor(target_error);
  p.seconds = model.SecondsFor(p.photons, p.workers, photons_per_task);
  p.photons_upper = model.PhotonsUpperFor(target_error);
  p.seconds_upper = model.SecondsFor(p.photons_upper, p.workers, photons_per_task);
  return p;
}

double EtaSeconds(const EtaInput& in) {
  if (in.photons_done == 0 || !(in.elapsed_s > 0)) return 0;
  const double done = static_cast<double>(in.photons_done);
  double goal = static_cast<double>(std::max(in.photons_budget, in.photons_done));
  if (in.target_error > 0 && in.error > 0) {
    // error ~ C / sqrt(N), C from the current state.
    CostModel m;
    const double n_err = static_cast<double>(in.error_photons > 0 ? in.error_photons : in.photons_done);
    m.error_constant = in.error * std::sqrt(n_err);
    goal = std::min(goal, std::max(done, m.PhotonsFor(in.target_error)));
  }
  double eta = (goal - done) * (in.elapsed_s / done);
  if (in.time_budget_s > 0) eta = std::min(eta, std::max(0.0, in.time_budget_s - in.elapsed_s));
  return std::max(0.0, eta);
}

}  // namespace weft::accuracy
