// Chi-square test of a direction sampler against its pdf (after pbrt-v4's bsdfs_test Chi2Test):
// samples are histogrammed on a (theta, phi) grid over the whole sphere, the expected count of
// each cell is N times the integral of the pdf over it (4 x 4 Gauss-Legendre per cell, nodes
// strictly inside cells so pdfs with a jump on a cell edge integrate correctly), and samples the
// sampler declines ("no sample") form one more cell whose expectation is N (1 - integral of pdf).
// Thin cells are pooled by weft::testing::Chi2Test.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "core/base/vec3.h"
#include "core/optics/sampling.h"
#include "tests/support/stats.h"

namespace weft::testing {

struct SphereChi2Options {
  int theta_res = 90;
  int phi_res = 180;
  int samples = 1000000;
  uint64_t seed = 1;
};

struct SphereChi2Outcome {
  Chi2Result chi2;
  int64_t declined = 0;     // sampler returned no direction
  double pdf_integral = 0;  // integral of the pdf over the sphere
  std::string ToString() const;
};

using DirectionSampler = std::function<std::optional<Vec3>(Point2)>;
using DirectionPdf = std::function<double(const Vec3&)>;

SphereChi2Outcome RunSphereChi2(const DirectionSampler& sample, const DirectionPdf& pdf,
                                const SphereChi2Options& options);

}  // namespace weft::testing
