// FactorPolicy: which registrations become factors, and with what information.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "a1slam/config.hpp"
#include "a1slam/factor_policy.hpp"
#include "a1slam/solver.hpp"

namespace a1slam {
namespace {

RegistrationResult along_x_registration(double degeneracy) {
  RegistrationResult r;
  r.status = RegistrationStatus::ok;
  r.fitness = 0.02;
  r.degeneracy = degeneracy;
  r.least_constrained = Eigen::Vector3d::UnitX();  // a corridor along the keyframe's x
  r.information = information_from_sigmas(0.01, 0.01, kRadPerDeg);
  return r;
}

TEST(Information, WeakenedAlongADirectionKeepsEveryDirectionAcrossIt) {
  Eigen::Matrix3d information;
  information << 400, 50, 10, 50, 900, -20, 10, -20, 3000;
  const Eigen::Vector3d free = Eigen::Vector3d(1.0, 1.0, 0.2).normalized();  // a diagonal axis
  const Eigen::Vector3d across = Eigen::Vector3d(1.0, -1.0, 0.0).normalized();
  const Eigen::Vector3d turn = free.cross(across);
  for (const double kept : {0.0, 0.25}) {
    const Eigen::Matrix3d weakened = weakened_along(information, free, kept);
    EXPECT_NEAR(free.dot(weakened * free), kept * free.dot(information * free), 1e-9);
    for (const Eigen::Vector3d& u : {across, turn}) {
      EXPECT_NEAR(u.dot(weakened * u), u.dot(information * u), 1e-9);
      EXPECT_NEAR(free.dot(weakened * u), 0.0, 1e-9) << "nothing couples the free axis";
    }
    EXPECT_NEAR(across.dot(weakened * turn), across.dot(information * turn), 1e-9);
  }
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

RegistrationResult registration(const SE2& T_target_source) {
  RegistrationResult r = along_x_registration(1.0);
  r.T_target_source = T_target_source;
  return r;
}

// Six held window keyframes on an arc and a new pose registered against each, two of the
// registrations wrong by 15° and 0.3 m (a look-alike wall), with odometry that slipped 20°: the
// new pose after the window solve, and how far it turned from the truth.
double turned_by_outliers(const SlamConfig& config) {
  const FactorPolicy policy(config);
  PoseGraph graph;
  std::vector<SE2> truth;
  for (int i = 0; i <= 6; ++i) truth.emplace_back(0.8 * i, 0.1 * i * i, 0.2 * i);
  for (int i = 0; i < 6; ++i) graph.add_pose(i, truth[i], true);
  const std::size_t newest = graph.add_pose(6, truth[5], false);
  const SE2 look_alike(0.3, 0.0, 15.0 * kRadPerDeg);
  for (std::size_t i = 0; i < 6; ++i) {
    const SE2 measured = truth[i].between(truth[6]) * (i >= 4 ? look_alike : SE2());
    graph.add_factor(policy.skip(i, newest, registration(measured)));
  }
  graph.add_factor(
      policy.odometry(5, newest, truth[5].between(truth[6]) * SE2(0, 0, 20.0 * kRadPerDeg)));
  DenseSolver().solve(graph, {newest}, 50, 1e-9);
  return std::abs(truth[6].between(graph.pose(newest)).theta()) / kRadPerDeg;
}

TEST(FactorPolicy, TheWindowOutvotesAWrongRegistrationAndASlippedOdometry) {
  SlamConfig config;  // Cauchy at 3 sigmas by default
  EXPECT_LT(turned_by_outliers(config), 0.5);
  config.factors.kernel = RobustKernel::none;
  EXPECT_GT(turned_by_outliers(config), 5.0);  // bent by them
}

TEST(FactorPolicy, SkipFactorsCarryWhatTheRegistrationMeasured) {
  SlamConfig config;
  RegistrationResult r = registration(SE2());
  r.information = Eigen::Vector3d(5e4, 0.0, 2e5).asDiagonal();  // nothing along y
  const Eigen::Matrix3d measured = FactorPolicy(config).skip(0, 1, r).information;
  EXPECT_TRUE(measured.isApprox(r.information * config.factors.gicp_scale));
  // Fixed: the same sigmas whatever the registration measured.
  config.factors.information = SkipInformation::fixed;
  const Eigen::Matrix3d fixed = FactorPolicy(config).skip(0, 1, r).information;
  EXPECT_TRUE(fixed.isApprox(information_from_sigmas(config.factors.sigma_x, config.factors.sigma_y,
                                                     config.factors.sigma_theta_deg * kRadPerDeg)));
}

}  // namespace
}  // namespace a1slam
