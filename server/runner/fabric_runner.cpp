// The fabric-job runner (fabric_runner.h): dependencies on the yarns' thread jobs, tasks over
// incident cells, exact tallies, Finalize through core/fabric/fabric_job.h.
#include "server/runner/fabric_runner.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "core/io/exr_brdf.h"
#include "proto/convert/job_convert.h"
#include "proto/convert/thread_convert.h"
#include "server/cache/canonical.h"

namespace weft::server {
namespace {

// Prefixes a convert error's field path with `prefix` (the path within SubmitJobRequest).
Status Prefixed(const Status& s, const std::string& prefix) {
  if (s.code() != StatusCode::kInvalidArgument) return s;
  return Status(s.code(), prefix + s.message());
}

// ---- Task tallies: the filled cells of a FabricMcResult as exact little-endian bytes ----

constexpr char kTallyMagic[] = "weft-fabric-cells 1";

class Writer {
 public:
  void U64(uint64_t v) {
    for (int i = 0; i < 8; ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
  void F64(double v) { U64(std::bit_cast<uint64_t>(v)); }
  void Bytes(const std::string& s) { out_ += s; }
  std::string Take() { return std::move(out_); }

 private:
  std::string out_;
};

class Reader {
 public:
  explicit Reader(const std::string& s) : s_(s) {}
  bool U64(uint64_t* v) {
    if (pos_ + 8 > s_.size()) return false;
    uint64_t x = 0;
    for (int i = 0; i < 8; ++i) x |= static_cast<uint64_t>(static_cast<unsigned char>(s_[pos_ + i])) << (8 * i);
    pos_ += 8;
    *v = x;
    return true;
  }
  bool F64(double* v) {
    uint64_t x;
    if (!U64(&x)) return false;
    *v = std::bit_cast<double>(x);
    return true;
  }
  bool Expect(const std::string& lit) {
    if (s_.compare(pos_, lit.size(), lit) != 0) return false;
    pos_ += lit.size();
    return true;
  }
  bool done() const { return pos_ == s_.size(); }

 private:
  const std::string& s_;
  size_t pos_ = 0;
};

std::string EncodeCells(const fabric::FabricMcResult& r) {
  Writer w;
  w.Bytes(kTallyMagic);
  const size_t n_out = r.grid.outgoing_bins(), K = r.bands(), row = n_out * K;
  const auto& c = r.counters;
  for (uint64_t v : {c.rays, c.hits, c.escaped_top, c.escaped_bottom, c.absorbed, c.roulette_kills,
                     c.lost_bounce_limit, c.lost_wrap_limit, c.inside_hits, c.max_bounces})
    w.U64(v);
  uint64_t filled = 0;
  for (uint8_t f : r.incident_filled) filled += f ? 1 : 0;
  w.U64(filled);
  for (size_t cell = 0; cell < r.incident_filled.size(); ++cell) {
    if (!r.incident_filled[cell]) continue;
    w.U64(cell);
    w.F64(r.direct_fraction[cell]);
    for (size_t k = 0; k < K; ++k) {
      const auto& f = r.fractions[cell * K + k];
      for (double v : {f.reflected, f.reflected_se, f.transmitted, f.transmitted_se, f.absorbed, f.absorbed_se}) w.F64(v);
    }
    for (size_t i = 0; i < row; ++i) w.F64(r.value[cell * row + i]);
    for (size_t i = 0; i < row; ++i) w.F64(r.se[cell * row + i]);
    // The direct part is non-zero in a few outgoing cells only: (index, value) pairs.
    uint64_t nz = 0;
    for (size_t i = 0; i < row; ++i) nz += r.direct_value[cell * row + i] != 0 ? 1 : 0;
    w.U64(nz);
    for (size_t i = 0; i < row; ++i)
      if (r.direct_value[cell * row + i] != 0) {
        w.U64(i);
        w.F64(r.direct_value[cell * row + i]);
      }
  }
  return w.Take();
}

// Decodes one task's tally into `part` (an EmptyFabricResult of the job).
Status DecodeCells(const std::string& bytes, fabric::FabricMcResult* part) {
  Reader rd(bytes);
  const auto bad = [](const std::string& why) { return DataLoss("fabric task tally: " + why); };
  if (!rd.Expect(kTallyMagic)) return bad("unknown format");
  const size_t n_in = part->grid.incident_bins(), K = part->bands(), row = part->grid.outgoing_bins() * K;
  auto& c = part->counters;
  for (uint64_t* v : {&c.rays, &c.hits, &c.escaped_top, &c.escaped_bottom, &c.absorbed, &c.roulette_kills,
                      &c.lost_bounce_limit, &c.lost_wrap_limit, &c.inside_hits, &c.max_bounces})
    if (!rd.U64(v)) return bad("truncated counters");
  uint64_t filled;
  if (!rd.U64(&filled) || filled > n_in) return bad("bad cell count");
  for (uint64_t j = 0; j < filled; ++j) {
    uint64_t cell;
    if (!rd.U64(&cell) || cell >= n_in || part->incident_filled[cell]) return bad("bad cell index");
    part->incident_filled[cell] = 1;
    if (!rd.F64(&part->direct_fraction[cell])) return bad("truncated");
    for (size_t k = 0; k < K; ++k) {
      auto& f = part->fractions[cell * K + k];
      for (double* v : {&f.reflected, &f.reflected_se, &f.transmitted, &f.transmitted_se, &f.absorbed, &f.absorbed_se})
        if (!rd.F64(v)) return bad("truncated fractions");
    }
    for (size_t i = 0; i < row; ++i)
      if (!rd.F64(&part->value[cell * row + i])) return bad("truncated values");
    for (size_t i = 0; i < row; ++i)
      if (!rd.F64(&part->se[cell * row + i])) return bad("truncated errors");
    uint64_t nz;
    if (!rd.U64(&nz) || nz > row) return bad("bad direct count");
    for (uint64_t q = 0; q < nz; ++q) {
      uint64_t i;
      if (!rd.U64(&i) || i >= row || !rd.F64(&part->direct_value[cell * row + i])) return bad("bad direct entry");
    }
  }
  if (!rd.done()) return bad("trailing bytes");
  return Status::Ok();
}

void EncodeAxis(CanonicalEncoder& e, const char* name, const BrdfAxis& a) {
  e.BeginList(name);
  for (double x : a.edges()) e.Double("", x == 0 ? 0.0 : x);
  e.End();
}

class FabricPreparedJob final : public PreparedJob {
 public:
  FabricPreparedJob(weft::v1::JobSpec spec, convert::ConvertedFabricJob conv, RunnerOptions opt)
      : spec_(std::move(spec)), conv_(std::move(conv)), opt_(opt) {
    cells_ = fabric::SplitIncidentCells(conv_.job, std::max<uint64_t>(16, opt_.photons_per_task));
  }

  Status Init(const JobRunner& thread_runner) {
    const char* yarns[2] = {"warp", "weft"};
    std::string keys[2];
    for (int y = 0; y < 2; ++y) {
      auto p = thread_runner.Prepare(conv_.yarn_thread_spec[y]);
      if (!p.ok()) return Prepared(p.status(), y);
      keys[y] = (*p)->cache_key();
      yarn_dep_[y] = -1;
      for (size_t d = 0; d < deps_.size(); ++d)
        if (deps_[d].cache_key == keys[y]) yarn_dep_[y] = static_cast<int>(d);
      if (yarn_dep_[y] < 0) {
        yarn_dep_[y] = static_cast<int>(deps_.size());
        deps_.push_back({conv_.yarn_thread_spec[y], keys[y], std::string(yarns[y]) + " thread"});
      }
    }
    const fabric::FabricJob& j = conv_.job;
    const FabricGeometry& g = j.geometry;
    CanonicalEncoder e(kServiceModelVersion);
    e.String("kind", "fabric").String("fabric_model", fabric::kFabricModelVersion);
    e.BeginRecord("threads").String("warp", keys[0]).String("weft", keys[1]).End();
    e.BeginRecord("geometry");
    e.BeginList("weave");
    for (int p = 0; p < g.weave().picks(); ++p) {
      e.BeginList("");
      for (int en = 0; en < g.weave().ends(); ++en) e.Bool("", g.weave().WarpUp(p, en));
      e.End();
    }
    e.End();
    e.Double("warp_radius_um", g.params().warp.radius_um).Double("weft_radius_um", g.params().weft.radius_um);
    e.Double("end_spacing_um", g.end_spacing_um()).Double("pick_spacing_um", g.pick_spacing_um());
    e.Double("warp_crimp_um", g.warp_crimp_um() + 0.0).Double("weft_crimp_um", g.weft_crimp_um() + 0.0);
    e.End();
    e.BeginRecord("grid");
    EncodeAxis(e, "theta_in", j.grid.theta_in);
    EncodeAxis(e, "phi_in", j.grid.phi_in);
    EncodeAxis(e, "theta_out", j.grid.theta_out);
    EncodeAxis(e, "phi_out", j.grid.phi_out);
    e.End();
    e.Uint("rays_per_cell", j.rays_per_cell).Uint("seed", j.seed).Int("max_bounces", j.max_bounces);
    auto key = e.CacheKey();
    if (!key.ok()) return Prefixed(key.status(), "spec.fabric.");
    key_ = *key;
    return Status::Ok();
  }

  const std::string& cache_key() const override { return key_; }
  int32_t task_count() const override { return static_cast<int32_t>(cells_.size()); }
  uint64_t photons_planned() const override { return conv_.job.rays_per_cell * conv_.job.grid.incident_bins(); }
  std::vector<JobDependency> dependencies() const override { return deps_; }

  bool dependencies_provided() const override {
    std::lock_guard<std::mutex> l(mu_);
    return optics_[0] != nullptr;
  }

  Status ProvideDependencies(const std::vector<JobOutputs>& results) const override {
    std::lock_guard<std::mutex> l(mu_);
    if (optics_[0]) return Status::Ok();
    if (results.size() != deps_.size())
      return Internal("fabric job: " + std::to_string(results.size()) + " dependency results for " +
                      std::to_string(deps_.size()));
    std::shared_ptr<const fabric::YarnOptics> built[2];
    for (int y = 0; y < 2; ++y) {
      const int d = yarn_dep_[y];
      if (y == 1 && yarn_dep_[1] == yarn_dep_[0]) {
        built[1] = built[0];
        continue;
      }
      auto in = ThreadInputFromOutputs(deps_[d].spec, results[d]);
      if (!in.ok()) return in.status();
      auto o = fabric::BuildYarnOptics(std::move(in).value());
      if (!o.ok()) return o.status();
      built[y] = *o;
    }
    optics_[0] = built[0];
    optics_[1] = built[1];
    return Status::Ok();
  }

  StatusOr<TaskOutcome> RunTask(int32_t index, const std::function<bool()>& should_stop,
                                const TaskProgressFn& progress) const override {
    if (index < 0 || index >= task_count()) return InvalidArgument("index", "no such task");
    auto [warp, weft] = Optics();
    if (!warp) return FailedPrecondition("fabric job: the thread results of its yarns are not provided yet");
    std::atomic<bool> stop{false}, done{false};
    // RunFabricMonteCarlo polls an atomic between cells; this thread turns should_stop into it.
    std::thread poller;
    if (should_stop)
      poller = std::thread([&] {
        while (!done.load()) {
          if (should_stop()) {
            stop.store(true);
            return;
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
      });
    const auto t0 = std::chrono::steady_clock::now();
    auto r = fabric::RunFabricCells(conv_.job, *warp, *weft, cells_[index], 1, &stop);
    done.store(true);
    if (poller.joinable()) poller.join();
    if (!r.ok()) return r.status();
    TaskOutcome out;
    out.photons = r->counters.rays;
    out.tally = EncodeCells(*r);
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (progress) progress(out.photons);
    return out;
  }

  double CombinedError(const std::vector<double>&) const override { return 0; }

  StatusOr<JobOutputs> Finalize(const std::vector<std::string>& tallies) const override {
    if (static_cast<int32_t>(tallies.size()) != task_count())
      return Internal("Finalize: " + std::to_string(tallies.size()) + " tallies for " +
                      std::to_string(task_count()) + " tasks");
    auto [warp, weft] = Optics();
    if (!warp) return FailedPrecondition("fabric job: the thread results of its yarns are not provided yet");
    const auto& wl = warp->input.table.metadata().wavelengths_nm;
    fabric::FabricMcResult total = fabric::EmptyFabricResult(conv_.job, wl);
    for (size_t i = 0; i < tallies.size(); ++i) {
      if (tallies[i].empty()) return Internal("Finalize: fabric task " + std::to_string(i) + " has no tally");
      fabric::FabricMcResult part = fabric::EmptyFabricResult(conv_.job, wl);
      WEFT_RETURN_IF_ERROR(DecodeCells(tallies[i], &part));
      WEFT_RETURN_IF_ERROR(fabric::AddFabricCells(part, &total));
    }
    auto out = fabric::AssembleFabricOutputs(
        conv_.job, *warp, *weft, std::move(total),
        {{"model_version", std::string("\"") + kServiceModelVersion + "\""}, {"cache_key", "\"" + key_ + "\""}},
        {{"tasks", std::to_string(task_count())}});
    if (!out.ok()) return out.status();
    auto exr = BrdfExrBytes(out->table);
    if (!exr.ok()) return exr.status();
    JobOutputs o;
    o.exr = std::move(exr).value();
    o.summary = out->summary;
    o.photons = out->mc.counters.rays;
    o.error = out->worst_band_error;
    return o;
  }

 private:
  Status Prepared(const Status& s, int yarn) const {
    const auto& ref = (yarn == 0 ? spec_.fabric().geometry().warp() : spec_.fabric().geometry().weft()).thread_ref();
    if (s.code() != StatusCode::kInvalidArgument) return s;
    return Status(s.code(), "spec.fabric.threads[\"" + ref + "\"] (the " + (yarn == 0 ? "warp" : "weft") +
                                "'s thread job): " + s.message());
  }

  std::pair<std::shared_ptr<const fabric::YarnOptics>, std::shared_ptr<const fabric::YarnOptics>> Optics() const {
    std::lock_guard<std::mutex> l(mu_);
    return {optics_[0], optics_[1]};
  }

  weft::v1::JobSpec spec_;
  convert::ConvertedFabricJob conv_;
  RunnerOptions opt_;
  std::vector<std::vector<int>> cells_;
  std::vector<JobDependency> deps_;
  int yarn_dep_[2] = {0, 0};
  std::string key_;
  mutable std::mutex mu_;
  mutable std::shared_ptr<const fabric::YarnOptics> optics_[2];  // guarded by mu_
};

class FabricJobRunner final : public JobRunner {
 public:
  explicit FabricJobRunner(RunnerOptions o) : opt_(o), threads_(MakeThreadJobRunner(o)) {}
  StatusOr<std::shared_ptr<const PreparedJob>> Prepare(const weft::v1::JobSpec& spec) const override {
    if (!spec.has_fabric()) return InvalidArgument("spec.fabric", "required");
    WEFT_RETURN_IF_ERROR(Prefixed(convert::ValidateFabricJobSpecFields(spec), "spec."));
    auto conv = convert::FabricJobFromProto(spec.fabric());
    if (!conv.ok()) return Prefixed(conv.status(), "spec.fabric.");
    auto job = std::make_shared<FabricPreparedJob>(spec, std::move(conv).value(), opt_);
    WEFT_RETURN_IF_ERROR(job->Init(*threads_));
    return std::shared_ptr<const PreparedJob>(std::move(job));
  }

 private:
  RunnerOptions opt_;
  std::unique_ptr<JobRunner> threads_;
};

class AnyJobRunner final : public JobRunner {
 public:
  explicit AnyJobRunner(RunnerOptions o) : threads_(MakeThreadJobRunner(o)), fabrics_(MakeFabricJobRunner(o)) {}
  StatusOr<std::shared_ptr<const PreparedJob>> Prepare(const weft::v1::JobSpec& spec) const override {
    switch (spec.kind_case()) {
      case weft::v1::JobSpec::kThread: return threads_->Prepare(spec);
      case weft::v1::JobSpec::kFabric: return fabrics_->Prepare(spec);
      default: return InvalidArgument("spec", "set thread (a thread job) or fabric (a fabric job)");
    }
  }

 private:
  std::unique_ptr<JobRunner> threads_, fabrics_;
};

}  // namespace

StatusOr<std::string> BrdfExrBytes(const TabulatedBrdf& table) {
  static std::atomic<uint64_t> counter{0};
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("weft-fabric-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1)) +
                             ".exr"))
                               .string();
  WEFT_RETURN_IF_ERROR(WriteBrdfExr(table, path));
  std::ifstream in(path, std::ios::binary);
  std::ostringstream buf;
  buf << in.rdbuf();
  const bool ok = in.good() || in.eof();
  in.close();
  std::error_code ec;
  std::filesystem::remove(path, ec);
  if (!ok) return Status(StatusCode::kUnavailable, "reading back " + path);
  return buf.str();
}

StatusOr<fabric::ThreadInput> ThreadInputFromOutputs(const weft::v1::JobSpec& thread_spec, const JobOutputs& outputs) {
  fabric::ThreadInput in;
  auto conv = convert::ThreadJobFromProto(thread_spec);
  if (!conv.ok()) return conv.status();
  in.job = std::move(conv->job);
  auto table = ReadBrdfExrFromMemory(outputs.exr, "thread result");
  if (!table.ok()) return table.status();
  in.table = std::move(table).value();
  // R + T per inclination bin and band from summary.json's "fractions" (17 significant digits:
  // the same doubles as the engine's).
  google::protobuf::Struct doc;
  if (!google::protobuf::util::JsonStringToMessage(outputs.summary, &doc).ok())
    return DataLoss("thread result: summary.json does not parse");
  const size_t K = in.table.bands();
  std::vector<double> rt;
  int alpha_bins = 0;
  auto fit = doc.fields().find("fractions");
  if (fit != doc.fields().end())
    for (const auto& a : fit->second.list_value().values()) {
      const auto& bands = a.struct_value().fields().find("bands");
      if (bands == a.struct_value().fields().end() || static_cast<size_t>(bands->second.list_value().values_size()) != K)
        return DataLoss("thread result: summary.json fractions do not have " + std::to_string(K) + " bands");
      for (const auto& b : bands->second.list_value().values()) {
        const auto& f = b.struct_value().fields();
        auto r = f.find("reflected"), t = f.find("transmitted");
        if (r == f.end() || t == f.end()) return DataLoss("thread result: summary.json fraction without reflected/transmitted");
        rt.push_back(r->second.number_value() + t->second.number_value());
      }
      ++alpha_bins;
    }
  in.albedo = fabric::ThreadAlbedo(rt, alpha_bins, K, in.table.grid().theta_in.bins());
  return in;
}

std::unique_ptr<JobRunner> MakeFabricJobRunner(RunnerOptions options) {
  return std::make_unique<FabricJobRunner>(options);
}

std::unique_ptr<JobRunner> MakeJobRunner(RunnerOptions options) { return std::make_unique<AnyJobRunner>(options); }

}  // namespace weft::server
