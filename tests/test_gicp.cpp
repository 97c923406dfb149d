#include <gtest/gtest.h>

#include <numbers>

#include "a1slam/gicp.hpp"
#include "scan_factory.hpp"

namespace a1slam {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

PreparedScan prepare(const sim::World& w, const SE2& pose, double noise = 0.0, unsigned seed = 1,
                     double range_max = 12.0) {
  return preprocess(test::static_scan(w, pose, 720, noise, range_max, seed), PreprocessSettings{});
}

void expect_pose_near(const SE2& a, const SE2& b, double tol_m, double tol_rad) {
  EXPECT_NEAR(a.x(), b.x(), tol_m);
  EXPECT_NEAR(a.y(), b.y(), tol_m);
  EXPECT_NEAR(normalize_angle(a.theta() - b.theta()), 0.0, tol_rad);
}

TEST(Gicp, RecoversKnownTransformsFromPerturbedStartsBothWays) {
  const sim::World room = sim::mocap_room();
  const SE2 a(0.2, -0.3, 0.4), b(0.45, -0.2, 0.55);
  const PreparedScan pa = prepare(room, a), pb = prepare(room, b);
  const SE2 truth = a.between(b);
  const SE2 starts[] = {SE2(), SE2(0.05, -0.05, 0.03), SE2(-0.1, 0.08, -0.08), SE2(0.15, 0.1, 0.1)};
  for (const SE2& offset : starts) {
    const RegistrationResult ab = register_scans(pa, pb, truth * offset, GicpSettings{});
    ASSERT_TRUE(ab.ok()) << to_string(ab.status);
    expect_pose_near(ab.T_target_source, truth, 1e-3, 0.05 * kDeg);
    const RegistrationResult ba = register_scans(pb, pa, truth.inverse() * offset, GicpSettings{});
    ASSERT_TRUE(ba.ok()) << to_string(ba.status);
    expect_pose_near(ba.T_target_source, truth.inverse(), 1e-3, 0.05 * kDeg);
    EXPECT_GT(ab.inlier_ratio, 0.9);
    EXPECT_LT(ab.fitness, 0.02);
  }
}

TEST(Gicp, NoisyScansStayWithinStatedBounds) {
  const sim::World room = sim::mocap_room();
  const SE2 a(0.0, 0.0, 0.0), b(0.3, 0.1, 0.15);
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const PreparedScan pa = prepare(room, a, 0.01, seed), pb = prepare(room, b, 0.01, seed + 100);
    const RegistrationResult r = register_scans(pa, pb, SE2(), GicpSettings{});
    ASSERT_TRUE(r.ok()) << to_string(r.status);
    // 1 cm range noise: within 5 mm and 0.25°.
    expect_pose_near(r.T_target_source, a.between(b), 5e-3, 0.25 * kDeg);
  }
}

TEST(Gicp, LargeInitialErrorWithinTheBasinAndPartialOverlap) {
  const sim::World office = sim::office();
  // Corridor ring: the two scans 1.5 m apart see different parts of the walls.
  const SE2 a(-5.0, 5.0, 0.0), b(-3.5, 5.1, 0.2);
  const PreparedScan pa = prepare(office, a, 0.005, 1, 8.0), pb = prepare(office, b, 0.005, 2, 8.0);
  const SE2 truth = a.between(b);
  const RegistrationResult r =
      register_scans(pa, pb, truth * SE2(0.25, -0.15, 8 * kDeg), GicpSettings{});
  ASSERT_TRUE(r.ok()) << to_string(r.status);
  expect_pose_near(r.T_target_source, truth, 5e-3, 0.2 * kDeg);
}

TEST(Gicp, CorridorIsReportedDegenerate) {
  const sim::World corridor = sim::corridor();
  const PreparedScan pa = prepare(corridor, SE2(0, 0, 0), 0.0, 1, 8.0);
  const PreparedScan pb = prepare(corridor, SE2(0.3, 0.05, 0.02), 0.0, 1, 8.0);
  const RegistrationResult r = register_scans(pa, pb, SE2(), GicpSettings{});
  const sim::World room = sim::mocap_room();
  const RegistrationResult good =
      register_scans(prepare(room, SE2()), prepare(room, SE2(0.1, 0, 0)), SE2(), GicpSettings{});
  EXPECT_LT(r.degeneracy, 0.01) << r.degeneracy;
  EXPECT_GT(good.degeneracy, 0.05) << good.degeneracy;
  // Across the corridor and in rotation it is still well constrained.
  EXPECT_NEAR(r.T_target_source.y(), 0.05, 2e-3);
  EXPECT_NEAR(r.T_target_source.theta(), 0.02, 0.1 * kDeg);
}

TEST(Gicp, BadInputComesBackAsStatusNotCrash) {
  const sim::World room = sim::mocap_room();
  const PreparedScan good = prepare(room, SE2());
  PreparedScan empty;
  PreparedScan one = good;
  one.points.resize(1);
  one.covariances.resize(1);
  EXPECT_EQ(register_scans(good, empty, SE2(), GicpSettings{}).status,
            RegistrationStatus::too_few_points);
  EXPECT_EQ(register_scans(empty, good, SE2(), GicpSettings{}).status,
            RegistrationStatus::too_few_points);
  EXPECT_EQ(register_scans(good, one, SE2(), GicpSettings{}).status,
            RegistrationStatus::too_few_points);
  EXPECT_EQ(register_scans(good, good, SE2(std::nan(""), 0, 0), GicpSettings{}).status,
            RegistrationStatus::non_finite);
  // A guess far outside the basin finds too few correspondences instead of a wrong answer.
  EXPECT_EQ(register_scans(good, good, SE2(20, 20, 0), GicpSettings{}).status,
            RegistrationStatus::too_few_correspondences);
  GicpSettings bad;
  bad.max_correspondence_distance = 0.0;
  EXPECT_THROW(register_scans(good, good, SE2(), bad), std::invalid_argument);
}

TEST(Gicp, ManyTargetsInParallelMatchSingleRegistrations) {
  const sim::World room = sim::mocap_room();
  const PreparedScan source = prepare(room, SE2(0.3, 0.2, 0.1), 0.005, 9);
  std::vector<PreparedScan> targets;
  std::vector<SE2> poses, guesses;
  for (int i = 0; i < 6; ++i) {
    poses.emplace_back(0.05 * i, -0.03 * i, 0.02 * i);
    targets.push_back(prepare(room, poses.back(), 0.005, 20 + i));
  }
  std::vector<const PreparedScan*> pointers;
  for (std::size_t i = 0; i < targets.size(); ++i) {
    pointers.push_back(&targets[i]);
    guesses.push_back(poses[i].between(SE2(0.3, 0.2, 0.1)) * SE2(0.02, 0.02, 0.01));
  }
  const auto serial = register_many(pointers, source, guesses, GicpSettings{}, Parallel(1));
  const auto threaded = register_many(pointers, source, guesses, GicpSettings{}, Parallel(2));
  ASSERT_EQ(serial.size(), 6u);
  for (std::size_t i = 0; i < serial.size(); ++i) {
    EXPECT_TRUE(serial[i].ok());
    EXPECT_EQ(serial[i].T_target_source.x(), threaded[i].T_target_source.x());
    EXPECT_EQ(serial[i].T_target_source.theta(), threaded[i].T_target_source.theta());
    const auto single = register_scans(targets[i], source, guesses[i], GicpSettings{});
    EXPECT_EQ(single.T_target_source.y(), serial[i].T_target_source.y());
    expect_pose_near(serial[i].T_target_source, poses[i].between(SE2(0.3, 0.2, 0.1)), 4e-3,
                     0.2 * kDeg);
  }
  const Parallel two_threads(2);
  const auto split = register_scans(targets[0], source, guesses[0], GicpSettings{}, &two_threads);
  EXPECT_EQ(split.T_target_source.x(), serial[0].T_target_source.x());
}

// A robot standing still whose 0.1 s sweep was deskewed as if it moved: the registrations
// onto scans of the room measure how far that twist is off, and where their poses go once
// the scan is deskewed right.
TEST(Gicp, RegistrationsMeasureTheTwistASweepWasWronglyDeskewedWith) {
  const sim::World room = sim::mocap_room();
  const SE2 at(0.3, 0.2, 0.1);
  const Scan raw = test::static_scan(room, at, 720).with_sweep_time(0.1);
  const Eigen::Vector3d wrong(0.3, -0.2, 0.8);  // m/s, m/s, rad/s
  const PreparedScan bent = preprocess(raw, PreprocessSettings{}, SweepMotion{wrong, {}});
  std::vector<RegistrationResult> results;
  for (int i = 0; i < 4; ++i) {
    const SE2 target_pose(0.1 * i, -0.05 * i, 0.03 * i);
    const PreparedScan target = prepare(room, target_pose, 0.0, 1);
    results.push_back(register_scans(target, bent, target_pose.between(at), GicpSettings{}));
    ASSERT_TRUE(results.back().ok());
  }
  std::vector<const RegistrationResult*> measured;
  for (const auto& r : results) measured.push_back(&r);
  const std::optional<Eigen::Vector3d> correction = sweep_twist_correction(measured);
  ASSERT_TRUE(correction.has_value());
  EXPECT_NEAR(correction->x(), -wrong.x(), 0.05);
  EXPECT_NEAR(correction->y(), -wrong.y(), 0.05);
  EXPECT_NEAR(correction->z(), -wrong.z(), 0.05);
  // Deskewed with the corrected twist, the scan registers where the first-order step puts it.
  const PreparedScan mended = redeskew(bent, SweepMotion{wrong + *correction, {}});
  for (int i = 0; i < 4; ++i) {
    const SE2 target_pose(0.1 * i, -0.05 * i, 0.03 * i);
    const PreparedScan target = prepare(room, target_pose, 0.0, 1);
    const Eigen::Vector3d step = pose_step_for_sweep(results[i], *correction);
    const SE2& T = results[i].T_target_source;
    const SE2 stepped(T.x() + step.x(), T.y() + step.y(), T.theta() + step.z());
    const RegistrationResult again = register_scans(target, mended, stepped, GicpSettings{});
    ASSERT_TRUE(again.ok());
    expect_pose_near(stepped, again.T_target_source, 2e-3, 0.1 * kDeg);
    expect_pose_near(again.T_target_source, target_pose.between(at), 2e-3, 0.1 * kDeg);
  }
  // Beams seen at once (no sweep times) measure nothing.
  const RegistrationResult flat =
      register_scans(prepare(room, SE2()), prepare(room, at), at, GicpSettings{});
  EXPECT_FALSE(sweep_twist_correction({&flat}).has_value());
}

}  // namespace
}  // namespace a1slam
