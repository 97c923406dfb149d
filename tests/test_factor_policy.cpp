// FactorPolicy: which registrations become factors, and with what information.
#include <gtest/gtest.h>

#include "a1slam/config.hpp"
#include "a1slam/factor_policy.hpp"

namespace a1slam {
namespace {

RegistrationResult along_x_registration(double degeneracy) {
  RegistrationResult r;
  r.status = RegistrationStatus::ok;
  r.fitness = 0.02;
  r.degeneracy = degeneracy;
  r.least_constrained = Eigen::Vector3d::UnitX();  // a corridor along the keyframe's x
  return r;
}

TEST(FactorPolicy, BesideOdometryAWeakDirectionWeighsAsLittleAsTheScansTellIt) {
  SlamConfig config;
  config.factors.weak_degeneracy = 0.2;
  const FactorPolicy policy(config);
  const Eigen::Matrix3d fixed = policy.skip(0, 1, along_x_registration(0.05)).information;
  const auto beside = [&](double degeneracy) {
    return policy.skip_beside_odometry(0, 1, along_x_registration(degeneracy)).information;
  };
  // A quarter of weak_degeneracy: a quarter of the information along the corridor, the rest
  // as it was.
  const Eigen::Matrix3d weak = beside(0.05);
  EXPECT_NEAR(weak(0, 0), 0.25 * fixed(0, 0), 1e-9 * fixed(0, 0));
  EXPECT_NEAR(weak(1, 1), fixed(1, 1), 1e-9 * fixed(1, 1));
  EXPECT_NEAR(weak(2, 2), fixed(2, 2), 1e-9 * fixed(2, 2));
  // Well constrained: unchanged; degenerate: nothing along the corridor.
  EXPECT_TRUE(beside(0.5).isApprox(fixed));
  const Eigen::Matrix3d degenerate = beside(0.5 * config.factors.min_degeneracy);
  EXPECT_NEAR(degenerate(0, 0), 0.0, 1e-9);
  EXPECT_NEAR(degenerate(1, 1), fixed(1, 1), 1e-9 * fixed(1, 1));
  // Off: only the degenerate registration is loosened.
  config.factors.weak_degeneracy = 0.0;
  const FactorPolicy off(config);
  EXPECT_TRUE(
      off.skip_beside_odometry(0, 1, along_x_registration(0.05)).information.isApprox(fixed));
}

}  // namespace
}  // namespace a1slam
