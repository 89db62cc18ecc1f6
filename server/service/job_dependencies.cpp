// JobManager: jobs with dependencies (fabric jobs need the thread results of their yarns).
//
// A dependency is a job of its own kind with a cache key (PreparedJob::dependencies). Its result
// comes through the server's cache: a cached result is used as it is; a missing one is computed by
// a child job, submitted through Submit (so an identical queued or running job, e.g. the same
// thread of a concurrent fabric job, is joined, never computed twice). Until every dependency has
// a result the job's claimed tasks are parked by the dispatcher (claimed in the store, not in the
// pool: workers never block on them); then its PreparedJob gets the outputs and the tasks run.
// Parked tasks go back to the queue on Stop; after a crash RequeueRunning does it, and the next
// claim looks the dependencies up again. Stage: CACHE_CHECK from the submit until the lookups are
// done, QUEUED while waiting for child jobs.
#include <spdlog/spdlog.h>

#include "server/service/job_manager.h"

namespace weft::server {

void JobManager::BeginDependencyCheck(const std::string& job_id) {
  {
    std::lock_guard<std::mutex> l(dep_mu_);
    dep_checks_.push_back(job_id);
    dep_stage_[job_id] = weft::v1::Progress::CACHE_CHECK;
  }
  Notify();
}

Status JobManager::CheckDependencyLimits(const PreparedJob& prepared) {
  for (const JobDependency& d : prepared.dependencies()) {
    auto p = PrepareSpec(d.spec);
    if (!p.ok()) return p.status();
    if ((*p)->photons_planned() > options_.max_photons_per_job)
      return ResourceExhausted("the " + d.label + " job's photon budget, " + std::to_string((*p)->photons_planned()) +
                               ", exceeds this server's limit of " + std::to_string(options_.max_photons_per_job) +
                               " photons per job (--max-photons-per-job)");
  }
  return Status::Ok();
}

std::optional<weft::v1::Progress::Stage> JobManager::DependencyStage(const std::string& job_id) {
  std::lock_guard<std::mutex> l(dep_mu_);
  auto it = dep_stage_.find(job_id);
  if (it == dep_stage_.end()) return std::nullopt;
  return it->second;
}

void JobManager::SubmitClaimed(const std::shared_ptr<ClaimedTask>& claimed) {
  PoolTask t;
  t.job_id = claimed->task.job_id;
  t.index = claimed->task.index;
  t.priority = claimed->job.priority;
  t.run = [this, claimed](const TaskContext& ctx) { RunClaimed(*claimed, ctx); };
  t.on_drop = [this, claimed]() {
    // Dropped unrun: job cancelled (nothing to do) or pool stopping (back to the queue).
    if (stopping_) (void)store_->RequeueTask(claimed->lease(), claimed->task.checkpoint, claimed->task.photons_done);
  };
  Status st = pool_->Submit(std::move(t));
  if (!st.ok()) (void)store_->RequeueTask(claimed->lease(), claimed->task.checkpoint, claimed->task.photons_done);
}

bool JobManager::ReadyOrPark(const std::shared_ptr<ClaimedTask>& claimed) {
  auto p = PreparedFor(claimed->job);
  if (!p.ok() || (*p)->dependencies().empty() || (*p)->dependencies_provided()) return true;  // (errors: RunClaimed)
  std::lock_guard<std::mutex> l(dep_mu_);
  parked_[claimed->job.id].push_back(claimed);
  return false;
}

StatusOr<bool> JobManager::EnsureDependencies(const JobRecord& job, const PreparedJob& prepared) {
  if (prepared.dependencies_provided()) return true;
  const std::vector<JobDependency> deps = prepared.dependencies();
  std::vector<JobOutputs> outputs(deps.size());
  bool all = true;
  for (size_t i = 0; i < deps.size(); ++i) {
    const JobDependency& d = deps[i];
    std::string digest = LookupCache(d.cache_key);
    std::string child;
    {
      std::lock_guard<std::mutex> l(dep_mu_);
      auto it = children_.find(job.id);
      if (it != children_.end() && it->second.count(d.cache_key)) child = it->second.at(d.cache_key);
    }
    bool child_active = false;
    if (digest.empty() && !child.empty()) {
      auto c = store_->GetJob(child);
      if (c.ok() && c->state == JobState::kSucceeded) digest = c->result_digest;
      else if (c.ok() && (c->state == JobState::kFailed || c->state == JobState::kCancelled))
        return FailedPrecondition("its " + d.label + " job " + child + " ended " + JobStateName(c->state) +
                                  (c->error_message.empty() ? "" : ": " + c->error_message));
      else if (c.ok()) child_active = true;
    }
    if (!digest.empty()) {
      auto m = Manifest(digest);
      StatusOr<std::string> exr = m.ok() ? blobs_->Get(m->exr_digest()) : StatusOr<std::string>(m.status());
      StatusOr<std::string> sum = m.ok() ? blobs_->Get(m->summary_digest()) : StatusOr<std::string>(m.status());
      if (exr.ok() && sum.ok()) {
        outputs[i].exr = std::move(exr).value();
        outputs[i].summary = std::move(sum).value();
        outputs[i].photons = m->photons();
        outputs[i].error = m->error_estimate();
        continue;
      }
      spdlog::warn("job {}: the {} result {} is unusable ({}); recomputing it", job.id, d.label, digest.substr(0, 12),
                   (exr.ok() ? sum.status() : exr.status()).ToString());
    }
    all = false;
    if (child_active) continue;
    // Missing: a child job computes it (Submit joins an identical active job or answers from the cache).
    weft::v1::SubmitJobRequest req;
    *req.mutable_spec() = d.spec;
    req.set_priority(job.priority);
    (*req.mutable_labels())["weft.parent"] = job.id;
    (*req.mutable_labels())["weft.role"] = d.label;
    req.set_display_name(d.label + " of " + job.id);
    auto r = Submit(req);
    if (!r.ok()) {
      if (stopping_) return false;
      return Status(r.status().code(), "submitting its " + d.label + " job: " + r.status().message());
    }
    spdlog::info("job {}: {} {} ({})", job.id, d.label,
                 r->cache_hit() ? "answered from the cache" : "computed by job", r->name());
    std::lock_guard<std::mutex> l(dep_mu_);
    children_[job.id][d.cache_key] = r->name();  // a child answered from the cache: used on the next round
  }
  if (!all) return false;
  WEFT_RETURN_IF_ERROR(prepared.ProvideDependencies(outputs));
  spdlog::info("job {}: the results of its {} dependenc{} are in; its tasks can run", job.id, deps.size(),
               deps.size() == 1 ? "y" : "ies");
  return true;
}

void JobManager::ServiceDependencies() {
  std::vector<std::string> checks;
  std::map<std::string, std::vector<std::shared_ptr<ClaimedTask>>> parked;
  {
    std::lock_guard<std::mutex> l(dep_mu_);
    checks.swap(dep_checks_);
    for (const auto& [id, tasks] : parked_) parked[id];  // the job ids; tasks stay until released
  }
  auto fail = [this](const std::string& id, const Status& s) {
    spdlog::error("job {} failed: {}", id, s.ToString());
    (void)store_->FailJob(id, s.ToString());
    std::lock_guard<std::mutex> l(dep_mu_);
    parked_.erase(id);
    dep_stage_.erase(id);
    children_.erase(id);
  };
  bool changed = false;
  for (const std::string& id : checks) {
    auto job = store_->GetJob(id);
    if (job.ok() && !IsTerminal(job->state)) {
      auto p = PreparedFor(*job);
      if (!p.ok()) {
        fail(id, p.status());
      } else if (auto r = EnsureDependencies(*job, **p); !r.ok()) {
        fail(id, r.status());
      } else {
        std::lock_guard<std::mutex> l(dep_mu_);
        if (*r) dep_stage_.erase(id);
        else dep_stage_[id] = weft::v1::Progress::QUEUED;
      }
    } else {
      std::lock_guard<std::mutex> l(dep_mu_);
      dep_stage_.erase(id);
    }
    changed = true;
  }
  for (const auto& [id, unused] : parked) {
    auto job = store_->GetJob(id);
    std::vector<std::shared_ptr<ClaimedTask>> release;
    if (!job.ok() || IsTerminal(job->state)) {  // cancelled or failed: the store has cancelled the tasks
      std::lock_guard<std::mutex> l(dep_mu_);
      parked_.erase(id);
      dep_stage_.erase(id);
      children_.erase(id);
      changed = true;
      continue;
    }
    auto p = PreparedFor(*job);
    if (!p.ok()) {
      fail(id, p.status());
      changed = true;
      continue;
    }
    auto r = EnsureDependencies(*job, **p);
    if (!r.ok()) {
      fail(id, r.status());
      changed = true;
      continue;
    }
    {
      std::lock_guard<std::mutex> l(dep_mu_);
      if (*r) {
        release.swap(parked_[id]);
        parked_.erase(id);
        dep_stage_.erase(id);
        children_.erase(id);
      } else if (!dep_stage_.count(id)) {
        dep_stage_[id] = weft::v1::Progress::QUEUED;
      }
    }
    for (const auto& c : release) SubmitClaimed(c);
    changed = changed || !release.empty();
  }
  if (changed) Notify();
}

void JobManager::RequeueParked() {
  std::map<std::string, std::vector<std::shared_ptr<ClaimedTask>>> parked;
  {
    std::lock_guard<std::mutex> l(dep_mu_);
    parked.swap(parked_);
  }
  for (const auto& [id, tasks] : parked)
    for (const auto& c : tasks) (void)store_->RequeueTask(c->lease(), c->task.checkpoint, c->task.photons_done);
}

}  // namespace weft::server
