// The slice cache through JobManager in-process (a real data directory, workers, the store): a
// subset of a cached result is answered at submit with no photon traced, and an overlapping
// request computes only its missing directions or bands (photon counters, tasks, the summary's
// slice counts), with the served slices equal bit for bit to the job that computed them.
#include <gtest/gtest.h>

#include <string>

#include "core/io/exr_brdf.h"
#include "proto/convert/thread_convert.h"
#include "server/service/job_manager.h"
#include "tests/server/temp_dir.h"

namespace weft::server {
namespace {

constexpr uint64_t kPhotons = 8192;

weft::v1::JobSpec Spec(const std::string& effects) {
  auto s = convert::ParseJobSpecJson(R"({
    "thread": {"radius_um": 60,
      "medium": {"host_index": 1.557,
        "particles": [{"name": "wax", "n": {"values": [1.45]}, "radius_um": 0.5, "volume_fraction": 0.03}]}},
    "spectral_grid": {"wavelengths_nm": [450, 550, 650]},
    "output_grid": {"resolution_deg": 30},
    "accuracy": {"photons": 8192}, "seed": 3,
    "effects": )" + effects + "}");
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return *s;
}

class SliceService : public ::testing::Test {
 protected:
  void SetUp() override {
    ManagerOptions o;
    o.data_dir = dir_.Sub("data");
    o.workers = 2;
    o.runner.photons_per_task = 4096;
    auto m = JobManager::Open(o);
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    manager_ = std::move(m).value();
  }

  weft::v1::Job Run(const weft::v1::JobSpec& spec) {
    weft::v1::SubmitJobRequest req;
    *req.mutable_spec() = spec;
    auto job = manager_->Submit(req);
    EXPECT_TRUE(job.ok()) << job.status().ToString();
    if (!job.ok()) return {};
    weft::v1::Job j = *job;
    weft::testing::PollUntil(
        [&] {
          auto g = manager_->Get(j.name());
          if (g.ok()) j = *g;
          return j.state() == weft::v1::Job::SUCCEEDED || j.state() == weft::v1::Job::FAILED ||
                 j.state() == weft::v1::Job::CANCELLED;
        },
        std::chrono::seconds(120));
    EXPECT_EQ(j.state(), weft::v1::Job::SUCCEEDED) << j.error();
    return j;
  }

  std::string Read(const weft::v1::Job& j, weft::v1::ResultBlob blob) {
    weft::v1::ReadResultRequest r;
    r.set_name(j.name());
    r.set_blob(blob);
    auto b = manager_->ReadResult(r);
    EXPECT_TRUE(b.ok()) << b.status().ToString();
    return b.ok() ? b->bytes : "";
  }

  TabulatedBrdf Table(const weft::v1::Job& j) {
    auto t = ReadBrdfExrFromMemory(Read(j, weft::v1::EXR), j.name());
    EXPECT_TRUE(t.ok()) << t.status().ToString();
    return std::move(t).value();
  }

  // A number field of the summary (`"name": value`), -1 if absent.
  double SummaryNumber(const weft::v1::Job& j, const std::string& name) {
    const std::string s = Read(j, weft::v1::SUMMARY);
    const size_t at = s.find("\"" + name + "\": ");
    return at == std::string::npos ? -1 : std::stod(s.substr(at + name.size() + 4));
  }

  // Values of incident cell (ti, pi), band `band` of a table, as floats.
  static std::vector<float> Cell(const TabulatedBrdf& t, size_t ti, size_t pi, size_t band) {
    std::vector<float> v;
    for (size_t to = 0; to < t.grid().theta_out.bins(); ++to)
      for (size_t po = 0; po < t.grid().phi_out.bins(); ++po) v.push_back(t.value(ti, pi, to, po, band));
    return v;
  }

  testing::TempDir dir_;
  std::unique_ptr<JobManager> manager_;
};

TEST_F(SliceService, SubsetOfACachedResultIsServedWithNoPhotonTraced) {
  const weft::v1::Job full = Run(Spec(R"({"band_wavelengths_nm": [450, 650]})"));
  EXPECT_FALSE(full.cache_hit());
  EXPECT_GE(full.progress().photons_traced(), kPhotons);
  // One direction (theta 45, phi 75: cell ti 1, pi 2 of the 30-degree grid) and one band.
  weft::v1::SubmitJobRequest req;
  *req.mutable_spec() = Spec(R"({"band_wavelengths_nm": [650], "incident_directions": [{"theta_deg": 45, "phi_deg": 75}]})");
  auto sub = manager_->Submit(req);
  ASSERT_TRUE(sub.ok()) << sub.status().ToString();
  EXPECT_EQ(sub->state(), weft::v1::Job::SUCCEEDED);  // answered at submit
  EXPECT_TRUE(sub->cache_hit());
  EXPECT_EQ(sub->progress().photons_traced(), 0u);
  EXPECT_EQ(SummaryNumber(*sub, "photons_traced"), 0);
  EXPECT_EQ(SummaryNumber(*sub, "slices_served"), 1);
  EXPECT_EQ(SummaryNumber(*sub, "slices_computed"), 0);
  // The served values are the full job's, bit for bit (650 nm is band 1 there, band 0 here).
  const TabulatedBrdf a = Table(full), b = Table(*sub);
  EXPECT_EQ(Cell(b, 1, 2, 0), Cell(a, 1, 2, 1));
  // The other cells of the subset are zero.
  for (float x : Cell(b, 0, 0, 0)) EXPECT_EQ(x, 0.0f);
}

TEST_F(SliceService, OverlapComputesOnlyTheMissingBands) {
  const std::string dirs = R"("incident_directions": [{"theta_deg": 45, "phi_deg": 75}, {"theta_deg": 100, "phi_deg": 200}])";
  const weft::v1::Job first = Run(Spec(R"({"band_wavelengths_nm": [450, 550], )" + dirs + "}"));
  const weft::v1::Job second = Run(Spec(R"({"band_wavelengths_nm": [550, 650], )" + dirs + "}"));
  EXPECT_FALSE(second.cache_hit());
  // One run: both directions x 650 nm, kPhotons photons in 2 tasks of 4096.
  EXPECT_EQ(SummaryNumber(second, "slices_served"), 2);
  EXPECT_EQ(SummaryNumber(second, "slices_computed"), 2);
  EXPECT_EQ(SummaryNumber(second, "slices_continued"), 0);
  EXPECT_EQ(second.progress().tasks_total(), 2);
  EXPECT_GE(second.progress().photons_traced(), kPhotons);
  EXPECT_LT(second.progress().photons_traced(), kPhotons + 64);
  EXPECT_EQ(SummaryNumber(second, "photons_traced"), second.progress().photons_traced());
  const TabulatedBrdf a = Table(first), b = Table(second);
  // 550 nm served from the first job; 650 nm computed (non-zero, not a copy of 550).
  EXPECT_EQ(Cell(b, 1, 2, 0), Cell(a, 1, 2, 1));
  EXPECT_NE(Cell(b, 1, 2, 1), Cell(b, 1, 2, 0));
  double sum = 0;
  for (float x : Cell(b, 1, 2, 1)) sum += x;
  EXPECT_GT(sum, 0);
}

TEST_F(SliceService, OverlapComputesOnlyTheMissingDirections) {
  const weft::v1::Job first = Run(Spec(
      R"({"band_wavelengths_nm": [450], "incident_directions": [{"theta_deg": 45, "phi_deg": 75}, {"theta_deg": 100, "phi_deg": 200}]})"));
  const weft::v1::Job second = Run(Spec(
      R"({"band_wavelengths_nm": [450], "incident_directions": [{"theta_deg": 100, "phi_deg": 200}, {"theta_deg": 15, "phi_deg": 15}]})"));
  EXPECT_EQ(SummaryNumber(second, "slices_served"), 1);
  EXPECT_EQ(SummaryNumber(second, "slices_computed"), 1);
  EXPECT_EQ(second.progress().tasks_total(), 2);
  EXPECT_LT(second.progress().photons_traced(), kPhotons + 64);
  // theta 100, phi 200: cell ti 3, pi 6.
  EXPECT_EQ(Cell(Table(second), 3, 6, 0), Cell(Table(first), 3, 6, 0));
}

TEST_F(SliceService, MorePhotonsContinueFromTheCachedSlices) {
  const std::string fx = R"({"band_wavelengths_nm": [550], "incident_directions": [{"theta_deg": 45, "phi_deg": 75}]})";
  Run(Spec(fx));
  weft::v1::JobSpec more = Spec(fx);
  more.mutable_accuracy()->set_photons(2 * kPhotons);
  const weft::v1::Job second = Run(more);
  EXPECT_EQ(SummaryNumber(second, "slices_continued"), 1);
  EXPECT_EQ(SummaryNumber(second, "photons"), 2 * kPhotons);  // photons behind the result
  EXPECT_LT(second.progress().photons_traced(), kPhotons + 64);  // traced by this job
  EXPECT_GE(second.progress().photons_traced(), kPhotons);
}

// The default thread job's size (a 10-degree grid: 648 incident cells, x 33 bands 400..720 nm =
// 21,384 slots; a small photon budget so that it runs in seconds) is stored in slices (one pack
// per band), and later jobs use them: a subset (2 directions x 3 bands) is served with no photon
// traced, bit for bit; an overlap (the 2 directions x a cached band and a new one) computes only
// the new band.
weft::v1::JobSpec DefaultSizeSpec(const std::string& extra_bands, const std::string& effects) {
  std::string bands;
  for (int w = 400; w <= 720; w += 10) bands += (bands.empty() ? "" : ", ") + std::to_string(w);
  auto s = convert::ParseJobSpecJson(R"({
    "thread": {"radius_um": 60,
      "medium": {"host_index": 1.557,
        "particles": [{"name": "wax", "n": {"values": [1.45]}, "radius_um": 0.5, "volume_fraction": 0.03}]}},
    "spectral_grid": {"wavelengths_nm": [)" + bands + extra_bands + R"(]},
    "output_grid": {"resolution_deg": 10},
    "accuracy": {"photons": 4096}, "seed": 5,
    "effects": )" + effects + "}");
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return *s;
}

TEST_F(SliceService, DefaultSizeJobIsStoredInSlicesAndServesSubsetsAndOverlaps) {
  const weft::v1::Job full = Run(DefaultSizeSpec("", "{}"));
  EXPECT_FALSE(full.cache_hit());
  EXPECT_GE(full.progress().photons_traced(), 4096u);
  const std::string dirs = R"("incident_directions": [{"theta_deg": 45, "phi_deg": 75}, {"theta_deg": 105, "phi_deg": 205}])";
  weft::v1::SubmitJobRequest req;
  *req.mutable_spec() = DefaultSizeSpec("", R"({"band_wavelengths_nm": [400, 550, 720], )" + dirs + "}");
  auto sub = manager_->Submit(req);
  ASSERT_TRUE(sub.ok()) << sub.status().ToString();
  EXPECT_EQ(sub->state(), weft::v1::Job::SUCCEEDED);  // answered at submit
  EXPECT_TRUE(sub->cache_hit());
  EXPECT_EQ(sub->progress().photons_traced(), 0u);
  EXPECT_EQ(SummaryNumber(*sub, "photons_traced"), 0);
  EXPECT_EQ(SummaryNumber(*sub, "slices_served"), 6);
  EXPECT_EQ(SummaryNumber(*sub, "slices_computed"), 0);
  // Bit for bit the full job's: theta 45, phi 75 is cell (4, 7), theta 105, phi 205 is (10, 20);
  // 400, 550, 720 nm are bands 0, 15, 32 of the full job.
  const TabulatedBrdf a = Table(full), b = Table(*sub);
  const size_t full_band[3] = {0, 15, 32};
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(Cell(b, 4, 7, k), Cell(a, 4, 7, full_band[k])) << k;
    EXPECT_EQ(Cell(b, 10, 20, k), Cell(a, 10, 20, full_band[k])) << k;
  }
  double sum = 0;
  for (float x : Cell(b, 4, 7, 1)) sum += x;
  EXPECT_GT(sum, 0);
  // Overlap: 550 nm is cached, 725 nm (a band the full job did not have) is computed, alone.
  const weft::v1::Job over = Run(DefaultSizeSpec(", 725", R"({"band_wavelengths_nm": [550, 725], )" + dirs + "}"));
  EXPECT_FALSE(over.cache_hit());
  EXPECT_EQ(SummaryNumber(over, "slices_served"), 2);
  EXPECT_EQ(SummaryNumber(over, "slices_computed"), 2);
  EXPECT_EQ(SummaryNumber(over, "slices_continued"), 0);
  EXPECT_GE(over.progress().photons_traced(), 4096u);
  EXPECT_LT(over.progress().photons_traced(), 4096u + 64);
  const TabulatedBrdf o = Table(over);
  EXPECT_EQ(Cell(o, 4, 7, 0), Cell(a, 4, 7, 15));
  EXPECT_EQ(Cell(o, 10, 20, 0), Cell(a, 10, 20, 15));
  EXPECT_NE(Cell(o, 4, 7, 1), Cell(o, 4, 7, 0));
}

}  // namespace
}  // namespace weft::server
