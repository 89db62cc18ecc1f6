// The Estimate RPC's behaviour (server/service/estimate.h), without gRPC: field-naming errors, and a
// prediction for a small thread job that follows the model it reports (workers, task size).
#include "server/service/estimate.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/accuracy/cost_model.h"

namespace weft::server {
namespace {

weft::v1::EstimateRequest SmallRequest(double target) {
  weft::v1::EstimateRequest r;
  auto* spec = r.mutable_spec();
  auto* t = spec->mutable_thread();
  t->set_radius_um(50);
  auto* m = t->mutable_medium();
  m->set_host_index(1.5);
  auto* d = m->mutable_direct();  // sigma_s 0.1, sigma_a 0.005 (1/um), g 0.8
  d->mutable_sigma_s_per_um()->add_values(0.1);
  d->mutable_sigma_a_per_um()->add_values(0.005);
  d->mutable_g()->add_values(0.8);
  spec->mutable_output_grid()->set_resolution_deg(30);
  spec->mutable_spectral_grid()->add_wavelengths_nm(550);
  r.set_target_error(target);
  r.set_pilot_seconds(0.2);
  return r;
}

TEST(EstimateJob, RejectsBadTargetsNamingTheField) {
  for (double t : {0.0, -0.1, 1.5, std::nan("")}) {
    auto e = EstimateJob(SmallRequest(t), 2, 4096);
    ASSERT_FALSE(e.ok()) << t;
    EXPECT_EQ(e.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(e.status().message().rfind("target_error:", 0), 0u) << e.status().message();
  }
  auto r = SmallRequest(0.05);
  r.set_pilot_seconds(61);
  auto e = EstimateJob(r, 2, 4096);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.status().message().rfind("pilot_seconds:", 0), 0u) << e.status().message();
  weft::v1::EstimateRequest no_spec;
  no_spec.set_target_error(0.05);
  e = EstimateJob(no_spec, 2, 4096);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.status().message().rfind("spec", 0), 0u) << e.status().message();
}

TEST(EstimateJob, BadSpecFieldsArePrefixedWithSpec) {
  auto r = SmallRequest(0.05);
  r.mutable_spec()->mutable_thread()->set_radius_um(-1);
  auto e = EstimateJob(r, 2, 4096);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(e.status().message().rfind("spec.thread.radius_um", 0), 0u) << e.status().message();
}

TEST(EstimateJob, PredictsWithTheServersWorkersAndTasks) {
  auto e = EstimateJob(SmallRequest(0.05), 3, 4096);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  EXPECT_EQ(e->workers(), 3);
  EXPECT_EQ(e->photons_per_task(), 4096u);
  EXPECT_GT(e->pilot_photons(), 0u);
  EXPECT_GT(e->error_constant(), 0);
  EXPECT_NEAR(static_cast<double>(e->photons()), std::ceil(std::pow(e->error_constant() / 0.05, 2)), 1.0);
  accuracy::CostModel m;
  m.error_constant = e->error_constant();
  m.seconds_per_photon = e->seconds_per_photon();
  m.setup_s = e->setup_s();
  m.threads = 1;
  const double expect = e->prepare_s() + m.SecondsFor(std::pow(e->error_constant() / 0.05, 2), 3, 4096);
  EXPECT_NEAR(e->seconds(), expect, 1e-9 * expect);
}

}  // namespace
}  // namespace weft::server
