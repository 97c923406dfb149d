#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "a1slam/sim/simulator.hpp"

namespace a1slam::sim {
namespace {

TEST(World, RayCastingHitsKnownSurfaces) {
  const World room = mocap_room();
  EXPECT_NEAR(room.cast_horizontal({0, 0}, {1, 0}), 2.5, 1e-12);
  World square;
  square.add_box({-2, -2}, {2, 2});
  square.circles.push_back({{1.0, 0.0}, 0.25});
  EXPECT_NEAR(square.cast_horizontal({0, 0}, {1, 0}), 0.75, 1e-12);
  EXPECT_NEAR(square.cast_horizontal({0, 0}, {0, 1}), 2.0, 1e-12);
  EXPECT_NEAR(square.cast_horizontal({0, 0}, {-std::sqrt(0.5), -std::sqrt(0.5)}),
              2.0 * std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(square.clearance({0, 0}), 0.75, 1e-12);
}

TEST(World, TiltedBeamHitsTheFloorOrLengthens) {
  World far;
  far.add_box({-50, -50}, {50, 50});
  const double tilt = 5.0 * std::numbers::pi / 180.0;
  const Eigen::Vector3d down(std::cos(tilt), 0.0, -std::sin(tilt));
  EXPECT_NEAR(far.cast({0, 0, 0.3}, down), 0.3 / std::sin(tilt), 1e-9);
  World near;
  near.add_box({-2, -2}, {2, 2});
  EXPECT_NEAR(near.cast({0, 0, 0.3}, down), 2.0 / std::cos(tilt), 1e-9);  // wall first, stretched
  const Eigen::Vector3d up(std::cos(0.5), 0.0, std::sin(0.5));
  EXPECT_TRUE(std::isinf(near.cast({0, 0, 0.3}, up * 1.0 / up.norm())) ||
              near.cast({0, 0, 0.3}, up) > 0.0);
}

TEST(World, ValidatesGeometry) {
  World w;
  EXPECT_THROW(w.validate(), std::invalid_argument);
  w.segments.push_back({{1, 1}, {1, 1}});
  EXPECT_THROW(w.validate(), std::invalid_argument);
  EXPECT_THROW(builtin_world("nowhere"), std::invalid_argument);
}

// A preset's settings with no gait, range noise or dropouts: every return lies on the world.
SimulationSettings noiseless(const std::string& name) {
  SimulationSettings s = preset(name);
  s.gait.enabled = false;
  s.lidar.noise_abs = s.lidar.noise_rel = 0.0;
  s.lidar.dropout = 0.0;
  return s;
}

// Every `step`th scan of a run without motion distortion: more than `valid` returns, each on
// the world where the ground truth puts it.
void expect_returns_on_the_world(const SimulationSettings& s, const SimulatedRun& run,
                                 std::size_t step, std::size_t valid) {
  for (std::size_t k = 0; k < run.scans.size(); k += step) {
    const ScanPoints pts = run.scans[k].to_points();
    EXPECT_GT(pts.valid_count(), valid);
    for (std::size_t i = 0; i < pts.points.size(); ++i) {
      if (pts.valid[i])
        EXPECT_LT(s.world.clearance(run.ground_truth[k].pose * pts.points[i]), 1e-6);
    }
  }
}

TEST(Simulator, NoiselessScanPointsLieOnTheWorld) {
  SimulationSettings s = noiseless("a1_2");
  s.lidar.motion_distortion = false;
  s.path.duration = 2.0;
  const SimulatedRun run = simulate(s);
  ASSERT_EQ(run.scans.size(), 20u);
  expect_returns_on_the_world(s, run, 5, 700);
}

// A SICK-like scanner: 181 beams over the 180° ahead, taken at once without motion distortion
// (and the scan says so: no beam timing, not a rotating scanner's to infer).
TEST(Simulator, AFieldOfViewKeepsTheBeamsAheadOnTheWorld) {
  SimulationSettings s = noiseless("office_loop");
  s.lidar.beams = 360;
  s.lidar.field_of_view_deg = 180.0;
  s.lidar.motion_distortion = false;
  s.path.duration = 3.0;
  const SimulatedRun run = simulate(s);
  const Scan& scan = run.scans.front();
  ASSERT_EQ(scan.size(), 181u);
  EXPECT_NEAR(scan.angles.front(), -0.5 * std::numbers::pi, 1e-12);
  EXPECT_NEAR(scan.angles.back(), 0.5 * std::numbers::pi, 1e-9);
  EXPECT_EQ(scan.sweep_duration(), 0.0);
  EXPECT_FALSE(scan.needs_sweep_time());
  expect_returns_on_the_world(s, run, 10, 150);
  s.lidar.field_of_view_deg = 0.0;
  EXPECT_THROW(simulate(s), std::invalid_argument);
}

TEST(Simulator, MotionDistortionMovesBeamsWithTheBody) {
  SimulationSettings s = noiseless("a1_2");
  s.path.duration = 3.0;
  const SimulatedRun run = simulate(s);
  const Scan& scan = run.scans.back();
  const ScanPoints pts = scan.to_points();
  double worst_static = 0.0;
  for (std::size_t i = 0; i < pts.points.size(); ++i) {
    if (!pts.valid[i]) continue;
    worst_static = std::max(
        worst_static, s.world.clearance(run.ground_truth.poses().back().pose * pts.points[i]));
  }
  // At 0.34 m/s the sweep start pose is wrong by up to 3.4 cm for the last beams.
  EXPECT_GT(worst_static, 0.01);
}

TEST(Simulator, PresetsMatchTheA1Experiments) {
  const double durations[] = {34.5, 14.4, 22.4, 44.3};
  const double speeds[] = {0.15, 0.34, 0.22, 0.12};
  for (int i = 0; i < 4; ++i) {
    SimulationSettings s = preset("a1_" + std::to_string(i + 1));
    s.gait.enabled = false;
    const SimulatedRun run = simulate(s);
    EXPECT_EQ(run.scans.size(), static_cast<std::size_t>(durations[i] * 10));
    const double expected = speeds[i] * (durations[i] - 0.5);  // 1 s ramp from standing
    EXPECT_NEAR(run.ground_truth.path_length(), expected, 0.05 * expected) << i;
    for (const auto& p : run.ground_truth.poses()) {
      EXPECT_GT(s.world.clearance(p.pose.translation()), 0.2) << "a1_" << i + 1 << " at " << p.time;
    }
  }
}

TEST(Simulator, DeterministicForASeed) {
  SimulationSettings s = preset("a1_4");
  s.path.duration = 3.0;
  const SimulatedRun a = simulate(s), b = simulate(s);
  ASSERT_EQ(a.scans.size(), b.scans.size());
  EXPECT_EQ(a.scans[10].ranges, b.scans[10].ranges);
  EXPECT_EQ(a.ground_truth[20].pose.x(), b.ground_truth[20].pose.x());
  s.seed += 1;
  const SimulatedRun c = simulate(s);
  EXPECT_NE(a.scans[10].ranges, c.scans[10].ranges);
}

TEST(Simulator, AggressiveMotionHasStopsAndFastTurns) {
  const SimulationSettings s = preset("a1_1", false, true);
  const BodyMotion motion(s.world, s.path, s.gait, s.seed);
  double max_rate = 0.0, stopped = 0.0;
  for (double t = 0.0; t < motion.duration(); t += 0.01) {
    max_rate = std::max(max_rate, std::abs(motion.yaw_rate(t)));
    if ((motion.nominal(t + 0.01).translation() - motion.nominal(t).translation()).norm() < 1e-5)
      stopped += 0.01;
  }
  EXPECT_GT(max_rate, 1.8);
  EXPECT_GT(stopped, 2.0);
}

TEST(Simulator, HardProfileTiltsBeamsOntoTheFloor) {
  SimulationSettings s = preset("a1_1", true);
  s.lidar.noise_abs = s.lidar.noise_rel = 0.0;
  s.lidar.motion_distortion = false;
  s.path.duration = 5.0;
  const SimulatedRun run = simulate(s);
  EXPECT_EQ(run.scans.front().size(), 360u);
  std::size_t off_world = 0, total = 0;
  for (std::size_t k = 0; k < run.scans.size(); ++k) {
    const ScanPoints pts = run.scans[k].to_points();
    for (std::size_t i = 0; i < pts.points.size(); ++i) {
      if (!pts.valid[i]) continue;
      ++total;
      if (s.world.clearance(run.ground_truth[k].pose * pts.points[i]) > 0.05) ++off_world;
    }
  }
  EXPECT_GT(off_world, total / 100) << "no floor hits or stretched ranges";
}

TEST(Simulator, ImuMeasuresTheYawRate) {
  SimulationSettings s = preset("a1_2");
  s.imu.gyro_noise = 0.0;
  s.imu.gyro_bias = 0.0;
  s.path.duration = 5.0;
  const SimulatedRun run = simulate(s);
  ASSERT_EQ(run.imu.size(), 500u);
  double integrated = 0.0;
  for (const auto& sample : run.imu) integrated += sample.yaw_rate * 0.01;
  const double truth = normalize_angle(run.ground_truth.poses().back().pose.theta() -
                                       run.ground_truth[0].pose.theta());
  EXPECT_NEAR(normalize_angle(integrated - truth), 0.0, 0.05);
}

}  // namespace
}  // namespace a1slam::sim
