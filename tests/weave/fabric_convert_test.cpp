// weft.v1.FabricGeometry JSON -> core parameters: unset meanings, every weave form, error paths.
#include "proto/convert/fabric_convert.h"

#include <gtest/gtest.h>

namespace weft::convert {
namespace {

StatusOr<FabricGeometrySpec> FromJson(const std::string& json) {
  auto msg = ParseFabricGeometryJson(json);
  if (!msg.ok()) return msg.status();
  return FabricGeometryFromProto(*msg);
}

void ExpectError(const std::string& json, const std::string& what) {
  auto spec = FromJson(json);
  if (spec.ok()) {
    auto g = BuildFabricGeometry(*spec);
    ASSERT_FALSE(g.ok()) << json;
    EXPECT_NE(g.status().message().find(what), std::string::npos) << g.status().ToString();
    return;
  }
  EXPECT_EQ(spec.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(spec.status().message().find(what), std::string::npos) << spec.status().ToString();
}

TEST(FabricConvert, UnsetMeansDefaults) {
  const auto s = FromJson("{}");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->params.weave, Weave::Plain());
  EXPECT_EQ(s->params.warp.radius_um, 100);
  EXPECT_EQ(s->params.weft.count_per_cm, 20);
  EXPECT_FALSE(s->params.warp.crimp_height_um.has_value());
  EXPECT_EQ(s->tube.points_per_crossing, 16);
  EXPECT_EQ(s->tube.ring_segments, 16);
  EXPECT_FALSE(s->params.allow_interpenetration);
}

TEST(FabricConvert, EveryWeaveForm) {
  EXPECT_EQ(FromJson(R"({"weave": {"preset": "satin_8"}})")->params.weave, Weave::Satin8());
  EXPECT_EQ(FromJson(R"({"weave": {"matrix": {"rows": ["110", "011", "101"]}}})")->params.weave, Weave::Twill21());
  EXPECT_EQ(FromJson(R"({"weave": {"twill": {"up": 3, "down": 1}}})")->params.weave, Weave::Twill31());
  EXPECT_EQ(FromJson(R"({"weave": {"satin": {"n": 5, "step": 2}}})")->params.weave, Weave::Satin5());
}

TEST(FabricConvert, YarnsAndResolution) {
  const auto s = FromJson(R"({"warp": {"radius_um": 80, "count_per_cm": 24, "thread_ref": "a"},
      "weft": {"crimp_height_um": 0, "thread_ref": "b"}, "pointsPerCrossing": 8, "ring_segments": 12,
      "allow_interpenetration": true})");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->params.warp.radius_um, 80);
  EXPECT_EQ(s->params.warp.count_per_cm, 24);
  EXPECT_EQ(s->params.warp.thread_ref, "a");
  ASSERT_TRUE(s->params.weft.crimp_height_um.has_value());  // explicit 0 is not "unset"
  EXPECT_EQ(*s->params.weft.crimp_height_um, 0);
  EXPECT_EQ(s->params.weft.thread_ref, "b");
  EXPECT_EQ(s->tube.points_per_crossing, 8);
  EXPECT_EQ(s->tube.ring_segments, 12);
  EXPECT_TRUE(s->params.allow_interpenetration);
  // A fabric job's "geometry" member is accepted too.
  EXPECT_EQ(FromJson(R"({"geometry": {"weave": {"preset": "twill_2_2"}}, "threads": []})")->params.weave,
            Weave::Twill22());
}

TEST(FabricConvert, ErrorsNameTheJsonPath) {
  ExpectError("[1]", "json: not a JSON object");
  ExpectError(R"({"warp": {"radiu": 1}})", "geometry.warp.radiu: unknown field");
  ExpectError(R"({"weave": {"preset": "hopsack"}})", "geometry.weave.preset: unknown weave 'hopsack'");
  ExpectError(R"({"weave": {"matrix": {"rows": ["10", "0"]}}})", "geometry.weave.matrix.rows[1]: ragged matrix");
  ExpectError(R"({"weave": {"matrix": {"rows": ["11", "01"]}}})", "geometry.weave.matrix.rows[0]: weft pick 0");
  ExpectError(R"({"weave": {"matrix": {"rows": ["1"]}}})", "geometry.weave.matrix: a 1x1 repeat cannot interlace");
  ExpectError(R"({"weave": {"satin": {"n": 8, "step": 2}}})", "geometry.weave.satin.step: must be coprime");
  ExpectError(R"({"ring_segments": 2})", "geometry.ring_segments: must be in [3, 1024]");
  ExpectError(R"({"warp": {"radius_um": 0}})", "geometry.warp.radius_um: must be finite and > 0");
  ExpectError(R"({"warp": {"crimp_height_um": 20}, "weft": {"crimp_height_um": 20}})",
              "geometry.warp.crimp_height_um: warp and weft centre lines come within 40 um");
}

}  // namespace
}  // namespace weft::convert
