// The thread-job runner: a job of P photons becomes ceil(P / photons_per_task) tasks; task i is
// RunThreadJob of the job with budget min(photons_per_task, what is left), the surface part off
// (it is deterministic: Finalize computes it once) and its own random streams (seed of task 0 =
// the job's seed, so a one-task job is exactly the in-process engine's run; task i > 0 uses a
// seed mixed from (seed, i)). Finalize merges the tallies in task order (thread_tally.h) and
// returns the result's slices for the slice cache (slice_cache.h; the planned jobs of the slice
// cache are in thread_planned_job.cpp).
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/message.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>

#include "core/base/rng.h"
#include "core/io/exr_brdf.h"
#include "core/io/thread_summary.h"
#include "core/thread/estimators.h"
#include "proto/convert/thread_convert.h"
#include "server/cache/canonical.h"
#include "server/runner/beam_checkpoint.h"
#include "server/runner/job_runner.h"
#include "server/runner/thread_prepared_job.h"
#include "server/runner/thread_tally.h"

namespace weft::server {
namespace {

// Prefixes a convert error's field path with "spec." (the path within SubmitJobRequest).
Status SpecError(const Status& s) {
  if (s.code() != StatusCode::kInvalidArgument) return s;
  return Status(s.code(), "spec." + s.message());
}

void EncodeAxis(CanonicalEncoder& e, const char* name, const BrdfAxis& a) {
  e.BeginList(name);
  for (double x : a.edges()) e.Double("", x == 0 ? 0.0 : x);
  e.End();
}

void EncodeSurface(CanonicalEncoder& e, const thread::ThreadModel& m) {
  e.BeginRecord("surface")
      .Int("distribution", static_cast<int64_t>(m.surface.model))
      .Double("roughness", m.surface.roughness)
      .Double("index", m.surface.index)
      .End();
}

void EncodeBand(CanonicalEncoder& e, const char* name, const thread::ThreadBand& b) {
  e.BeginRecord(name).Double("wavelength_nm", b.wavelength_nm).Double("sigma_s", b.sigma_s + 0.0)
      .Double("sigma_a", b.sigma_a + 0.0);
  if (b.phase) {
    // The phase function as the tracer sees it: its description, mean cosine and density on
    // 129 cosines (the tabulated forms have no other public view).
    e.BeginRecord("phase").String("description", b.phase->ToString())
        .Double("mean_cosine", b.phase->MeanCosine() + 0.0);
    e.BeginList("density");
    for (int k = 0; k <= 128; ++k) e.Double("", b.phase->Eval(-1.0 + k / 64.0) + 0.0);
    e.End().End();
  }
  e.End();
}

void EncodeGrid(CanonicalEncoder& e, const BrdfGrid& g) {
  e.BeginRecord("grid");
  EncodeAxis(e, "theta_in", g.theta_in);
  EncodeAxis(e, "phi_in", g.phi_in);
  EncodeAxis(e, "theta_out", g.theta_out);
  EncodeAxis(e, "phi_out", g.phi_out);
  e.End();
}

// Seed, estimator and engine settings; the "engine" record is left open for the caller to close.
void EncodeEngine(CanonicalEncoder& e, const thread::ThreadJob& j) {
  e.Int("seed", static_cast<int64_t>(j.seed));
  e.Int("estimator", static_cast<int64_t>(j.estimator)).Int("spectral", static_cast<int64_t>(j.spectral));
  e.BeginRecord("engine")
      .Int("photons_per_batch", j.photons_per_batch).Int("strata", j.strata)
      .Int("vsf_theta_bins", j.vsf_theta_bins).Int("vsf_phi_bins", j.vsf_phi_bins)
      .Int("vsf_psi_bins", j.vsf_psi_bins).Int("loop_subsamples", j.loop_subsamples)
      .Bool("fold_symmetries", j.fold_symmetries)
      .Int("forced_exits", j.forced_exits)
      .Bool("forced_lattice", j.forced_lattice)
      .Double("tally_roulette", j.tally_roulette)
      .Bool("beam_importance", j.beam_importance)
      .Int("hero_pilot", j.hero_pilot)
      .Int("hero_weights", static_cast<int64_t>(j.hero_weights.size()));
  for (double w : j.hero_weights) e.Double("hero_weight", w);
}

// True if `m` sets no field outside `known` (fields added to the API later keep a job away from
// the slice cache until the cache knows what they mean).
bool OnlyKnownFields(const google::protobuf::Message& m, std::initializer_list<std::string_view> known) {
  std::vector<const google::protobuf::FieldDescriptor*> fields;
  m.GetReflection()->ListFields(m, &fields);
  for (const auto* f : fields)
    if (std::find(known.begin(), known.end(), f->name()) == known.end()) return false;
  return true;
}

}  // namespace

uint64_t TaskSeed(uint64_t seed, uint64_t stream, int32_t index) {
  if (stream == 0)
    return index == 0 ? seed : Mix64(seed ^ Mix64(0x7461736b00000000ULL + static_cast<uint64_t>(index)));
  return Mix64(Mix64(seed ^ 0x636f6e74696e7565ULL) ^ Mix64(stream) ^
               Mix64(0x7461736b00000000ULL + static_cast<uint64_t>(index)));
}

uint64_t TaskSplit::Budget(int32_t task, uint64_t photons) const {
  const uint64_t begin = static_cast<uint64_t>(task) * per_task;
  return std::max<uint64_t>(16, std::min<uint64_t>(per_task, photons - std::min(photons, begin)));
}

TaskSplit SplitPhotons(uint64_t photons, uint64_t per_task) {
  constexpr uint64_t kMaxTasks = 100000;
  const uint64_t per = std::max<uint64_t>(16, per_task);
  TaskSplit s;
  s.tasks = static_cast<int32_t>(std::max<uint64_t>(1, std::min<uint64_t>((photons + per - 1) / per, kMaxTasks)));
  s.per_task = std::max<uint64_t>(16, (photons + s.tasks - 1) / s.tasks);
  return s;
}

ThreadPreparedJob::ThreadPreparedJob(weft::v1::JobSpec spec, convert::ConvertedThreadJob conv, RunnerOptions opt)
    : spec_(std::move(spec)), conv_(std::move(conv)), opt_(opt) {
  split_ = SplitPhotons(conv_.job.accuracy.photons, opt_.photons_per_task);
}

Status ThreadPreparedJob::Init() {
  const thread::ThreadJob& j = conv_.job;
  const BrdfGrid& g = j.grid;
  // Incident cells the job selects (as RunThreadJob does).
  std::vector<int64_t> cells;
  for (const Vec3& w : j.effects.incident_directions) {
    const int ib = thread::internal::IncidentBin(g, w);
    if (ib >= 0) cells.push_back(ib);
  }
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());

  CanonicalEncoder e(kServiceModelVersion);
  e.String("kind", "thread");
  e.BeginRecord("model");
  e.Double("radius_um", j.model.radius_um).Double("n_host", j.model.n_host);
  EncodeSurface(e, j.model);
  e.BeginList("bands");
  for (const thread::ThreadBand& b : j.model.bands) EncodeBand(e, "", b);
  e.End().End();
  EncodeGrid(e, g);
  e.BeginRecord("effects").Bool("surface", j.effects.surface).Int("volume", static_cast<int64_t>(j.effects.volume));
  e.BeginList("incident_cells");
  for (int64_t c : cells) e.Int("", c);
  e.End();
  // The other effects (docs/effects.md), encoded only when set so that earlier keys stay valid.
  if (!j.effects.transmission) e.Bool("transmission", false);
  if (!j.effects.pairs.empty()) {
    std::vector<int64_t> pair_cells;
    for (const thread::ThreadEffects::Pair& p : j.effects.pairs)
      pair_cells.push_back(static_cast<int64_t>(thread::internal::IncidentBin(g, p.wi)) *
                               static_cast<int64_t>(g.outgoing_bins()) +
                           thread::internal::OutgoingBin(g, p.wo));
    std::sort(pair_cells.begin(), pair_cells.end());
    pair_cells.erase(std::unique(pair_cells.begin(), pair_cells.end()), pair_cells.end());
    e.BeginList("pair_cells");
    for (int64_t c : pair_cells) e.Int("", c);
    e.End();
  }
  if (j.effects.rgb) {
    e.BeginList("rgb_weights");
    for (double w : j.effects.rgb->weights) e.Double("", w);
    e.End();
  }
  e.End();
  e.BeginRecord("accuracy")
      .Int("photons", static_cast<int64_t>(j.accuracy.photons))
      .Double("target_error", j.accuracy.target_error + 0.0)
      .Double("time_budget_s", j.accuracy.time_budget_s + 0.0)
      .End();
  EncodeEngine(e, j);
  e.Int("photons_per_task", static_cast<int64_t>(split_.per_task)).End();
  auto key = e.CacheKey();
  if (!key.ok()) return SpecError(key.status());
  key_ = *key;

  // The slice cache: one key per band, without the selection and the budget (slice_cache.h).
  if (cells.empty())
    for (size_t ib = 0; ib < g.incident_bins(); ++ib) cells.push_back(static_cast<int64_t>(ib));
  cells_.assign(cells.begin(), cells.end());
  sliceable_ = j.accuracy.target_error == 0 && j.accuracy.time_budget_s == 0 &&
               j.effects.volume != thread::VolumeEffect::kNone &&
               cells_.size() * j.model.bands.size() <= kMaxSlicesPerJob &&
               OnlyKnownFields(spec_, {"description", "thread", "spectral_grid", "output_grid", "accuracy", "seed",
                                       "estimator", "spectral_sampling", "effects", "forced_exits"}) &&
               OnlyKnownFields(spec_.effects(), {"surface", "volume", "incident_directions", "band_wavelengths_nm"}) &&
               OnlyKnownFields(spec_.accuracy(), {"photons"});
  if (!sliceable_) return Status::Ok();
  for (const thread::ThreadBand& b : j.model.bands) {
    CanonicalEncoder s(kServiceModelVersion);
    s.String("kind", "thread-slice");
    s.BeginRecord("model").Double("radius_um", j.model.radius_um).Double("n_host", j.model.n_host);
    EncodeSurface(s, j.model);
    EncodeBand(s, "band", b);
    s.End();
    EncodeGrid(s, g);
    s.BeginRecord("effects").Int("volume", static_cast<int64_t>(j.effects.volume)).End();
    EncodeEngine(s, j);
    s.End();
    auto k = s.CacheKey();
    if (!k.ok()) return SpecError(k.status());
    slice_keys_.push_back(*k);
  }
  return Status::Ok();
}

StatusOr<TaskOutcome> ThreadPreparedJob::RunTask(int32_t index, const std::function<bool()>& should_stop,
                                                 const TaskProgressFn& progress) const {
  return RunTask(index, should_stop, progress, TaskCheckpointing{});
}

StatusOr<TaskOutcome> ThreadPreparedJob::RunTask(int32_t index, const std::function<bool()>& should_stop,
                                                 const TaskProgressFn& progress, const TaskCheckpointing& ckpt) const {
  if (index < 0 || index >= split_.tasks) return InvalidArgument("index", "no such task");
  thread::ThreadJob job = conv_.job;
  job.accuracy.photons = split_.Budget(index, conv_.job.accuracy.photons);
  job.seed = TaskSeed(conv_.job.seed, 0, index);
  return RunPart(std::move(job), should_stop, progress, &ckpt);
}

StatusOr<TaskOutcome> ThreadPreparedJob::RunPart(thread::ThreadJob job, const std::function<bool()>& should_stop,
                                                 const TaskProgressFn& progress, const TaskCheckpointing* ckpt) const {
  job.accuracy.target_error = 0;   // the job-level target and budget are the service's (job_runner.h)
  job.accuracy.time_budget_s = 0;
  job.effects.surface = false;     // computed once in Finalize
  job.threads = 1;
  std::atomic<bool> stop{false};
  job.cancel = &stop;
  job.progress = [&](const thread::ThreadProgress& p) {
    if (should_stop && should_stop()) stop.store(true);
    if (progress) progress(p.photons_done);
  };
  // In-task checkpoints (the task's accuracy is photons only, so it is deterministic): resume
  // from the saved round state, save it every interval_s and when stopped.
  std::optional<thread::BeamState> resume;
  auto last_save = std::chrono::steady_clock::now();
  if (ckpt && !ckpt->resume.empty()) {
    resume = DecodeBeamCheckpoint(ckpt->resume, job.seed, job.accuracy.photons);
    if (resume) job.beam_resume = &*resume;
  }
  if (ckpt && ckpt->save) {
    job.on_beam_round = [&](const thread::BeamState& st, bool stopping) {
      const auto now = std::chrono::steady_clock::now();
      if (!stopping && std::chrono::duration<double>(now - last_save).count() < ckpt->interval_s) return;
      last_save = now;
      ckpt->save(EncodeBeamCheckpoint(st, job.seed, job.accuracy.photons), st.photons);
    };
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto r = thread::RunThreadJob(job);
  if (!r.ok() && r.status().code() == StatusCode::kInvalidArgument && job.beam_resume) {
    job.beam_resume = nullptr;  // a checkpoint that does not fit: from scratch (same result)
    r = thread::RunThreadJob(job);
  }
  if (!r.ok()) return r.status();
  TaskOutcome out;
  out.photons = r->photons_launched;
  out.error = r->volume_error;
  out.tally = EncodeThreadTally(ThreadTally::FromResult(*r));
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

double ThreadPreparedJob::CombinedError(const std::vector<double>& errs) const {
  double inv = 0;
  for (double e : errs)
    if (e > 0) inv += 1.0 / (e * e);
  return inv > 0 ? 1.0 / std::sqrt(inv) : 0.0;
}

SliceTally ThreadPreparedJob::SliceOf(const ThreadTally& t, int32_t cell, size_t band, size_t K,
                                      uint64_t stream) const {
  const size_t n_out = conv_.job.grid.outgoing_bins();
  SliceTally s;
  s.photons = t.photons;
  s.segments = {SliceSegment{stream, t.photons}};
  s.origin = key_;
  s.value.resize(n_out);
  s.se.resize(n_out);
  for (size_t ob = 0; ob < n_out; ++ob) {
    const size_t i = (static_cast<size_t>(cell) * n_out + ob) * K + band;
    s.value[ob] = t.volume[i];
    s.se[ob] = t.volume_se[i];
  }
  return s;
}

StatusOr<JobOutputs> ThreadPreparedJob::Finalize(const std::vector<std::string>& tallies) const {
  if (static_cast<int32_t>(tallies.size()) != split_.tasks)
    return Internal("Finalize: " + std::to_string(tallies.size()) + " tallies for " +
                    std::to_string(split_.tasks) + " tasks");
  std::vector<ThreadTally> ts;
  for (const std::string& b : tallies) {
    if (b.empty()) continue;  // skipped (target error or time budget met)
    auto t = DecodeThreadTally(b);
    if (!t.ok()) return t.status();
    ts.push_back(std::move(t).value());
  }
  if (ts.empty()) return Internal("Finalize: every task was skipped");
  auto m = MergeThreadTallies(ts);
  if (!m.ok()) return m.status();
  const thread::ThreadJob& job = conv_.job;
  const size_t K = job.model.bands.size();
  std::vector<CacheSlice> slices;
  if (sliceable_ && m->volume.size() == job.grid.incident_bins() * job.grid.outgoing_bins() * K) {
    for (int32_t c : cells_)
      for (size_t k = 0; k < K; ++k)
        slices.push_back(CacheSlice{slice_keys_[k], c, static_cast<int64_t>(m->photons),
                                    EncodeSliceTally(SliceOf(*m, c, k, K, 0))});
  }
  thread::ThreadResult res;
  res.grid = job.grid;
  for (const auto& b : job.model.bands) res.wavelengths_nm.push_back(b.wavelength_nm);
  const size_t n_in = job.grid.incident_bins(), n_out = job.grid.outgoing_bins();
  res.incident_selected = m->incident_selected;
  res.surface.assign(n_in * n_out, 0.0);
  if (job.effects.surface) res.surface = thread::SurfaceTable(job.grid, job.model.surface, 2);
  for (size_t ib = 0; ib < n_in && ib < res.incident_selected.size(); ++ib)
    if (!res.incident_selected[ib])
      std::fill(res.surface.begin() + ib * n_out, res.surface.begin() + (ib + 1) * n_out, 0.0);
  res.volume = std::move(m->volume);
  res.volume_se = std::move(m->volume_se);
  res.cross_section = std::move(m->cross);
  res.cross_section_se = std::move(m->cross_se);
  res.fractions = std::move(m->fractions);
  res.alpha_bins = m->alpha_bins;
  res.counters = m->counters;
  res.photons_launched = m->photons;
  res.volume_error = ts.size() == 1 ? ts[0].volume_error
                                    : thread::EnergyWeightedError(job.grid, K, res.volume, res.volume_se, nullptr);
  res.total_error = thread::EnergyWeightedError(job.grid, K, res.volume, res.volume_se, &res.surface);
  auto out = Outputs(res, split_.tasks, {});
  if (out.ok()) out->slices = std::move(slices);
  return out;
}

StatusOr<JobOutputs> ThreadPreparedJob::Outputs(const thread::ThreadResult& res, int32_t tasks,
                                                const std::vector<std::pair<std::string, std::string>>& extra) const {
  const thread::ThreadJob& job = conv_.job;
  // effects.rgb: the channels of the merged result (the tasks' tallies carry bands only).
  std::optional<thread::ThreadResult> with_rgb;
  if (job.effects.rgb && !res.rgb) {
    with_rgb = res;
    with_rgb->rgb = thread::RgbChannels(*job.effects.rgb, job.spectral, res);
  }
  const thread::ThreadResult& r = with_rgb ? *with_rgb : res;
  BrdfMetadata meta;
  std::string json;
  google::protobuf::util::JsonPrintOptions jo;
  jo.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(spec_, &json, jo);
  meta.job_spec_json = json;
  meta.model_version = std::string(kServiceModelVersion) + " (estimator " + thread::EstimatorName(job.estimator) + ")";
  auto table = res.ToTable(meta);
  if (!table.ok()) return table.status();
  // WriteBrdfExr writes files; go through a private temporary file.
  static std::atomic<uint64_t> next_temp{0};
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("weftd-" + std::to_string(::getpid()) + "-" + std::to_string(next_temp.fetch_add(1)) +
                             ".exr"))
                               .string();
  WEFT_RETURN_IF_ERROR(WriteBrdfExr(*table, path));
  std::ifstream in(path, std::ios::binary);
  std::ostringstream buf;
  buf << in.rdbuf();
  std::error_code ec;
  std::filesystem::remove(path, ec);
  if (!in.good() && !in.eof()) return Status(StatusCode::kUnavailable, "reading back " + path);
  JobOutputs out;
  out.exr = buf.str();
  // Deterministic summary (no wall times: those are in the Job resource and the logs).
  std::vector<JsonField> run{{"tasks", std::to_string(tasks)}};
  run.insert(run.end(), extra.begin(), extra.end());
  out.summary = ThreadSummaryJson(job, r,
                                  {{"model_version", std::string("\"") + kServiceModelVersion + "\""},
                                   {"cache_key", "\"" + key_ + "\""}},
                                  run);
  out.photons = res.photons_launched;
  out.error = res.volume_error;
  return out;
}

namespace {

class ThreadJobRunner final : public JobRunner {
 public:
  explicit ThreadJobRunner(RunnerOptions o) : opt_(o) {}
  StatusOr<std::shared_ptr<const PreparedJob>> Prepare(const weft::v1::JobSpec& spec) const override {
    if (!spec.has_thread()) return InvalidArgument("spec.thread", "required");
    auto conv = convert::ThreadJobFromProto(spec);
    if (!conv.ok()) return SpecError(conv.status());
    auto job = std::make_shared<ThreadPreparedJob>(spec, std::move(conv).value(), opt_);
    WEFT_RETURN_IF_ERROR(job->Init());
    return std::shared_ptr<const PreparedJob>(std::move(job));
  }

 private:
  RunnerOptions opt_;
};

}  // namespace

std::unique_ptr<JobRunner> MakeThreadJobRunner(RunnerOptions options) {
  return std::make_unique<ThreadJobRunner>(options);
}

StatusOr<JobOutputs> RunJobInProcess(const PreparedJob& job, int threads) {
  const int32_t n = job.task_count();
  std::vector<std::string> tallies(static_cast<size_t>(n));
  std::vector<Status> errors(static_cast<size_t>(n));
  std::atomic<int32_t> next{0};
  auto worker = [&]() {
    for (int32_t i; (i = next.fetch_add(1)) < n;) {
      auto r = job.RunTask(i, nullptr, nullptr);
      if (r.ok()) tallies[static_cast<size_t>(i)] = std::move(r->tally);
      else errors[static_cast<size_t>(i)] = r.status();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, threads); ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  for (const Status& s : errors)
    if (!s.ok()) return s;
  return job.Finalize(tallies);
}

}  // namespace weft::server
