// proto/convert: JSON (Protobuf mapping of medium.proto) -> MediumDescription, the proto's
// "unset" meanings, errors that name the JSON path, and every example medium parsing and computing.
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "core/medium/medium.h"
#include "proto/convert/medium_convert.h"

namespace weft {
namespace {

StatusOr<MediumDescription> FromJson(const std::string& json) {
  auto doc = convert::ParseMediumJson(json);
  if (!doc.ok()) return doc.status();
  return convert::MediumFromProto(doc->medium);
}

std::string ErrorOf(const std::string& json) {
  auto r = FromJson(json);
  return r.ok() ? "ok" : r.status().message();
}

TEST(MediumConvert, FieldsAndDefaults) {
  auto m = FromJson(R"({"particles": [
      {"name": "wax", "n": {"values": [1.5]}, "radius_um": 0.3, "number_density_per_um3": 0.02},
      {"n": {"wavelengths_nm": [400, 700], "values": [2.7, 2.5]}, "k": {"values": [0.001]},
       "logNormal": {"median_radius_um": 0.1, "sigma_g": 1.4}, "volume_fraction": 0.001}]})");
  ASSERT_TRUE(m.ok()) << m.status().ToString();
  EXPECT_EQ(m->host_index, kDefaultHostIndex);       // unset host_index: 1.557
  EXPECT_EQ(m->host_absorption_per_um(500), 0.0);    // unset: undyed
  ASSERT_EQ(m->particles.size(), 2u);
  const auto& a = m->particles[0];
  EXPECT_EQ(a.name, "wax");
  EXPECT_EQ(a.n(450), 1.5);
  EXPECT_EQ(a.k(450), 0.0);  // unset k: non-absorbing
  EXPECT_EQ(a.size.kind, ParticleSize::Kind::kMonodisperse);
  EXPECT_EQ(a.size.radius_um, 0.3);
  EXPECT_EQ(a.concentration.kind, Concentration::Kind::kNumberDensity);
  EXPECT_EQ(a.concentration.value, 0.02);
  const auto& b = m->particles[1];
  EXPECT_NEAR(b.n(550), 2.6, 1e-12);  // two samples: the spline is the straight line
  EXPECT_EQ(b.k(300), 0.001);
  EXPECT_EQ(b.size.kind, ParticleSize::Kind::kLogNormal);  // lowerCamelCase accepted too
  EXPECT_EQ(b.size.median_radius_um, 0.1);
  EXPECT_EQ(b.size.sigma_g, 1.4);
  EXPECT_EQ(b.concentration.kind, Concentration::Kind::kVolumeFraction);

  auto d = FromJson(R"({"host_index": 1.0, "host_absorption_per_um": {"values": [0.01]},
                        "direct": {"sigma_s_per_um": {"values": [1.0]}}})");
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(d->host_index, 1.0);
  ASSERT_TRUE(d->direct.has_value());
  EXPECT_EQ(d->direct->g(500), 0.0);
  EXPECT_EQ(d->direct->sigma_a_per_um(500), 0.0);
}

TEST(MediumConvert, JobSpecWrapperAndGrid) {
  auto doc = convert::ParseMediumJson(R"({"name": "a job", "photons": 5,
      "spectral_grid": {"wavelengths_nm": [450, 550]},
      "medium": {"host_index": 1.5}})");
  ASSERT_TRUE(doc.ok()) << doc.status().ToString();
  EXPECT_EQ(doc->medium.host_index(), 1.5);
  ASSERT_TRUE(doc->wavelengths_nm.has_value());
  EXPECT_EQ(doc->wavelengths_nm->size(), 2u);
}

TEST(MediumConvert, ErrorsNameTheJsonPath) {
  EXPECT_EQ(ErrorOf(R"({"particles": [{"n": {"values": [1.5]}, "radius_um": -1, "volume_fraction": 0.01}]})"),
            "medium.particles[0].radius_um: must be > 0, got -1");
  EXPECT_EQ(ErrorOf(R"({"particles": [{"radius_um": 1, "volume_fraction": 0.01}]})"),
            "medium.particles[0].n: is required (the particle's refractive index)");
  EXPECT_EQ(ErrorOf(R"({"particles": [{"n": {"values": [1.5]}, "volume_fraction": 0.01}]})"),
            "medium.particles[0]: needs a size: radius_um or log_normal");
  EXPECT_EQ(ErrorOf(R"({"particles": [{"n": {"values": [1.5]}, "radius_um": 1}]})"),
            "medium.particles[0]: needs a concentration: number_density_per_um3 or volume_fraction");
  EXPECT_EQ(ErrorOf(R"({"particles": [{"n": {"values": [1.5, 1.6]}, "radius_um": 1, "volume_fraction": 0.1}]})"),
            "medium.particles[0].n.wavelengths_nm: is required when there is more than one value (got 2 values)");
  EXPECT_EQ(ErrorOf(R"({"host_absorption_per_um": {}})"), "medium.host_absorption_per_um.values: must have at least one value");
  EXPECT_EQ(ErrorOf(R"({"particles": [{"colour": "red"}]})"), "medium.particles[0].colour: unknown field");
  EXPECT_NE(ErrorOf(R"({"host_index": "high"})").find("medium"), std::string::npos);
  EXPECT_NE(ErrorOf("[1, 2"), "ok");
  EXPECT_EQ(ErrorOf(R"({"medium": 3})"), "medium: must be a JSON object");
  EXPECT_EQ(ErrorOf(R"({"host_index": 7})"), "medium.host_index: must be in [1, 4], got 7");
}

TEST(MediumConvert, EveryExampleParsesAndComputes) {
  namespace fs = std::filesystem;
  int files = 0;
  for (const auto& e : fs::directory_iterator(WEFT_EXAMPLES_DIR)) {
    if (e.path().extension() != ".json") continue;
    ++files;
    std::ifstream in(e.path());
    std::stringstream ss;
    ss << in.rdbuf();
    auto doc = convert::ParseMediumJson(ss.str());
    ASSERT_TRUE(doc.ok()) << e.path() << ": " << doc.status().ToString();
    EXPECT_FALSE(doc->medium.description().empty()) << e.path();
    auto m = convert::MediumFromProto(doc->medium);
    ASSERT_TRUE(m.ok()) << e.path() << ": " << m.status().ToString();
    auto grid = SpectralGrid::FromWavelengths({450, 650});
    auto o = ComputeMediumOptics(*m, *grid);
    ASSERT_TRUE(o.ok()) << e.path() << ": " << o.status().ToString();
    for (const auto& b : o->bands) {
      EXPECT_GT(b.sigma_t, 0) << e.path();
      EXPECT_LE(b.albedo, 1.0) << e.path();
      EXPECT_GT(b.g, 0.0) << e.path() << " " << b.ToString();
    }
  }
  EXPECT_GE(files, 4);
}

}  // namespace
}  // namespace weft
