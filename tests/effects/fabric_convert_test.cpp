// FabricJobSpec.effects.inter_yarn_bounces -> the fabric Monte Carlo's max_bounces (docs/effects.md).
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "proto/convert/fabric_convert.h"
#include "proto/convert/job_convert.h"

namespace weft::convert {
namespace {

// Fabric jobs: effects.inter_yarn_bounces = false is the Monte Carlo's max_bounces = 1 (what
// tests/effects/fabric_effects_test.cpp proves the engine does with it).
TEST(EffectsConvert, InterYarnBouncesOffIsOneScatteringPerRay) {
  auto spec = ParseFabricJobSpecJson(R"({"geometry": {}, "effects": {"inter_yarn_bounces": false}})");
  ASSERT_TRUE(spec.ok()) << spec.status().ToString();
  auto mb = FabricMaxBounces(*spec);
  ASSERT_TRUE(mb.ok());
  EXPECT_EQ(*mb, 1);
  spec->set_max_bounces(5);
  mb = FabricMaxBounces(*spec);
  ASSERT_FALSE(mb.ok());
  EXPECT_EQ(mb.status().message().rfind("effects.inter_yarn_bounces:", 0), 0u) << mb.status().message();
  spec->mutable_effects()->set_inter_yarn_bounces(true);
  EXPECT_EQ(FabricMaxBounces(*spec).value(), 5);
  spec->clear_effects();
  spec->clear_max_bounces();
  EXPECT_EQ(FabricMaxBounces(*spec).value(), 256);
  spec->set_max_bounces(0);
  EXPECT_EQ(FabricMaxBounces(*spec).status().message().rfind("max_bounces:", 0), 0u);
}

// The fabric job conversion (weft run and weftd) applies it: the example with the effect.
TEST(EffectsConvert, FabricJobWithoutInterYarnBouncesRunsOneBounce) {
  std::ifstream in(std::string(WEFT_SOURCE_DIR) + "/examples/fabric-red-cotton.json");
  std::stringstream buf;
  buf << in.rdbuf();
  auto spec = ParseFabricJobSpecJson(buf.str());
  ASSERT_TRUE(spec.ok()) << spec.status().ToString();
  auto full = FabricJobFromProto(*spec);
  ASSERT_TRUE(full.ok()) << full.status().ToString();
  EXPECT_GT(full->job.max_bounces, 1);
  spec->mutable_effects()->set_inter_yarn_bounces(false);
  spec->clear_max_bounces();
  auto one = FabricJobFromProto(*spec);
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  EXPECT_EQ(one->job.max_bounces, 1);
}

}  // namespace
}  // namespace weft::convert
