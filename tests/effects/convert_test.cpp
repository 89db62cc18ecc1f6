// Effects in job files (JobSpec JSON -> ThreadJob): a 3-band job computes only 3 bands' Mie tables,
// an RGB job only the bands under its curves (counted by the medium's Mie solves and phase-table
// builds), and every new field's errors name the field.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include "core/io/thread_summary.h"
#include "core/medium/medium.h"
#include "proto/convert/thread_convert.h"

namespace weft::convert {
namespace {

// A cotton-like thread with two monodisperse Mie populations: one Mie solve and one phase table
// per population and band.
std::string Job(const std::string& effects) {
  return R"({"thread": {"radius_um": 60, "medium": {"host_index": 1.557,
      "particles": [{"name": "wax", "n": {"values": [1.45]}, "radius_um": 0.15, "volume_fraction": 0.06},
                    {"name": "air", "n": {"values": [1.0]}, "radius_um": 0.25, "volume_fraction": 0.015}]}},
    "output_grid": {"resolution_deg": 30}, "accuracy": {"photons": 4000}, "effects": )" +
         effects + "}";
}

StatusOr<ConvertedThreadJob> Convert(const std::string& json) {
  auto spec = ParseJobSpecJson(json);
  if (!spec.ok()) return spec.status();
  return ThreadJobFromProto(*spec);
}

TEST(EffectsConvert, ThreeBandJobComputesOnlyThreeBandsMieTables) {
  const long long before = TotalMieCalls();
  auto three = Convert(Job(R"({"band_wavelengths_nm": [450, 550, 650]})"));
  ASSERT_TRUE(three.ok()) << three.status().ToString();
  EXPECT_EQ(TotalMieCalls() - before, 3 * 2);
  EXPECT_EQ(three->optics.stats.mie_calls, 3 * 2);
  EXPECT_EQ(three->optics.stats.phase_tables, 3 * 2);
  ASSERT_EQ(three->job.model.bands.size(), 3u);
  EXPECT_EQ(three->job.model.bands[1].wavelength_nm, 550);
  auto all = Convert(Job("{}"));
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->optics.stats.phase_tables, 33 * 2);
}

TEST(EffectsConvert, RgbJobComputesOnlyTheBandsUnderItsCurves) {
  // Narrow camera-like curves: red 590-650, green 500-560, blue 430-480 nm (tents).
  const std::string rgb = R"({"rgb": {
      "red": {"wavelengths_nm": [590, 620, 650], "values": [0, 1, 0]},
      "green": {"wavelengths_nm": [500, 530, 560], "values": [0, 1, 0]},
      "blue": {"wavelengths_nm": [430, 455, 480], "values": [0, 1, 0]}}})";
  const long long before = TotalMieCalls();
  auto c = Convert(Job(rgb));
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->job.model.bands.size(), 20u);  // 430..480, 500..560, 590..650 nm
  EXPECT_EQ(c->optics.stats.phase_tables, 20 * 2);
  EXPECT_EQ(TotalMieCalls() - before, 20 * 2);
  ASSERT_TRUE(c->job.effects.rgb.has_value());
  EXPECT_EQ(c->job.effects.rgb->bands, 20u);
  EXPECT_EQ(c->job.model.bands.front().wavelength_nm, 430);
  EXPECT_EQ(c->job.model.bands.back().wavelength_nm, 650);
  // And it runs: three channels per cell.
  c->job.threads = 2;
  auto r = thread::RunThreadJob(c->job);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  ASSERT_TRUE(r->rgb.has_value());
  EXPECT_EQ(r->rgb->volume.size(), r->surface.size() * 3);
  EXPECT_EQ(r->rgb->names[0], "r");
  // summary.json carries the channels' weights and R / T / A per channel, and stays valid JSON.
  ASSERT_EQ(r->rgb->fractions.size(), static_cast<size_t>(r->alpha_bins) * 3);
  const std::string json = ThreadSummaryJson(c->job, *r, {}, {});
  google::protobuf::Struct parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &parsed).ok()) << json;
  const auto& rgb_block = parsed.fields().at("rgb").struct_value();
  EXPECT_EQ(rgb_block.fields().at("weights").list_value().values_size(), 3);
  EXPECT_EQ(rgb_block.fields().at("fractions").list_value().values_size(), r->alpha_bins);
  // Channel R of a white-normalised curve is the weighted mean of the bands' R.
  double want = 0;
  for (size_t k = 0; k < r->bands(); ++k) want += (*c->job.effects.rgb)(0, k) * r->fractions[k].reflected;
  EXPECT_NEAR(r->rgb->fractions[0].reflected, want, 1e-12);
}

TEST(EffectsConvert, StandardSrgbNeedsTheWholeVisibleGrid) {
  auto c = Convert(Job(R"({"rgb": {"standard": "LINEAR_SRGB"}})"));
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->job.model.bands.size(), 33u);
  auto x = Convert(Job(R"({"rgb": {"standard": "CIE_XYZ", "illuminant": "E"}})"));
  ASSERT_TRUE(x.ok()) << x.status().ToString();
  EXPECT_EQ(x->job.effects.rgb->names[1], "Y");
}

TEST(EffectsConvert, TransmissionAndPairsAreRead) {
  auto c = Convert(Job(R"({"transmission": false, "pairs": [
      {"wi": {"theta_deg": 20, "phi_deg": 30}, "wo": {"theta_deg": 40, "phi_deg": 200}},
      {"wi": {"theta_deg": 70, "phi_deg": -90}, "wo": {"theta_deg": 0}}]})"));
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_FALSE(c->job.effects.transmission);
  ASSERT_EQ(c->job.effects.pairs.size(), 2u);
  EXPECT_NEAR(c->job.effects.pairs[1].wo.z, 1.0, 1e-15);
  EXPECT_NEAR(c->job.effects.pairs[1].wi.y, -std::sin(70 * 3.14159265358979323846 / 180), 1e-12);
}

void ExpectError(const std::string& effects, const std::string& prefix) {
  auto c = Convert(Job(effects));
  ASSERT_FALSE(c.ok()) << effects;
  EXPECT_EQ(c.status().message().rfind(prefix, 0), 0u) << c.status().message();
}

TEST(EffectsConvert, ErrorsNameTheField) {
  const std::string ok = R"({"wi": {"theta_deg": 20}, "wo": {"theta_deg": 40}})";
  ExpectError(R"({"pairs": [)" + ok + "," + ok + R"(, {"wi": {"theta_deg": 20}, "wo": {"theta_deg": 95}}]})",
              "effects.pairs[2].wo.theta_deg: must be in [0, 90], got 95");
  ExpectError(R"({"pairs": [{"wi": {"theta_deg": 181}, "wo": {"theta_deg": 40}}]})",
              "effects.pairs[0].wi.theta_deg: must be in [0, 180]");
  ExpectError(R"({"pairs": [{"wi": {"theta_deg": 20}}]})", "effects.pairs[0].wo: required");
  ExpectError(R"({"transmission": false, "pairs": [{"wi": {"theta_deg": 120}, "wo": {"theta_deg": 40}}]})",
              "effects.pairs[0].wi: is a transmission direction");
  ExpectError(R"({"incident_directions": [{"theta_deg": -1}]})", "effects.incident_directions[0].theta_deg:");
  ExpectError(R"({"rgb": {"standard": "LINEAR_SRGB"}, "band_wavelengths_nm": [550]})", "effects.rgb: exclusive");
  ExpectError(R"({"rgb": {"red": {"wavelengths_nm": [500, 600], "values": [1, 1]}}})",
              "effects.rgb.green: required");
  ExpectError(R"({"rgb": {"standard": "CIE_XYZ", "blue": {"wavelengths_nm": [500, 600], "values": [1, 1]}}})",
              "effects.rgb.blue: exclusive with effects.rgb.standard");
  ExpectError(R"({"rgb": {"standard": "LINEAR_SRGB", "illuminant": "A"}})", "effects.rgb.illuminant:");
  ExpectError(R"({"rgb": {"red": {"wavelengths_nm": [500, 600], "values": [1, 1]},
                          "green": {"wavelengths_nm": [500], "values": [1]},
                          "blue": {"wavelengths_nm": [500, 600], "values": [1, 1]}}})",
              "effects.rgb.green.wavelengths_nm: needs at least 2 samples");
}

}  // namespace
}  // namespace weft::convert
