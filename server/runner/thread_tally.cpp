#include "server/runner/thread_tally.h"

#include <cmath>
#include <cstring>
#include <sstream>

#include "server/runner/byte_codec.h"

namespace weft::server {
namespace {

constexpr char kMagic[4] = {'W', 'T', 'T', '1'};
using Writer = ByteWriter;
using Reader = ByteReader;

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool SameBits(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!SameBits(a[i], b[i])) return false;
  return true;
}

// Fields of a FractionRow as doubles (photons separately), in a fixed order.
constexpr int kFractionDoubles = 13;
void FractionToArray(const thread::FractionRow& f, double* d) {
  const double v[kFractionDoubles] = {f.alpha_lo_deg, f.alpha_hi_deg, f.wavelength_nm, f.reflected,
                                      f.reflected_se, f.reflected_specular, f.transmitted, f.transmitted_se,
                                      f.absorbed, f.absorbed_se, f.absorbed_tallied, f.absorbed_tallied_se,
                                      f.reflected_specular_se};
  std::memcpy(d, v, sizeof v);
}
void FractionFromArray(const double* d, thread::FractionRow* f) {
  f->alpha_lo_deg = d[0]; f->alpha_hi_deg = d[1]; f->wavelength_nm = d[2];
  f->reflected = d[3]; f->reflected_se = d[4]; f->reflected_specular = d[5];
  f->transmitted = d[6]; f->transmitted_se = d[7];
  f->absorbed = d[8]; f->absorbed_se = d[9];
  f->absorbed_tallied = d[10]; f->absorbed_tallied_se = d[11]; f->reflected_specular_se = d[12];
}

}  // namespace

ThreadTally ThreadTally::FromResult(const thread::ThreadResult& r) {
  ThreadTally t;
  t.photons = r.photons_launched;
  t.volume = r.volume;
  t.volume_se = r.volume_se;
  t.cross = r.cross_section;
  t.cross_se = r.cross_section_se;
  t.fractions = r.fractions;
  t.incident_selected = r.incident_selected;
  t.alpha_bins = r.alpha_bins;
  t.counters = r.counters;
  t.volume_error = r.volume_error;
  return t;
}

bool ThreadTally::operator==(const ThreadTally& o) const {
  if (photons != o.photons || alpha_bins != o.alpha_bins || incident_selected != o.incident_selected) return false;
  if (!SameBits(volume, o.volume) || !SameBits(volume_se, o.volume_se) || !SameBits(cross, o.cross) ||
      !SameBits(cross_se, o.cross_se) || !SameBits(volume_error, o.volume_error))
    return false;
  if (fractions.size() != o.fractions.size()) return false;
  for (size_t i = 0; i < fractions.size(); ++i) {
    double a[kFractionDoubles], b[kFractionDoubles];
    FractionToArray(fractions[i], a);
    FractionToArray(o.fractions[i], b);
    if (std::memcmp(a, b, sizeof a) != 0 || fractions[i].photons != o.fractions[i].photons) return false;
  }
  const auto& c = counters;
  const auto& d = o.counters;
  return c.photons == d.photons && c.collisions == d.collisions && c.collisions_after_first == d.collisions_after_first &&
         c.wall_hits == d.wall_hits && c.exits == d.exits && c.roulette_kills == d.roulette_kills &&
         c.step_limit == d.step_limit && c.max_order == d.max_order;
}

std::string ThreadTally::ToString() const {
  std::ostringstream s;
  s << "ThreadTally{photons=" << photons << " cells=" << volume.size() << " cross=" << cross.size()
    << " fractions=" << fractions.size() << " alpha_bins=" << alpha_bins << " volume_error=" << volume_error
    << " counters=" << counters.ToString() << "}";
  return s.str();
}

std::string EncodeThreadTally(const ThreadTally& t) {
  Writer w;
  w.Raw(kMagic, 4);
  w.U64(t.photons);
  w.U64(static_cast<uint64_t>(t.alpha_bins));
  w.F64(t.volume_error);
  const auto& c = t.counters;
  for (uint64_t v : {c.photons, c.collisions, c.collisions_after_first, c.wall_hits, c.exits, c.roulette_kills,
                     c.step_limit, static_cast<uint64_t>(c.max_order)})
    w.U64(v);
  w.U64(t.incident_selected.size());
  w.Raw(reinterpret_cast<const char*>(t.incident_selected.data()), t.incident_selected.size());
  w.Sparse(t.volume);
  w.Sparse(t.volume_se);
  w.Sparse(t.cross);
  w.Sparse(t.cross_se);
  w.U64(t.fractions.size());
  for (const auto& f : t.fractions) {
    double d[kFractionDoubles];
    FractionToArray(f, d);
    for (double x : d) w.F64(x);
    w.U64(f.photons);
  }
  return w.Take();
}

StatusOr<ThreadTally> DecodeThreadTally(const std::string& bytes) {
  const Status bad = DataLoss("thread tally: truncated or malformed (" + std::to_string(bytes.size()) + " bytes)");
  Reader r(bytes);
  char magic[4];
  if (!r.Raw(magic, 4) || std::memcmp(magic, kMagic, 4) != 0) return bad;
  ThreadTally t;
  uint64_t alpha = 0, n = 0;
  if (!r.U64(&t.photons) || !r.U64(&alpha) || !r.F64(&t.volume_error)) return bad;
  t.alpha_bins = static_cast<int32_t>(alpha);
  uint64_t cv[8];
  for (auto& v : cv)
    if (!r.U64(&v)) return bad;
  auto& c = t.counters;
  c.photons = cv[0]; c.collisions = cv[1]; c.collisions_after_first = cv[2]; c.wall_hits = cv[3];
  c.exits = cv[4]; c.roulette_kills = cv[5]; c.step_limit = cv[6]; c.max_order = static_cast<int>(cv[7]);
  if (!r.U64(&n) || n > (1ull << 32)) return bad;
  t.incident_selected.resize(n);
  if (!r.Raw(reinterpret_cast<char*>(t.incident_selected.data()), n)) return bad;
  if (!r.Sparse(&t.volume) || !r.Sparse(&t.volume_se) || !r.Sparse(&t.cross) || !r.Sparse(&t.cross_se)) return bad;
  if (!r.U64(&n) || n > (1ull << 24)) return bad;
  t.fractions.resize(n);
  for (auto& f : t.fractions) {
    double d[kFractionDoubles];
    for (double& x : d)
      if (!r.F64(&x)) return bad;
    FractionFromArray(d, &f);
    if (!r.U64(&f.photons)) return bad;
  }
  if (!r.done()) return bad;
  return t;
}

StatusOr<ThreadTally> MergeThreadTallies(const std::vector<ThreadTally>& ts) {
  if (ts.empty()) return Internal("MergeThreadTallies: no tallies");
  if (ts.size() == 1) return ts[0];
  const ThreadTally& a = ts[0];
  for (const ThreadTally& t : ts) {
    if (t.volume.size() != a.volume.size() || t.volume_se.size() != a.volume.size() ||
        t.cross.size() != a.cross.size() || t.cross_se.size() != a.cross.size() ||
        t.fractions.size() != a.fractions.size() || t.incident_selected != a.incident_selected ||
        t.alpha_bins != a.alpha_bins)
      return Internal("MergeThreadTallies: tallies of different layouts");
  }
  ThreadTally m;
  m.incident_selected = a.incident_selected;
  m.alpha_bins = a.alpha_bins;
  for (const ThreadTally& t : ts) {
    m.photons += t.photons;
    m.counters.Add(t.counters);
  }
  const double N = static_cast<double>(m.photons);
  auto weighted = [&](const std::vector<double> ThreadTally::*v, const std::vector<double> ThreadTally::*se,
                      std::vector<double>* mv, std::vector<double>* mse) {
    const size_t n = (a.*v).size();
    mv->assign(n, 0.0);
    mse->assign(n, 0.0);
    for (const ThreadTally& t : ts) {
      const double w = static_cast<double>(t.photons);
      const auto& tv = t.*v;
      const auto& ts2 = t.*se;
      for (size_t i = 0; i < n; ++i) {
        (*mv)[i] += w * tv[i];
        (*mse)[i] += (w * ts2[i]) * (w * ts2[i]);
      }
    }
    for (size_t i = 0; i < n; ++i) {
      (*mv)[i] /= N;
      (*mse)[i] = std::sqrt((*mse)[i]) / N;
    }
  };
  weighted(&ThreadTally::volume, &ThreadTally::volume_se, &m.volume, &m.volume_se);
  weighted(&ThreadTally::cross, &ThreadTally::cross_se, &m.cross, &m.cross_se);
  m.fractions = a.fractions;
  for (size_t r = 0; r < a.fractions.size(); ++r) {
    uint64_t n = 0;
    for (const ThreadTally& t : ts) n += t.fractions[r].photons;
    thread::FractionRow& f = m.fractions[r];
    f.photons = n;
    double mean[5] = {0, 0, 0, 0, 0}, var[5] = {0, 0, 0, 0, 0};
    for (const ThreadTally& t : ts) {
      const thread::FractionRow& g = t.fractions[r];
      const double w = static_cast<double>(g.photons);
      mean[0] += w * g.reflected; mean[1] += w * g.transmitted; mean[2] += w * g.absorbed;
      mean[3] += w * g.absorbed_tallied; mean[4] += w * g.reflected_specular;
      var[0] += (w * g.reflected_se) * (w * g.reflected_se);
      var[1] += (w * g.transmitted_se) * (w * g.transmitted_se);
      var[2] += (w * g.absorbed_se) * (w * g.absorbed_se);
      var[3] += (w * g.absorbed_tallied_se) * (w * g.absorbed_tallied_se);
      var[4] += (w * g.reflected_specular_se) * (w * g.reflected_specular_se);
    }
    const double dn = static_cast<double>(n);
    if (n == 0) {
      f.reflected = f.transmitted = f.absorbed = f.absorbed_tallied = f.reflected_specular = 0;
      f.reflected_se = f.transmitted_se = f.absorbed_se = f.absorbed_tallied_se = f.reflected_specular_se = 0;
      continue;
    }
    f.reflected = mean[0] / dn; f.transmitted = mean[1] / dn; f.absorbed = mean[2] / dn;
    f.absorbed_tallied = mean[3] / dn; f.reflected_specular = mean[4] / dn;
    f.reflected_se = std::sqrt(var[0]) / dn; f.transmitted_se = std::sqrt(var[1]) / dn;
    f.absorbed_se = std::sqrt(var[2]) / dn; f.absorbed_tallied_se = std::sqrt(var[3]) / dn;
    f.reflected_specular_se = std::sqrt(var[4]) / dn;
  }
  m.volume_error = 0;  // recomputed by the caller on the job's grid
  return m;
}

}  // namespace weft::server
