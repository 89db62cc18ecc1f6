#include "server/service/job_manager.h"

#include <google/protobuf/util/time_util.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "core/accuracy/cost_model.h"
#include "server/cache/sha256.h"
#include "server/runner/slice_cache.h"
#include "server/store/sqlite_job_store.h"

namespace weft::server {
namespace {

using weft::v1::Job;

constexpr size_t kMaxSpecCache = 64;

Job::State ToApiState(JobState s) {
  switch (s) {
    case JobState::kQueued: return Job::QUEUED;
    case JobState::kRunning: return Job::RUNNING;
    case JobState::kSucceeded: return Job::SUCCEEDED;
    case JobState::kFailed: return Job::FAILED;
    case JobState::kCancelled: return Job::CANCELLED;
  }
  return Job::STATE_UNSPECIFIED;
}

google::protobuf::Timestamp FromMicros(int64_t us) {
  return google::protobuf::util::TimeUtil::MicrosecondsToTimestamp(us);
}

std::string Deterministic(const google::protobuf::Message& m) {
  std::string out;
  google::protobuf::io::StringOutputStream os(&out);
  google::protobuf::io::CodedOutputStream cos(&os);
  cos.SetSerializationDeterministic(true);
  m.SerializeToCodedStream(&cos);
  cos.Trim();
  return out;
}

}  // namespace

Status ValidateJobName(const std::string& name) {
  if (name.empty()) return InvalidArgument("name", "required (\"jobs/<id>\")");
  if (name.rfind("jobs/", 0) != 0 || name.size() != 5 + 32 ||
      name.find_first_not_of("0123456789abcdef", 5) != std::string::npos)
    return InvalidArgument("name", "must be \"jobs/\" followed by 32 lowercase hex characters, got \"" +
                                       name.substr(0, 80) + "\"");
  return Status::Ok();
}

JobManager::JobManager(ManagerOptions options) : options_(std::move(options)) {}

StatusOr<std::unique_ptr<JobManager>> JobManager::Open(ManagerOptions options) {
  if (options.data_dir.empty()) return InvalidArgument("data_dir", "required");
  if (options.workers < 0) return InvalidArgument("workers", "must be >= 0 (0: all cores)");
  if (options.cache_max_bytes < 0) return InvalidArgument("cache_max_bytes", "must be >= 0 (0: unlimited)");
  if (options.max_queued_jobs < 1) return InvalidArgument("max_queued_jobs", "must be >= 1");
  std::unique_ptr<JobManager> m(new JobManager(std::move(options)));
  WEFT_RETURN_IF_ERROR(m->Init());
  return m;
}

Status JobManager::Init() {
  auto store = SqliteJobStore::Open(options_.data_dir);
  if (!store.ok()) return store.status();
  store_ = std::move(store).value();
  LocalBlobStoreOptions bo;
  bo.capacity_bytes = options_.cache_max_bytes;
  auto blobs = LocalBlobStore::Open(options_.data_dir + "/blobs", bo);
  if (!blobs.ok()) return blobs.status();
  blobs_ = std::move(blobs).value();
  auto cache = ResultCache::Open(options_.data_dir + "/cache", blobs_.get());
  if (!cache.ok()) return cache.status();
  cache_ = std::move(cache).value();
  LocalBlobStoreOptions so;
  so.capacity_bytes = options_.cache_max_bytes;
  so.fsync = false;
  auto slice_blobs = LocalBlobStore::Open(options_.data_dir + "/slices/blobs", so);
  if (!slice_blobs.ok()) return slice_blobs.status();
  slice_blobs_ = std::move(slice_blobs).value();
  auto slice_cache = ResultCache::Open(options_.data_dir + "/slices", slice_blobs_.get());
  if (!slice_cache.ok()) return slice_cache.status();
  slice_cache_ = std::move(slice_cache).value();
  runner_ = MakeJobRunner(options_.runner);  // thread and fabric jobs

  // Recovery: tasks of a dead process go back to the queue with their checkpoints.
  auto requeued = store_->RequeueRunning();
  if (!requeued.ok()) return requeued.status();
  if (*requeued > 0) spdlog::info("recovery: {} running task(s) requeued", *requeued);

  TaskPoolOptions po;
  po.workers = options_.workers;
  pool_ = std::make_unique<TaskPool>(po);
  dispatcher_ = std::thread([this] { DispatchLoop(); });
  return Status::Ok();
}

JobManager::~JobManager() {
  (void)Stop(std::chrono::steady_clock::now() + std::chrono::seconds(2));
}

Status JobManager::Stop(std::chrono::steady_clock::time_point deadline) {
  const bool was = stopping_.exchange(true);
  Notify();
  if (!was) spdlog::info("stopping: no new jobs; running tasks checkpoint and requeue");
  if (dispatcher_.joinable()) dispatcher_.join();
  RequeueParked();
  Status s = pool_ ? pool_->Stop(deadline) : Status::Ok();
  if (!was) spdlog::info("stopped ({})", s.ok() ? "all workers returned" : s.ToString());
  return s;
}

void JobManager::Notify() {
  {
    std::lock_guard<std::mutex> l(change_mu_);
    version_.fetch_add(1);
  }
  change_cv_.notify_all();
  dispatch_cv_.notify_all();
}

uint64_t JobManager::WaitForChange(uint64_t seen, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> l(change_mu_);
  change_cv_.wait_for(l, timeout, [&] { return version_.load() != seen || stopping_.load(); });
  return version_.load();
}

StatusOr<std::shared_ptr<const PreparedJob>> JobManager::PrepareSpec(const weft::v1::JobSpec& spec) {
  const std::string key = Deterministic(spec);
  {
    std::lock_guard<std::mutex> l(mu_);
    auto it = spec_cache_.find(key);
    if (it != spec_cache_.end()) return it->second;
  }
  auto p = runner_->Prepare(spec);
  if (!p.ok()) return p.status();
  std::lock_guard<std::mutex> l(mu_);
  if (spec_cache_.size() >= kMaxSpecCache) spec_cache_.erase(spec_cache_.begin());
  spec_cache_[key] = *p;
  return *p;
}

StatusOr<std::shared_ptr<const PreparedJob>> JobManager::PreparedFor(const JobRecord& job) {
  {
    std::lock_guard<std::mutex> l(mu_);
    auto it = prepared_.find(job.id);
    if (it != prepared_.end()) return it->second;
  }
  weft::v1::StoredJob stored;
  if (!stored.ParseFromString(job.spec)) return DataLoss("job " + job.id + ": stored spec does not parse");
  auto p = PrepareSpec(stored.spec());
  if (!p.ok()) return p.status();
  if ((*p)->cache_key() != job.cache_key)
    return FailedPrecondition("job " + job.id + ": the spec's cache key changed (a different engine version); "
                              "resubmit the job");
  if (stored.has_slice_plan()) {  // planned from the slice cache at submit
    p = RestoreSlicePlan(**p, stored.slice_plan(), *slice_cache_);
    if (!p.ok()) return p.status();
  }
  std::lock_guard<std::mutex> l(mu_);
  prepared_[job.id] = *p;
  return *p;
}

StatusOr<weft::v1::ResultManifest> JobManager::Manifest(const std::string& digest) {
  {
    std::lock_guard<std::mutex> l(mu_);
    auto it = manifests_.find(digest);
    if (it != manifests_.end()) return it->second;
  }
  auto bytes = blobs_->Get(digest);
  if (!bytes.ok()) return bytes.status();
  weft::v1::ResultManifest m;
  if (!m.ParseFromString(*bytes)) return DataLoss("result manifest " + digest + " does not parse");
  std::lock_guard<std::mutex> l(mu_);
  manifests_[digest] = m;
  return m;
}

std::string JobManager::LookupCache(const std::string& key) {
  const int32_t zero = 0;
  auto look = cache_->Lookup(key, std::span<const int32_t>(&zero, 1), std::span<const int32_t>(&zero, 1), 0);
  if (!look.ok() || look->hits.empty()) return "";
  weft::v1::ResultManifest m;
  if (!m.ParseFromString(look->hits[0].payload)) return "";
  // Verify the result's blobs now: a corrupt or evicted one means a recompute, never a bad answer.
  for (const std::string* d : {&m.exr_digest(), &m.summary_digest()}) {
    auto b = blobs_->Get(*d);
    if (!b.ok()) {
      spdlog::warn("cache key={}: result blob {} unusable ({}); recomputing", key.substr(0, 12), *d,
                   b.status().ToString());
      return "";
    }
  }
  return look->hits[0].digest;
}

StatusOr<Job> JobManager::Submit(const weft::v1::SubmitJobRequest& req) {
  if (stopping_) return FailedPrecondition("the server is shutting down; submit to another server or retry later");
  if (!req.has_spec()) return InvalidArgument("spec", "required");
  if (req.request_id().size() > 256) return InvalidArgument("request_id", "longer than 256 bytes");
  if (req.display_name().size() > 256) return InvalidArgument("display_name", "longer than 256 bytes");
  auto prepared_or = PrepareSpec(req.spec());
  if (!prepared_or.ok()) return prepared_or.status();
  std::shared_ptr<const PreparedJob> prepared = *prepared_or;
  if (prepared->photons_planned() > options_.max_photons_per_job)
    return ResourceExhausted("spec.accuracy.photons: " + std::to_string(prepared->photons_planned()) +
                             " exceeds this server's limit of " + std::to_string(options_.max_photons_per_job) +
                             " photons per job (--max-photons-per-job)");
  WEFT_RETURN_IF_ERROR(CheckDependencyLimits(*prepared));
  const std::string& key = prepared->cache_key();

  std::lock_guard<std::mutex> submit_lock(submit_mu_);
  if (!req.request_id().empty()) {
    std::string joined;
    {
      std::lock_guard<std::mutex> l(mu_);
      auto it = joined_requests_.find(req.request_id());
      if (it != joined_requests_.end()) joined = it->second;
    }
    if (!joined.empty()) return Get(joined);
  }
  // (1) Join an identical job that is queued or running.
  auto active = store_->FindActiveJobByCacheKey(key);
  if (!active.ok()) return active.status();
  if (active->has_value()) {
    {
      std::lock_guard<std::mutex> l(mu_);
      ++joins_;
      if (!req.request_id().empty()) joined_requests_[req.request_id()] = (*active)->id;
    }
    spdlog::info("job {} joined by a new submit (key={})", (*active)->id, key.substr(0, 12));
    return Snapshot(**active);
  }
  // (2) A verified cached result.
  NewJob nj;
  nj.request_id = req.request_id();
  nj.cache_key = key;
  nj.priority = req.priority();
  nj.labels = std::map<std::string, std::string>(req.labels().begin(), req.labels().end());
  nj.task_count = prepared->task_count();
  weft::v1::StoredJob stored;
  *stored.mutable_spec() = req.spec();
  stored.set_display_name(req.display_name());
  const std::string manifest = LookupCache(key);
  if (!manifest.empty()) {
    // The job points to a copy of the manifest marked served_from_cache.
    auto m = Manifest(manifest);
    if (!m.ok()) return m.status();
    weft::v1::ResultManifest hit = *m;
    hit.set_served_from_cache(true);
    auto hit_digest = blobs_->Put(Deterministic(hit));
    if (!hit_digest.ok()) return hit_digest.status();
    nj.spec = Deterministic(stored);
    nj.finished_result_digest = *hit_digest;
    auto created = store_->CreateJob(nj);
    if (!created.ok()) return created.status();
    if (created->created) {
      std::lock_guard<std::mutex> l(mu_);
      ++hits_;
    }
    spdlog::info("job {} {} from the cache (key={})", created->job.id, created->created ? "answered" : "retried",
                 key.substr(0, 12));
    Notify();
    return Snapshot(created->job);
  }
  // (2b) The slice cache (issue 7): every slot cached -> answered now; some -> a job that computes
  // only the missing and continues the partial slots (server/runner/slice_cache.h).
  auto sliced = PlanFromSlices(*prepared, *slice_cache_);
  if (!sliced.ok()) spdlog::warn("slice cache lookup failed (the job runs in full): {}", sliced.status().ToString());
  if (sliced.ok() && sliced->kind == SliceDecision::kServed) {
    auto out = sliced->job->Finalize({});
    if (!out.ok()) return out.status();
    weft::v1::ResultManifest m;
    auto digest = PutOutputs(*prepared, *out, true, &m);
    if (!digest.ok()) return digest.status();
    nj.spec = Deterministic(stored);
    nj.finished_result_digest = *digest;
    auto created = store_->CreateJob(nj);
    if (!created.ok()) return created.status();
    if (created->created) {
      std::lock_guard<std::mutex> l(mu_);
      ++hits_;
    }
    spdlog::info("job {} {} from {} cached slice(s) (key={})", created->job.id,
                 created->created ? "answered" : "retried", sliced->hits, key.substr(0, 12));
    Notify();
    return Snapshot(created->job);
  }
  if (sliced.ok() && sliced->kind == SliceDecision::kPlanned) {
    spdlog::info("slice cache key={}: {}", key.substr(0, 12), sliced->ToString());
    prepared = sliced->job;
    *stored.mutable_slice_plan() = sliced->plan;
    nj.task_count = prepared->task_count();
  }
  // (3) A new job, if the queue has room.
  {
    auto st = store_->Stats();
    if (!st.ok()) return st.status();
    const int64_t n = st->jobs_in(JobState::kQueued) + st->jobs_in(JobState::kRunning);
    if (n >= options_.max_queued_jobs)
      return ResourceExhausted("the server has " + std::to_string(n) + " jobs queued or running, its limit (" +
                               std::to_string(options_.max_queued_jobs) + ", --max-queued-jobs); retry later");
  }
  nj.spec = Deterministic(stored);
  auto created = store_->CreateJob(nj);
  if (!created.ok()) return created.status();
  if (created->created) {
    std::lock_guard<std::mutex> l(mu_);
    ++misses_;
    prepared_[created->job.id] = prepared;
    live_[created->job.id];
  }
  spdlog::info("job {} {} key={} tasks={} photons={}", created->job.id, created->created ? "queued" : "retried",
               key.substr(0, 12), prepared->task_count(), prepared->photons_planned());
  if (created->created && !prepared->dependencies().empty()) BeginDependencyCheck(created->job.id);
  Notify();
  return Snapshot(created->job);
}

StatusOr<Job> JobManager::Get(const std::string& name) {
  WEFT_RETURN_IF_ERROR(ValidateJobName(name));
  auto r = store_->GetJob(name);
  if (!r.ok()) return r.status();
  return Snapshot(*r);
}

StatusOr<weft::v1::ListJobsResponse> JobManager::List(const weft::v1::ListJobsRequest& req) {
  ListJobsQuery q;
  switch (req.state()) {
    case Job::STATE_UNSPECIFIED: break;
    case Job::QUEUED: q.state = JobState::kQueued; break;
    case Job::RUNNING: q.state = JobState::kRunning; break;
    case Job::SUCCEEDED: q.state = JobState::kSucceeded; break;
    case Job::FAILED: q.state = JobState::kFailed; break;
    case Job::CANCELLED: q.state = JobState::kCancelled; break;
    default: return InvalidArgument("state", "unknown value " + std::to_string(req.state()));
  }
  if (!req.label_key().empty()) q.label_key = req.label_key();
  if (!req.label_value().empty()) {
    if (req.label_key().empty()) return InvalidArgument("label_value", "needs label_key");
    q.label_value = req.label_value();
  }
  if (req.page_size() < 0 || req.page_size() > 1000) return InvalidArgument("page_size", "must be in [0, 1000]");
  q.page_size = req.page_size();
  q.page_token = req.page_token();
  auto page = store_->ListJobs(q);
  if (!page.ok()) {
    if (page.status().code() == StatusCode::kInvalidArgument && page.status().message().rfind("page_token", 0) != 0)
      return InvalidArgument("page_token", page.status().message());
    return page.status();
  }
  weft::v1::ListJobsResponse out;
  for (const JobRecord& r : page->jobs) *out.add_jobs() = Snapshot(r);
  out.set_next_page_token(page->next_page_token);
  return out;
}

StatusOr<Job> JobManager::Cancel(const std::string& name) {
  WEFT_RETURN_IF_ERROR(ValidateJobName(name));
  auto r = store_->CancelJob(name, "cancelled by a CancelJob request");
  if (!r.ok()) return r.status();
  const int64_t dropped = pool_->CancelJob(name);
  spdlog::info("job {} cancel requested: now {} ({} queued task(s) dropped)", name, JobStateName(r->state), dropped);
  Notify();
  return Snapshot(*r);
}

StatusOr<JobManager::Blob> JobManager::ReadResult(const weft::v1::ReadResultRequest& req) {
  std::string digest;
  if (req.source_case() == weft::v1::ReadResultRequest::kDigest) {
    if (!IsSha256Hex(req.digest())) return InvalidArgument("digest", "must be 64 lowercase hex characters");
    digest = req.digest();
  } else if (req.source_case() == weft::v1::ReadResultRequest::kName) {
    WEFT_RETURN_IF_ERROR(ValidateJobName(req.name()));
    auto r = store_->GetJob(req.name());
    if (!r.ok()) return r.status();
    if (r->state != JobState::kSucceeded)
      return FailedPrecondition("job " + r->id + " is " + JobStateName(r->state) +
                                ": results exist only for SUCCEEDED jobs (watch it with WatchJob)");
    auto m = Manifest(r->result_digest);
    if (!m.ok()) {
      if (m.status().code() == StatusCode::kNotFound || m.status().code() == StatusCode::kDataLoss)
        return DataLoss("the result of job " + r->id + " is no longer stored intact (evicted or corrupt); "
                        "resubmit the same spec to recompute it");
      return m.status();
    }
    digest = req.blob() == weft::v1::SUMMARY ? m->summary_digest() : m->exr_digest();
  } else {
    return InvalidArgument("source", "set name or digest");
  }
  auto bytes = blobs_->Get(digest);
  if (!bytes.ok()) {
    if (bytes.status().code() == StatusCode::kNotFound)
      return NotFound("digest: no blob " + digest + " (evicted or never stored); resubmit the spec to recompute");
    if (bytes.status().code() == StatusCode::kDataLoss)
      return DataLoss("digest: blob " + digest + " failed its digest check and was dropped; resubmit to recompute");
    return bytes.status();
  }
  if (req.offset() < 0 || req.offset() > static_cast<int64_t>(bytes->size()))
    return InvalidArgument("offset", "must be in [0, " + std::to_string(bytes->size()) + "], got " +
                                         std::to_string(req.offset()));
  return Blob{digest, std::move(bytes).value()};
}

weft::v1::CacheStats JobManager::CacheStats() {
  const BlobStats b = blobs_->Stats();
  weft::v1::CacheStats s;
  s.set_entries(cache_->Stats().entries);
  s.set_bytes(b.bytes);
  s.set_capacity_bytes(b.capacity_bytes);
  s.set_evictions(b.evictions);
  s.set_corrupt_drops(b.corrupt_drops);
  std::lock_guard<std::mutex> l(mu_);
  s.set_hits(hits_);
  s.set_misses(misses_);
  s.set_joins(joins_);
  return s;
}

Job JobManager::Snapshot(const JobRecord& r) {
  Job j;
  j.set_name(r.id);
  j.set_state(ToApiState(r.state));
  weft::v1::StoredJob stored;
  if (stored.ParseFromString(r.spec)) {
    *j.mutable_spec() = stored.spec();
    j.set_display_name(stored.display_name());
  }
  j.set_priority(r.priority);
  for (const auto& [k, v] : r.labels) (*j.mutable_labels())[k] = v;
  j.set_request_id(r.request_id);
  j.set_cache_key(r.cache_key);
  *j.mutable_create_time() = FromMicros(r.create_time_us);
  *j.mutable_update_time() = FromMicros(r.update_time_us);
  j.set_error(r.error_message);
  auto* p = j.mutable_progress();
  p->set_tasks_done(r.tasks_done);
  p->set_tasks_total(r.task_count);
  p->set_stage(IsTerminal(r.state) ? weft::v1::Progress::DONE
               : r.state == JobState::kRunning ? weft::v1::Progress::RUNNING
                                               : weft::v1::Progress::QUEUED);
  if (!IsTerminal(r.state))
    if (auto stage = DependencyStage(r.id)) p->set_stage(*stage);
  std::shared_ptr<const PreparedJob> prepared;
  {
    std::lock_guard<std::mutex> l(mu_);
    auto it = prepared_.find(r.id);
    if (it != prepared_.end()) prepared = it->second;
    auto lit = live_.find(r.id);
    if (lit != live_.end()) {
      const LiveJob& lj = lit->second;
      uint64_t traced = lj.photons_done;
      for (const auto& [i, n] : lj.running) traced += n;
      p->set_photons_traced(traced);
      if (prepared) {
        p->set_error_estimate(prepared->CombinedError(lj.task_errors));
        p->set_photons_planned(prepared->photons_planned());
        if (!IsTerminal(r.state) && lj.started && traced > 0) {
          // core/accuracy's model (docs/accuracy.md): photons left at the running rate; with a
          // target error, the photons that reach it from error ~ C / sqrt(N) of the finished tasks.
          accuracy::EtaInput eta;
          eta.photons_done = traced;
          eta.photons_budget = prepared->photons_planned();
          eta.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - lj.first_start).count();
          eta.error = p->error_estimate();
          eta.error_photons = lj.photons_done;
          eta.target_error = stored.spec().accuracy().target_error();
          eta.time_budget_s = stored.spec().accuracy().time_budget_s();
          p->set_eta_s(accuracy::EtaSeconds(eta));
        }
      }
    }
  }
  if (r.state == JobState::kSucceeded && !r.result_digest.empty()) {
    auto m = Manifest(r.result_digest);
    if (m.ok()) {
      auto* res = j.mutable_result();
      res->set_exr_digest(m->exr_digest());
      res->set_exr_size(m->exr_size());
      res->set_summary_digest(m->summary_digest());
      res->set_summary_size(m->summary_size());
      res->set_photons(m->photons());
      res->set_error_estimate(m->error_estimate());
      p->set_error_estimate(m->error_estimate());
      p->set_eta_s(0);
      j.set_cache_hit(m->served_from_cache());
      if (!m->served_from_cache()) {
        p->set_photons_traced(m->has_photons_traced() ? m->photons_traced() : m->photons());
        p->set_photons_planned(std::max<uint64_t>(p->photons_planned(), m->photons()));
      } else {
        p->set_photons_traced(0);
        p->set_photons_planned(0);
      }
    }
  }
  return j;
}

void JobManager::DispatchLoop() {
  // Jobs left with every task done by a crash between the last task and FinishJob.
  if (auto ready = store_->ListJobsReadyToFinish(); ready.ok()) {
    for (const JobRecord& r : *ready) {
      auto p = PreparedFor(r);
      if (p.ok() && !(*p)->dependencies_provided()) {
        auto ready_deps = EnsureDependencies(r, **p);
        if (!ready_deps.ok() || !*ready_deps) {
          (void)store_->FailJob(r.id, ready_deps.ok() ? "the results of its dependencies are no longer cached; resubmit"
                                                      : ready_deps.status().ToString());
          continue;
        }
      }
      if (p.ok()) FinalizeJob(r.id, **p);
      else (void)store_->FailJob(r.id, p.status().ToString());
    }
  }
  const int64_t want = pool_->workers() + 1;  // claimed ahead: one spare so a worker never idles
  while (!stopping_) {
    const TaskPoolStats s = pool_->Stats();
    bool claimed_any = false;
    if (s.queued + s.running < want) {
      auto c = store_->ClaimNextTask(options_.worker_name);
      if (!c.ok()) {
        spdlog::warn("claim failed: {}", c.status().ToString());
      } else if (c->has_value()) {
        claimed_any = true;
        auto claimed = std::make_shared<ClaimedTask>(std::move(**c));
        if (ReadyOrPark(claimed)) SubmitClaimed(claimed);
      }
    }
    ServiceDependencies();
    if (!claimed_any) {
      std::unique_lock<std::mutex> l(change_mu_);
      const uint64_t v = version_.load();
      dispatch_cv_.wait_for(l, std::chrono::milliseconds(200), [&] { return stopping_.load() || version_.load() != v; });
    }
  }
}

void JobManager::RunClaimed(const ClaimedTask& c, const TaskContext& ctx) {
  const std::string& id = c.job.id;
  const TaskLease lease = c.lease();
  if (ctx.cancelled()) return;
  if (ctx.stopping()) {
    (void)store_->RequeueTask(lease, c.task.checkpoint, c.task.photons_done);
    return;
  }
  auto prepared_or = PreparedFor(c.job);
  if (!prepared_or.ok()) {
    spdlog::error("job {} failed: {}", id, prepared_or.status().ToString());
    (void)store_->FailJob(id, prepared_or.status().ToString());
    Notify();
    return;
  }
  const std::shared_ptr<const PreparedJob> prepared = *prepared_or;
  {
    std::lock_guard<std::mutex> l(mu_);
    LiveJob& lj = live_[id];
    if (!lj.started) {
      lj.started = true;
      lj.first_start = std::chrono::steady_clock::now();
      // After a restart: photons of the tasks finished before it.
      auto tasks = store_->ListTasks(id);
      if (tasks.ok())
        for (const TaskRecord& t : *tasks)
          if (t.state == TaskState::kSucceeded) lj.photons_done += static_cast<uint64_t>(t.photons_done);
    }
    lj.running[c.task.index] = 0;
  }
  if (c.task.index == 0 || c.task.attempts > 1)
    spdlog::info("job {} task {}/{} started (attempt {})", id, c.task.index, prepared->task_count(), c.task.attempts);
  Notify();

  // Job-level target error or time budget met by the finished tasks: skip (empty tally).
  bool skip = false;
  {
    weft::v1::StoredJob stored;
    stored.ParseFromString(c.job.spec);
    const auto& acc = stored.spec().accuracy();
    std::lock_guard<std::mutex> l(mu_);
    const LiveJob& lj = live_[id];
    const double err = prepared->CombinedError(lj.task_errors);
    if (acc.target_error() > 0 && err > 0 && err <= acc.target_error()) skip = true;
    if (acc.time_budget_s() > 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - lj.first_start).count() >= acc.time_budget_s() &&
        c.task.index > 0)
      skip = true;
  }
  TaskOutcome out;
  std::string latest_checkpoint = c.task.checkpoint;
  int64_t latest_photons = c.task.photons_done;
  if (!skip) {
    auto last_notify = std::chrono::steady_clock::now();
    // In-task checkpoints (docs/server.md): resume from the claimed task's last one, save every
    // checkpoint_interval_s (~2 s) and when stopped; a shutdown requeues the task with the latest.
    TaskCheckpointing ckpt;
    ckpt.resume = c.task.checkpoint;
    ckpt.interval_s = options_.checkpoint_interval_s;
    ckpt.save = [&](const std::string& bytes, uint64_t photons) {
      if (store_->SaveCheckpoint(lease, bytes, static_cast<int64_t>(photons)).ok()) {
        latest_checkpoint = bytes;
        latest_photons = static_cast<int64_t>(photons);
      }
    };
    auto r = prepared->RunTask(
        c.task.index, [&ctx] { return ctx.ShouldStop(); },
        [&](uint64_t done) {
          {
            std::lock_guard<std::mutex> l(mu_);
            live_[id].running[c.task.index] = done;
          }
          const auto now = std::chrono::steady_clock::now();
          if (now - last_notify > std::chrono::milliseconds(250)) {
            last_notify = now;
            Notify();
          }
        },
        ckpt);
    if (!r.ok()) {
      {
        std::lock_guard<std::mutex> l(mu_);
        live_[id].running.erase(c.task.index);
      }
      if (r.status().code() == StatusCode::kCancelled || ctx.ShouldStop()) {
        if (ctx.cancelled()) {
          spdlog::info("job {} task {} stopped: job cancelled", id, c.task.index);
        } else {
          spdlog::info("job {} task {} stopped by shutdown; requeued", id, c.task.index);
          (void)store_->RequeueTask(lease, latest_checkpoint, latest_photons);
        }
      } else {
        spdlog::error("job {} task {} failed: {}", id, c.task.index, r.status().ToString());
        (void)store_->FailJob(id, "task " + std::to_string(c.task.index) + ": " + r.status().ToString());
      }
      Notify();
      return;
    }
    out = std::move(r).value();
  }
  auto done = store_->CompleteTask(lease, out.tally, static_cast<int64_t>(out.photons));
  {
    std::lock_guard<std::mutex> l(mu_);
    LiveJob& lj = live_[id];
    lj.running.erase(c.task.index);
    if (done.ok()) {
      lj.photons_done += out.photons;
      if (out.error > 0) lj.task_errors.push_back(out.error);
    }
  }
  if (!done.ok()) {
    if (done.status().code() != StatusCode::kCancelled)
      spdlog::warn("job {} task {}: completing failed: {}", id, c.task.index, done.status().ToString());
    Notify();
    return;
  }
  if (*done == prepared->task_count()) FinalizeJob(id, *prepared);
  Notify();
}

void JobManager::FinalizeJob(const std::string& id, const PreparedJob& prepared) {
  auto tasks = store_->ListTasks(id);
  if (!tasks.ok()) {
    spdlog::error("job {}: listing tasks failed: {}", id, tasks.status().ToString());
    return;
  }
  std::vector<std::string> tallies(static_cast<size_t>(prepared.task_count()));
  for (const TaskRecord& t : *tasks)
    if (t.index >= 0 && t.index < prepared.task_count()) tallies[static_cast<size_t>(t.index)] = t.checkpoint;
  auto out = prepared.Finalize(tallies);
  auto fail = [&](const Status& s) {
    spdlog::error("job {} failed at finalisation: {}", id, s.ToString());
    (void)store_->FailJob(id, s.ToString());
    Notify();
  };
  if (!out.ok()) return fail(out.status());
  weft::v1::ResultManifest m;
  auto md = PutOutputs(prepared, *out, false, &m);
  if (!md.ok()) return fail(md.status());
  Status cs = cache_->Store(prepared.cache_key(), ResultSlot{0, 0}, static_cast<int64_t>(std::max<uint64_t>(1, out->photons)),
                            Deterministic(m));
  if (!cs.ok()) spdlog::warn("job {}: cache store failed: {}", id, cs.ToString());
  Status ss = StoreSlices(*slice_cache_, out->slices);
  if (!ss.ok()) spdlog::warn("job {}: slice cache store failed: {}", id, ss.ToString());
  auto fin = store_->FinishJob(id, *md);
  if (!fin.ok()) {
    spdlog::warn("job {}: finish failed: {}", id, fin.status().ToString());
    return;
  }
  {
    std::lock_guard<std::mutex> l(mu_);
    manifests_[*md] = m;
    prepared_.erase(id);  // terminal: snapshots read the manifest from now on
    live_.erase(id);
  }
  spdlog::info("job {} succeeded: photons={} error={:.4f} exr={} ({} bytes)", id, out->photons, out->error,
               m.exr_digest().substr(0, 12), out->exr.size());
  Notify();
}

StatusOr<std::string> JobManager::PutOutputs(const PreparedJob& prepared, const JobOutputs& out,
                                             bool served_from_cache, weft::v1::ResultManifest* m) {
  auto exr = blobs_->Put(out.exr);
  if (!exr.ok()) return exr.status();
  auto sum = blobs_->Put(out.summary);
  if (!sum.ok()) return sum.status();
  m->set_exr_digest(*exr);
  m->set_exr_size(static_cast<int64_t>(out.exr.size()));
  m->set_summary_digest(*sum);
  m->set_summary_size(static_cast<int64_t>(out.summary.size()));
  m->set_photons(out.photons);
  m->set_error_estimate(out.error);
  m->set_cache_key(prepared.cache_key());
  if (out.photons_traced) m->set_photons_traced(*out.photons_traced);
  // The cache entry holds the computed manifest; a job served from cache points to a copy.
  weft::v1::ResultManifest copy = *m;
  copy.set_served_from_cache(served_from_cache);
  return blobs_->Put(Deterministic(copy));
}

}  // namespace weft::server
