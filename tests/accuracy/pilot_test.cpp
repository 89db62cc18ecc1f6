// core/accuracy/pilot: a pilot of a small thread job fits a model whose prediction the job then
// meets when run with that target error.
#include "core/accuracy/pilot.h"

#include <gtest/gtest.h>

#include "tests/thread/thread_test_util.h"

namespace weft::accuracy {
namespace {

thread::ThreadJob SmallJob() {
  thread::ThreadJob job;
  job.model = thread::testing::OneBandModel(/*radius=*/50, /*sigma_s=*/0.1, /*sigma_a=*/0.01, /*g=*/0.8);
  job.grid = BrdfGrid::ThreadGrid(3, 12);  // 30-degree cells
  job.effects.surface = false;
  job.seed = 3;
  return job;
}

TEST(RunPilot, FitsAModelFromItsRounds) {
  PilotOptions o;
  o.seconds = 0.2;
  auto p = RunPilot(SmallJob(), o);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_GE(static_cast<int>(p->samples.size()), kPilotMinRounds);
  EXPECT_GE(p->photons, static_cast<uint64_t>(kPilotMinRounds) * 16 * kPilotPhotonsPerBatch);
  EXPECT_GT(p->model.error_constant, 0);
  EXPECT_GT(p->model.seconds_per_photon, 0);
  EXPECT_GE(p->model.setup_s, 0);
  EXPECT_EQ(p->model.threads, 1);
  // The model reproduces the pilot's own last error (it was fitted to it).
  EXPECT_NEAR(p->model.ErrorAt(static_cast<double>(p->photons)), p->error, 0.1 * p->error) << p->model.ToString();
}

// The error estimate at N photons is itself a Monte Carlo estimate; its relative spread over the
// many cells of the table is a few percent at the pilot's ~2e4 photons, so C^2 (hence the
// predicted photons) is good to ~10 %; the run stops at the first round (4096 photons) past the
// target. A prediction off by more than 1.5x either way is a broken model.
TEST(RunPilot, PredictsThePhotonsOfATargetRun) {
  PilotOptions o;
  o.seconds = 0.2;
  const thread::ThreadJob job = SmallJob();
  auto p = RunPilot(job, o);
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  const double target = p->error / 2;
  const Prediction pr = Predict(p->model, target, 1);
  thread::ThreadJob run = job;
  run.seed = 99;  // independent of the pilot
  run.accuracy.photons = 1ull << 30;
  run.accuracy.target_error = target;
  run.photons_per_batch = kPilotPhotonsPerBatch;
  auto r = thread::RunThreadJob(run);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->stopped_by_target);
  const double ratio = static_cast<double>(r->photons_launched) / pr.photons;
  EXPECT_GT(ratio, 1 / 1.5) << pr.ToString() << " actual " << r->photons_launched;
  EXPECT_LT(ratio, 1.5) << pr.ToString() << " actual " << r->photons_launched;
}

TEST(RunPilot, RejectsJobsItCannotModel) {
  thread::ThreadJob surface_only = SmallJob();
  surface_only.effects.volume = thread::VolumeEffect::kNone;
  auto a = RunPilot(surface_only, {});
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(a.status().message().find("effects.volume"), std::string::npos);

  thread::ThreadJob independent = SmallJob();
  independent.model.bands.push_back(thread::testing::HgBand(650, 0.1, 0.01, 0.8));
  independent.spectral = thread::SpectralMode::kIndependent;
  auto b = RunPilot(independent, {});
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("spectral_sampling"), std::string::npos);

  PilotOptions bad;
  bad.seconds = 0;
  EXPECT_NE(RunPilot(SmallJob(), bad).status().message().find("pilot_seconds"), std::string::npos);
  bad = {};
  bad.threads = 0;
  EXPECT_NE(RunPilot(SmallJob(), bad).status().message().find("threads"), std::string::npos);
}

}  // namespace
}  // namespace weft::accuracy
