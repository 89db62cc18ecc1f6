#include "core/thread/tracer.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace weft::thread {

void TraceCounters::Add(const TraceCounters& o) {
  photons += o.photons;
  collisions += o.collisions;
  collisions_after_first += o.collisions_after_first;
  wall_hits += o.wall_hits;
  exits += o.exits;
  roulette_kills += o.roulette_kills;
  forced_skipped += o.forced_skipped;
  forced_directions += o.forced_directions;
  step_limit += o.step_limit;
  max_order = std::max(max_order, o.max_order);
}

std::string TraceCounters::ToString() const {
  std::ostringstream s;
  s << "TraceCounters{photons=" << photons << " collisions=" << collisions
    << " collisions_after_first=" << collisions_after_first << " wall_hits=" << wall_hits
    << " exits=" << exits << " roulette_kills=" << roulette_kills << " forced_skipped=" << forced_skipped
    << " forced_directions=" << forced_directions << " step_limit=" << step_limit
    << " max_order=" << max_order << "}";
  return s.str();
}

Status ThreadTracer::SetHeroWeights(std::vector<double> pi) {
  const size_t K = sigma_t_.size();
  hero_pi_.clear();
  hero_cdf_.clear();
  inv_k_pi_.clear();
  if (pi.empty()) return Status::Ok();
  if (pi.size() != K) return InvalidArgument("hero_weights", "needs one weight per band");
  double sum = 0;
  for (double x : pi) {
    if (!(x > 0) || !std::isfinite(x)) return InvalidArgument("hero_weights", "must be > 0 and finite");
    sum += x;
  }
  double acc = 0;
  for (size_t k = 0; k < K; ++k) {
    hero_pi_.push_back(pi[k] / sum);
    acc += hero_pi_[k];
    hero_cdf_.push_back(acc);
    inv_k_pi_.push_back(1.0 / (static_cast<double>(K) * hero_pi_[k]));
  }
  hero_cdf_[K - 1] = 1.0;
  return Status::Ok();
}

StatusOr<ThreadTracer> ThreadTracer::Create(const ThreadModel& model, VolumeOrder order) {
  WEFT_RETURN_IF_ERROR(model.Validate());
  ThreadTracer t;
  t.radius_ = model.radius_um;
  t.n_host_ = model.n_host;
  t.order_ = order;
  t.exp_tables_ = &ExponentialTables();
  std::vector<std::shared_ptr<const PhaseFunction>> phases;
  for (const ThreadBand& b : model.bands) {
    t.sigma_t_.push_back(b.sigma_t());
    t.albedo_.push_back(b.albedo());
    phases.push_back(b.phase);
    t.same_sigma_t_ = t.same_sigma_t_ && b.sigma_t() == model.bands[0].sigma_t();
  }
  const size_t K = t.sigma_t_.size();
  t.sigma_t_min_ = K ? *std::min_element(t.sigma_t_.begin(), t.sigma_t_.end()) : 0.0;
  t.ones_.assign(K, 1.0);
  for (size_t k = 0; k < K; ++k) {
    t.neg_sigma_t_.push_back(-t.sigma_t_[k]);
    t.absorption_.push_back(1.0 - t.albedo_[k]);
  }
  t.seg_c_.assign(K * K, 0.0);
  t.seg_f_.assign(K * K, 0.0);
  for (size_t h = 0; h < K; ++h) {
    for (size_t k = 0; k < K; ++k) {
      t.seg_c_[h * K + k] = -(t.sigma_t_[k] - t.sigma_t_[h]);
      t.seg_f_[h * K + k] = t.sigma_t_[h] > 0 ? t.sigma_t_[k] / t.sigma_t_[h] : 0.0;
    }
  }
  auto table = SpectralPhaseTable::Build(phases);
  if (!table.ok()) return table.status();
  t.phase_ = std::move(table).value();
  return t;
}

}  // namespace weft::thread
