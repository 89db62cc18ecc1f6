// Where the cotton example's error comes from (bench/README.md, "thread"): runs
// examples/cotton-thread.json (or the file given) and prints the energy-weighted relative error of
// the volume part, sqrt(sum w (se/f)^2) with w = f Omega_perp / sum f Omega_perp, broken down by
// theta_in, theta_out and band: each row's share of the error^2 numerator and of the energy.
//
//   cotton_breakdown [--photons N] [--threads T] [--forced M] [--spec FILE] [--no-fold] [--weights]
//                    [--tally-roulette T] [--plain] [--seed S] [--pilot P] [--iid]
// --plain: the beam estimator's plain sampling (ThreadJob::beam_importance = false), for before/after.
// --pilot P: ThreadJob::hero_pilot (photons of the hero-weight pilot; 0: uniform heroes).
// --iid: independent forced-exit directions (ThreadJob::forced_lattice = false) instead of the lattice.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/base/math.h"
#include "core/optics/fresnel.h"
#include "core/thread/thread_job.h"
#include "proto/convert/thread_convert.h"

namespace {

// --weights: the distribution of the tallies' weights (largest band weight of each exit record,
// one photon in a beam of inclination alpha ~ sin^2, as in the beam estimator): count and share of
// the sum of squares per decade, and the per-photon effective number of records
// (sum w)^2 / sum w^2.
void WeightHistogram(const weft::thread::ThreadJob& job, long long photons) {
  using namespace weft;
  auto tr = thread::ThreadTracer::Create(job.model, thread::VolumeOrder::kMultiple);
  if (!tr.ok()) std::exit(1);
  const size_t K = job.model.bands.size();
  std::vector<double> scratch(6 * K), absorbed(K);
  thread::TraceCounters counters;
  Rng rng(7, 0, 0);
  std::vector<double> cnt(12), sq(12), sum(12);
  double neff = 0, total_sq = 0;
  const double R = job.model.radius_um;
  for (long long p = 0; p < photons; ++p) {
    double alpha;
    do alpha = kPi * rng.Uniform(); while (rng.Uniform() > Sqr(std::sin(alpha)));
    const Vec3 wi(std::sin(alpha), 0, std::cos(alpha));
    const double b = R * (2 * rng.Uniform() - 1), x0 = std::sqrt(std::max(0.0, R * R - b * b));
    const Vec3 n(x0 / R, b / R, 0);
    const double ci = Dot(wi, n), F = FresnelDielectric(ci, job.model.n_host);
    Vec3 d;
    if (!(ci > 0) || !Refract(wi, n, job.model.n_host, &d)) continue;
    double s1 = 0, s2 = 0;
    tr->Trace(x0, b, Normalize(d), 1 - F, rng, scratch.data(), absorbed.data(), &counters,
              [&](double, const Vec3&, const double* w, int) {
                double m = 0;
                for (size_t k = 0; k < K; ++k) m = std::max(m, w[k]);
                const int dec = std::min(11, std::max(0, static_cast<int>(-std::floor(std::log10(m + 1e-300)))));
                cnt[dec] += 1; sq[dec] += m * m; sum[dec] += m;
                s1 += m; s2 += m * m;
              },
              job.forced_exits);
    if (s2 > 0) neff += s1 * s1 / s2;
  }
  for (double v : sq) total_sq += v;
  double total_n = 0, total_s = 0;
  for (size_t i = 0; i < cnt.size(); ++i) total_n += cnt[i], total_s += sum[i];
  std::printf("forced exits %d: %.1f records/photon, effective (sum w)^2/sum w^2 per photon %.2f\n",
              job.forced_exits, total_n / photons, neff / photons);
  std::printf("  max band weight in [1e-(d+1), 1e-d): d, share of records, of sum w, of sum w^2\n");
  for (size_t i = 0; i < cnt.size(); ++i)
    if (cnt[i] > 0)
      std::printf("  %2zu %8.2f%% %8.2f%% %8.3f%%\n", i, 100 * cnt[i] / total_n, 100 * sum[i] / total_s,
                  100 * sq[i] / total_sq);
}

double CpuSeconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

void PrintRows(const char* title, const std::vector<double>& num, const std::vector<double>& den,
               double num_all, double den_all, double step, const char* unit) {
  std::printf("%s\n  %-10s %10s %10s %10s\n", title, unit, "err2 share", "energy", "rel.err");
  for (size_t i = 0; i < num.size(); ++i) {
    if (den[i] <= 0) continue;
    std::printf("  %-10.0f %9.1f%% %9.1f%% %9.1f%%\n", step * static_cast<double>(i), 100 * num[i] / num_all,
                100 * den[i] / den_all, 100 * std::sqrt(num[i] / den[i]));
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string spec_path = std::string(WEFT_SOURCE_DIR) + "/examples/cotton-thread.json";
  long long photons = 200000;
  int threads = 2, forced = -1;
  long long pilot = -1;
  bool fold = true, weights = false, plain = false, iid = false;
  double roulette = -1;
  long long seed = -1;
  for (int i = 1; i < argc; ++i) {
    auto next = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", argv[i]);
        std::exit(2);
      }
      return argv[++i];
    };
    if (!std::strcmp(argv[i], "--photons")) photons = std::atoll(next());
    else if (!std::strcmp(argv[i], "--threads")) threads = std::atoi(next());
    else if (!std::strcmp(argv[i], "--forced")) forced = std::atoi(next());
    else if (!std::strcmp(argv[i], "--pilot")) pilot = std::atoll(next());
    else if (!std::strcmp(argv[i], "--spec")) spec_path = next();
    else if (!std::strcmp(argv[i], "--no-fold")) fold = false;
    else if (!std::strcmp(argv[i], "--weights")) weights = true;
    else if (!std::strcmp(argv[i], "--plain")) plain = true;
    else if (!std::strcmp(argv[i], "--iid")) iid = true;
    else if (!std::strcmp(argv[i], "--seed")) seed = std::atoll(next());
    else if (!std::strcmp(argv[i], "--tally-roulette")) roulette = std::atof(next());
    else {
      std::fprintf(stderr, "unknown argument %s\n", argv[i]);
      return 2;
    }
  }
  std::ifstream in(spec_path);
  std::stringstream buf;
  buf << in.rdbuf();
  auto spec = weft::convert::ParseJobSpecJson(buf.str());
  if (!spec.ok()) {
    std::fprintf(stderr, "%s\n", spec.status().ToString().c_str());
    return 2;
  }
  auto conv = weft::convert::ThreadJobFromProto(*spec);
  if (!conv.ok()) {
    std::fprintf(stderr, "%s\n", conv.status().ToString().c_str());
    return 2;
  }
  weft::thread::ThreadJob job = conv->job;
  job.threads = threads;
  job.accuracy.photons = static_cast<uint64_t>(photons);
  job.fold_symmetries = fold;
  job.beam_importance = !plain;
  if (seed >= 0) job.seed = static_cast<uint64_t>(seed);
  if (forced >= 0) job.forced_exits = forced;
  if (roulette >= 0) job.tally_roulette = roulette;
  if (iid) job.forced_lattice = false;
  if (weights) {
    WeightHistogram(job, photons);
    return 0;
  }
  if (pilot >= 0) job.hero_pilot = static_cast<int>(pilot);
  const double cpu0 = CpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  auto r = weft::thread::RunThreadJob(job);
  if (!r.ok()) {
    std::fprintf(stderr, "%s\n", r.status().ToString().c_str());
    return 1;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = CpuSeconds() - cpu0;
  const weft::BrdfGrid& g = r->grid;
  const size_t K = r->bands(), nti = g.theta_in.bins(), npi = g.phi_in.bins(), nto = g.theta_out.bins(),
               npo = g.phi_out.bins();
  std::vector<double> n_ti(nti), d_ti(nti), n_to(nto), d_to(nto), n_b(K), d_b(K), n_a(9), d_a(9);
  double num = 0, den = 0, num_sa = 0, den_sa = 0;  // _sa: each cell also weighted by Omega_in
  size_t nonzero = 0;
  // Records (photon, cell) of a cell's orbit under the folding (cell_tallies: canonical cells only);
  // the error^2 by decade of that count shows how much of it comes from cells with few records,
  // whose error estimates are still pre-asymptotic.
  auto image = [](size_t j, size_t n, int m) {
    return m == 1 ? n - 1 - j : m == 2 ? (n / 2 + n - 1 - j) % n : m == 3 ? (j + n / 2) % n : j;
  };
  auto orbit_records = [&](size_t ti, size_t pi, size_t to, size_t po) {
    uint64_t n = 0;
    for (int m = 0; m < (fold ? 4 : 1); ++m) {
      const size_t c = ((ti * npi + image(pi, npi, m)) * nto + to) * npo + image(po, npo, m);
      if (c < r->cell_tallies.size()) n += r->cell_tallies[c];
    }
    return n;
  };
  std::vector<double> n_rec(8), d_rec(8);
  for (size_t ti = 0; ti < nti; ++ti)
    for (size_t pi = 0; pi < npi; ++pi) {
      // Inclination of the light to the axis at the incident cell's centre, folded to
      // [0, 90] deg: cos alpha = |wi.x| = |sin theta cos phi|.
      const double tc = 0.5 * (g.theta_in.edges()[ti] + g.theta_in.edges()[ti + 1]);
      const double pc = 0.5 * (g.phi_in.edges()[pi] + g.phi_in.edges()[pi + 1]);
      const double al = std::acos(std::min(1.0, std::abs(std::sin(tc) * std::cos(pc)))) * 180 / weft::kPi;
      const size_t ia = std::min<size_t>(8, static_cast<size_t>(al / 10));
      const double omega_in = (std::cos(g.theta_in.edges()[ti]) - std::cos(g.theta_in.edges()[ti + 1])) *
                              (g.phi_in.edges()[pi + 1] - g.phi_in.edges()[pi]);
      for (size_t to = 0; to < nto; ++to)
        for (size_t po = 0; po < npo; ++po) {
          const double t0e = g.theta_out.edges()[to], t1e = g.theta_out.edges()[to + 1];
          const double dp = g.phi_out.edges()[po + 1] - g.phi_out.edges()[po];
          const double proj = 0.5 * (std::sin(t1e) * std::sin(t1e) - std::sin(t0e) * std::sin(t0e)) * dp;
          const size_t i0 = r->Index(ti, pi, to, po, 0);
          const uint64_t recs = orbit_records(ti, pi, to, po);
          const size_t dec = std::min<size_t>(7, recs == 0 ? 0 : static_cast<size_t>(std::log10(static_cast<double>(recs))));
          for (size_t k = 0; k < K; ++k) {
            const double f = r->volume[i0 + k], s = r->volume_se[i0 + k];
            if (!(f > 0)) continue;
            ++nonzero;
            const double a = proj * s * s / f, e = proj * f;
            num += a; den += e;
            num_sa += omega_in * a; den_sa += omega_in * e;
            n_ti[ti] += a; d_ti[ti] += e;
            n_to[to] += a; d_to[to] += e;
            n_b[k] += a; d_b[k] += e;
            n_a[ia] += a; d_a[ia] += e;
            n_rec[dec] += a; d_rec[dec] += e;
          }
        }
    }
  std::printf("photons %llu  threads %d  hero_pilot %d  forced_exits %d  tally_roulette %g  lattice %d  fold %d  importance %d  wall %.1f s  "
              "cpu %.1f s\n",
              static_cast<unsigned long long>(r->photons_launched), threads, job.hero_pilot, job.forced_exits, job.tally_roulette,
              job.forced_lattice ? 1 : 0, fold ? 1 : 0, job.beam_importance ? 1 : 0, wall, cpu);
  std::printf("error volume %.4f  total %.4f  (recomputed %.4f)  cells*bands with f > 0: %zu of %zu\n",
              r->volume_error, r->total_error, std::sqrt(num / den), nonzero, r->volume.size());
  // FNV-1a of the volume table's and errors' bits: same hash = bit-identical tables (before/after
  // checks of changes meant to keep the arithmetic).
  uint64_t hash = 1469598103934665603ull;
  for (const std::vector<double>* v : {&r->volume, &r->volume_se}) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(v->data());
    for (size_t i = 0; i < v->size() * sizeof(double); ++i) hash = (hash ^ bytes[i]) * 1099511628211ull;
  }
  std::printf("extra (not the metric): solid-angle-weighted error, w = f Omega_perp Omega_in / sum, %.4f\n",
              std::sqrt(num_sa / den_sa));
  std::printf("table hash %016llx\n", static_cast<unsigned long long>(hash));
  std::printf("collisions/photon %.2f  exits/photon %.2f  forced directions/photon %.1f  collisions "
              "without forced work %.1f %%\n",
              static_cast<double>(r->counters.collisions) / r->photons_launched,
              static_cast<double>(r->counters.exits) / r->photons_launched,
              static_cast<double>(r->counters.forced_directions) / r->photons_launched,
              100.0 * static_cast<double>(r->counters.forced_skipped) /
                  static_cast<double>(std::max<uint64_t>(1, r->counters.collisions)));
  std::printf("cpu x err^2 %.4f   cpu to 3 %%: %.0f s\n", cpu * r->volume_error * r->volume_error,
              cpu * (r->volume_error / 0.03) * (r->volume_error / 0.03));
  const double dth = 180.0 / static_cast<double>(nti);
  PrintRows("by theta_in (deg, lower edge)", n_ti, d_ti, num, den, dth, "theta_in");
  PrintRows("by theta_out (deg, lower edge)", n_to, d_to, num, den, 90.0 / static_cast<double>(nto), "theta_out");
  PrintRows("by inclination alpha of the incident cell's centre (deg)", n_a, d_a, num, den, 10.0, "alpha");
  std::printf("by records (photon, cell) of the cell's orbit: decade d = [10^d, 10^(d+1))\n");
  PrintRows("", n_rec, d_rec, num, den, 1.0, "d");
  std::printf("by band\n  %-10s %10s %10s %10s\n", "nm", "err2 share", "energy", "rel.err");
  for (size_t k = 0; k < K; ++k)
    std::printf("  %-10.0f %9.1f%% %9.1f%% %9.1f%%\n", r->wavelengths_nm[k], 100 * n_b[k] / num, 100 * d_b[k] / den,
                100 * std::sqrt(n_b[k] / d_b[k]));
  return 0;
}
