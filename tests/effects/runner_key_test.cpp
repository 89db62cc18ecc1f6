// weftd's whole-job cache key (server/runner/thread_runner.cpp) covers the effects of issue 7:
// jobs that differ only in transmission, pairs or RGB channels get different keys, and a job that
// sets none of them keeps the key it had before these fields existed (they are encoded only
// when set).
#include <gtest/gtest.h>

#include "proto/convert/thread_convert.h"
#include "server/runner/job_runner.h"

namespace weft::server {
namespace {

StatusOr<weft::v1::JobSpec> Spec(const std::string& effects) {
  return convert::ParseJobSpecJson(R"({"thread": {"radius_um": 60, "medium": {"host_index": 1.557,
      "particles": [{"name": "wax", "n": {"values": [1.45]}, "radius_um": 0.5, "volume_fraction": 0.03}]}},
    "spectral_grid": {"wavelengths_nm": [450, 550, 650]}, "output_grid": {"resolution_deg": 30},
    "accuracy": {"photons": 10000}, "effects": )" + effects + "}");
}

std::string Key(const std::string& effects) {
  auto s = convert::ParseJobSpecJson(R"({"thread": {"radius_um": 60, "medium": {"host_index": 1.557,
      "particles": [{"name": "wax", "n": {"values": [1.45]}, "radius_um": 0.5, "volume_fraction": 0.03}]}},
    "spectral_grid": {"wavelengths_nm": [450, 550, 650]}, "output_grid": {"resolution_deg": 30},
    "accuracy": {"photons": 10000}, "effects": )" + effects + "}");
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  auto p = MakeThreadJobRunner()->Prepare(*s);
  EXPECT_TRUE(p.ok()) << p.status().ToString();
  return p.ok() ? (*p)->cache_key() : "";
}

TEST(EffectsCacheKey, EveryEffectChangesTheKey) {
  const std::string base = Key("{}");
  ASSERT_FALSE(base.empty());
  EXPECT_EQ(Key(R"({"transmission": true})"), base);  // the default, set explicitly
  const std::string pair = R"({"wi": {"theta_deg": 20}, "wo": {"theta_deg": 40}})";
  const std::string keys[] = {
      Key(R"({"transmission": false})"),
      Key(R"({"pairs": [)" + pair + "]}"),
      Key(R"({"pairs": [{"wi": {"theta_deg": 20}, "wo": {"theta_deg": 70}}]})"),
      Key(R"({"rgb": {"standard": "LINEAR_SRGB"}})"),
      Key(R"({"rgb": {"standard": "CIE_XYZ"}})"),
  };
  for (size_t i = 0; i < std::size(keys); ++i) {
    EXPECT_NE(keys[i], base) << i;
    for (size_t k = 0; k < i; ++k) EXPECT_NE(keys[i], keys[k]) << i << " vs " << k;
  }
  // The same pair cell twice is the same job.
  EXPECT_EQ(Key(R"({"pairs": [)" + pair + "," + pair + "]}"), keys[1]);
}

// weftd's summary.json of an RGB job carries the channels, computed on the merge of its tasks (the
// tasks' tallies carry bands only): the same "rgb" block as `weft run` writes.
TEST(EffectsService, SummaryOfAnRgbJobHasTheChannels) {
  for (const char* fx : {R"({"rgb": {"standard": "LINEAR_SRGB"}})", "{}"}) {
    auto s = Spec(fx);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    RunnerOptions o;
    o.photons_per_task = 4096;  // three tasks
    auto p = MakeThreadJobRunner(o)->Prepare(*s);
    ASSERT_TRUE(p.ok()) << p.status().ToString();
    ASSERT_GT((*p)->task_count(), 1);
    auto out = RunJobInProcess(**p, 1);
    ASSERT_TRUE(out.ok()) << out.status().ToString();
    const bool rgb = std::string(fx) != "{}";
    EXPECT_EQ(out->summary.find("\"rgb\": {\"channels\": [\"") != std::string::npos, rgb) << fx;
  }
}

}  // namespace
}  // namespace weft::server
