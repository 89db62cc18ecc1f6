#include "tests/fuzz/fuzz_checks.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "core/medium/medium.h"
#include "core/mie/mie.h"
#include "core/spectral/spectrum.h"
#include "core/thread/thread_job.h"
#include "core/thread/tracer.h"
#include "proto/convert/medium_convert.h"
#include "proto/convert/thread_convert.h"

namespace weft::fuzz {
namespace {

std::string Num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

Status Broken(const std::string& what) { return Internal("fuzz property broken: " + what); }

}  // namespace

Status CheckRejection(const Status& st, const std::string& stage) {
  if (st.code() != StatusCode::kInvalidArgument && st.code() != StatusCode::kResourceExhausted)
    return Broken(stage + " rejected with an unexpected code: " + st.ToString());
  const std::string& m = st.message();
  if (m.find('\n') != std::string::npos || m.find('\r') != std::string::npos)
    return Broken(stage + " error is not one line: " + m);
  if (st.code() == StatusCode::kInvalidArgument) {
    // The field is a JSON path; it may echo a user's key verbatim (spaces included: the fuzzer
    // found {"dir   ect": ...} -> "medium.dir   ect: unknown field"), so only its start is checked.
    const size_t colon = m.find(": ");
    const char c0 = m.empty() ? ' ' : m[0];
    const bool starts_like_a_path = (c0 >= 'a' && c0 <= 'z') || (c0 >= 'A' && c0 <= 'Z') || c0 == '_';
    if (colon == 0 || colon == std::string::npos || !starts_like_a_path || colon + 2 >= m.size())
      return Broken(stage + " error does not name a field ('field: why'): " + m);
  }
  return Status::Ok();
}

namespace {

bool FiniteNonNeg(double v) { return std::isfinite(v) && v >= 0; }

Status CheckPhase(const PhaseFunction& p, const std::string& where) {
  for (double mu : {-1.0, -0.5, 0.0, 0.3, 0.9, 0.999, 1.0}) {
    const double v = p.Eval(mu);
    if (!FiniteNonNeg(v)) return Broken(where + ": phase(" + Num(mu) + ") = " + Num(v));
  }
  for (double u : {0.0, 1e-12, 0.25, 0.5, 0.75, 0.999999, std::nextafter(1.0, 0.0)}) {
    const double mu = p.SampleCosTheta(u);
    if (!(mu >= -1 && mu <= 1)) return Broken(where + ": sampled cos theta " + Num(mu) + " at u = " + Num(u));
  }
  const double g = p.MeanCosine();
  if (!(g >= -1 && g <= 1)) return Broken(where + ": mean cosine " + Num(g));
  return Status::Ok();
}

Status CheckBandOptics(const MediumOptics& optics, const std::string& where) {
  if (optics.bands.empty()) return Broken(where + ": no bands");
  for (size_t i = 0; i < optics.bands.size(); ++i) {
    const BandOptics& b = optics.bands[i];
    const std::string f = where + ".bands[" + std::to_string(i) + "]";
    if (!(std::isfinite(b.wavelength_nm) && b.wavelength_nm >= 300 && b.wavelength_nm <= 1000))
      return Broken(f + ": wavelength " + Num(b.wavelength_nm));
    if (!FiniteNonNeg(b.sigma_s) || !FiniteNonNeg(b.sigma_a) || !FiniteNonNeg(b.sigma_t))
      return Broken(f + ": " + b.ToString());
    if (!(b.albedo >= 0 && b.albedo <= 1) || !(b.g >= -1 && b.g <= 1)) return Broken(f + ": " + b.ToString());
    if (!b.phase) return Broken(f + ": null phase function");
    WEFT_RETURN_IF_ERROR(CheckPhase(*b.phase, f));
    const double mfp = b.MeanFreePath();
    if (!(mfp > 0)) return Broken(f + ": mean free path " + Num(mfp));
  }
  return Status::Ok();
}

Status CheckThreadJob(const convert::ConvertedThreadJob& c) {
  const thread::ThreadJob& job = c.job;
  const Status v = job.Validate();
  if (!v.ok()) return Broken("accepted job fails ThreadJob::Validate: " + v.ToString());
  const thread::ThreadModel& m = job.model;
  if (!(std::isfinite(m.radius_um) && m.radius_um > 0)) return Broken("radius " + Num(m.radius_um));
  if (!(m.n_host >= 1 && m.n_host <= 4)) return Broken("n_host " + Num(m.n_host));
  for (size_t i = 0; i < m.bands.size(); ++i) {
    const thread::ThreadBand& b = m.bands[i];
    const std::string f = "job.bands[" + std::to_string(i) + "]";
    if (!FiniteNonNeg(b.sigma_s) || !FiniteNonNeg(b.sigma_a) || !FiniteNonNeg(b.sigma_t()))
      return Broken(f + ": sigma_s " + Num(b.sigma_s) + " sigma_a " + Num(b.sigma_a));
    // Optical radius R sigma_t must be finite, or the tracer's free paths are meaningless.
    if (!std::isfinite(m.radius_um * b.sigma_t())) return Broken(f + ": optical radius overflows");
    if (b.phase) WEFT_RETURN_IF_ERROR(CheckPhase(*b.phase, f));
  }
  if (!(m.surface.roughness >= 1e-4 && m.surface.roughness <= 1)) return Broken("roughness");
  if (!(m.surface.index >= 1 && m.surface.index <= 4)) return Broken("surface index");
  for (const Vec3& w : job.effects.incident_directions)
    if (!IsFinite(w) || std::abs(Length(w) - 1) > 1e-9) return Broken("incident direction not unit");
  if (!(job.accuracy.target_error >= 0 && job.accuracy.target_error < 1)) return Broken("target_error");
  if (!(job.accuracy.time_budget_s >= 0 && std::isfinite(job.accuracy.time_budget_s)))
    return Broken("time_budget_s");
  WEFT_RETURN_IF_ERROR(CheckBandOptics(c.optics, "optics"));
  // The tracer must accept every validated model (its phase tables are built here).
  for (auto order : {thread::VolumeOrder::kMultiple}) {
    auto tracer = thread::ThreadTracer::Create(m, order);
    if (!tracer.ok()) return Broken("validated model rejected by ThreadTracer::Create: " + tracer.status().ToString());
    const auto& table = tracer->phase_table();
    for (size_t b = 0; b < table.bands(); ++b) {
      for (double mu : {-1.0, 0.0, 0.5, 1.0}) {
        const double p = table.Eval(b, mu);
        if (!FiniteNonNeg(p)) return Broken("spectral phase table value " + Num(p));
      }
      for (double u : {0.0, 0.5, std::nextafter(1.0, 0.0)}) {
        const double mu = table.Sample(b, u);
        if (!(mu >= -1 && mu <= 1)) return Broken("spectral phase table sample " + Num(mu));
      }
    }
  }
  return Status::Ok();
}

Status CheckMedium(const std::string& json) {
  auto doc = convert::ParseMediumJson(json);
  if (!doc.ok()) return CheckRejection(doc.status(), "ParseMediumJson");
  auto medium = convert::MediumFromProto(doc->medium);
  if (!medium.ok()) return CheckRejection(medium.status(), "MediumFromProto");
  SpectralGrid grid;
  if (doc->wavelengths_nm) {
    auto g = SpectralGrid::FromWavelengths(*doc->wavelengths_nm, "spectral_grid.wavelengths_nm");
    if (!g.ok()) return CheckRejection(g.status(), "SpectralGrid");
    grid = *g;
  }
  auto optics = ComputeMediumOptics(*medium, grid);
  if (!optics.ok()) return CheckRejection(optics.status(), "ComputeMediumOptics");
  return CheckBandOptics(*optics, "medium optics");
}

}  // namespace

Status CheckSpecInput(std::string_view data) {
  if (data.size() > kMaxSpecBytes) return Status::Ok();
  const std::string json(data);
  auto spec = convert::ParseJobSpecJson(json);
  if (!spec.ok()) {
    WEFT_RETURN_IF_ERROR(CheckRejection(spec.status(), "ParseJobSpecJson"));
    return CheckMedium(json);
  }
  auto job = convert::ThreadJobFromProto(*spec);
  if (!job.ok()) return CheckRejection(job.status(), "ThreadJobFromProto");
  return CheckThreadJob(*job);
}

Status CheckMieInput(std::string_view data) {
  const std::string text(data.substr(0, 512));
  std::vector<double> v;
  const char* p = text.c_str();
  while (v.size() < 11) {
    char* end = nullptr;
    const double d = std::strtod(p, &end);
    if (end == p) break;
    v.push_back(d);
    p = end;
  }
  if (v.size() < 3) return Status::Ok();
  const std::complex<double> m(v[0], v[1]);
  const double x = v[2];
  std::vector<double> mus;
  for (size_t i = 3; i < v.size(); ++i) mus.push_back(std::isfinite(v[i]) ? std::clamp(v[i], -1.0, 1.0) : 0.0);
  mus.push_back(1.0);  // forward direction for the optical theorem
  const std::string in = "m=" + Num(v[0]) + "+" + Num(v[1]) + "i x=" + Num(x);

  const Status valid = mie::ValidateMieInput(m, x);
  auto r = mie::ComputeAngular(m, x, mus);
  if (!r.ok()) {
    if (valid.ok()) return Broken(in + ": valid input failed: " + r.status().ToString());
    return CheckRejection(r.status(), "mie::ComputeAngular");
  }
  if (!valid.ok()) return Broken(in + ": computed although ValidateMieInput says " + valid.ToString());
  return CheckMieOutput(m, x, mus, *r);
}

Status CheckMieOutput(std::complex<double> m, double x, const std::vector<double>& mus,
                      const mie::MieAngular& r) {
  const std::string in = "m=" + Num(m.real()) + "+" + Num(m.imag()) + "i x=" + Num(x);
  const mie::MieResult& q = r.result;
  const std::string s = in + ": " + q.ToString();
  if (!FiniteNonNeg(q.qsca) || !FiniteNonNeg(q.qabs) || !FiniteNonNeg(q.qext) || !FiniteNonNeg(q.qback))
    return Broken(s + ": an efficiency is negative or not finite");
  if (q.qsca > q.qext) return Broken(s + ": Q_sca > Q_ext");
  if (m.imag() == 0 && q.qabs != 0) return Broken(s + ": Q_abs != 0 for k = 0");
  if (!(std::abs(q.g) <= 1)) return Broken(s + ": |g| > 1");
  if (q.terms <= 0) return Broken(s + ": no terms");
  if (r.amplitudes.size() != mus.size() || r.phase.size() != mus.size()) return Broken(s + ": sizes");
  for (size_t i = 0; i < mus.size(); ++i) {
    const auto& a = r.amplitudes[i];
    if (!std::isfinite(a.s1.real()) || !std::isfinite(a.s1.imag()) || !std::isfinite(a.s2.real()) ||
        !std::isfinite(a.s2.imag()))
      return Broken(s + ": S1/S2 not finite at mu=" + Num(mus[i]));
    if (!FiniteNonNeg(r.phase[i])) return Broken(s + ": phase(" + Num(mus[i]) + ") = " + Num(r.phase[i]));
  }
  // Optical theorem (Bohren & Huffman 1983, eq. 4.76): Q_ext = 4 Re S(0) / x^2, with S1(0) = S2(0).
  // Both sides come from the same coefficients by different sums, so they agree to rounding except
  // where the header states reduced accuracy (|m - 1| small); checked only away from there.
  const double m1 = std::abs(m - 1.0);
  if (m1 > 1e-3 && q.qext > 1e-250) {
    const double qext_s0 = 4.0 * r.amplitudes.back().s1.real() / (x * x);
    if (!(std::abs(qext_s0 - q.qext) <= 1e-6 * q.qext))
      return Broken(s + ": optical theorem: 4 Re S(0) / x^2 = " + Num(qext_s0));
  }
  return Status::Ok();
}

}  // namespace weft::fuzz
