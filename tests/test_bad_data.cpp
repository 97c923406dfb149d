// Bad data inside valid files: what the pipeline does with empty, invalid and missing scans,
// a robot carried away, and odometry that jumps; each with the bound it keeps.
#include <gtest/gtest.h>

#include <limits>

#include "a1slam/eval/metrics.hpp"
#include "a1slam/pipeline.hpp"
#include "a1slam/sim/simulator.hpp"

namespace a1slam {
namespace {

sim::SimulatedRun walk(double duration) {
  sim::SimulationSettings s = sim::preset("a1_2");  // 0.34 m/s in the motion-capture room
  s.path.duration = duration;
  return sim::simulate(s);
}

// Runs the scans (with odometry when given) and returns the final trajectory.
Trajectory run(const std::vector<Scan>& scans, const std::vector<std::optional<SE2>>& odometry,
               Pipeline* pipeline) {
  for (std::size_t k = 0; k < scans.size(); ++k)
    pipeline->add_scan(scans[k], k < odometry.size() ? odometry[k] : std::nullopt);
  pipeline->optimize_all();
  return pipeline->trajectory();
}

TEST(BadData, EmptyInfiniteAndNegativeScansAreSkippedAndTheRunHolds) {
  const sim::SimulatedRun sim = walk(8.0);
  std::vector<Scan> scans = sim.scans;
  const auto every = [&](std::size_t k, double value) {
    std::fill(scans[k].ranges.begin(), scans[k].ranges.end(), value);
  };
  scans[10].ranges.clear();  // zero-length
  scans[10].angles.clear();
  scans[10].relative_times.clear();
  every(20, std::numeric_limits<double>::infinity());
  every(30, -1.0);
  every(40, std::numeric_limits<double>::quiet_NaN());
  Pipeline pipeline{SlamConfig{}};
  const Trajectory t = run(scans, {}, &pipeline);
  EXPECT_EQ(pipeline.stats().accepted, scans.size() - 4);
  EXPECT_EQ(pipeline.stats().rejected.at(ScanRejection::too_few_points), 4u);
  EXPECT_LE(eval::ape(sim.ground_truth, t).translation.rmse, 0.01);
}

// Two seconds without a scan while the robot walks on (0.7 m and 50 degrees round the
// circle) are bridged: the search around the prediction still holds the pose.
TEST(BadData, ATwoSecondSensorGapIsBridged) {
  const sim::SimulatedRun sim = walk(20.0);
  std::vector<Scan> scans;
  for (const Scan& s : sim.scans) {
    if (s.timestamp < 8.0 || s.timestamp >= 10.0) scans.push_back(s);
  }
  Pipeline pipeline{SlamConfig{}};
  const Trajectory t = run(scans, {}, &pipeline);
  EXPECT_EQ(pipeline.stats().accepted, scans.size());
  EXPECT_LE(eval::ape(sim.ground_truth, t).translation.rmse, 0.02);
}

// Five seconds (1.7 m and 120 degrees): beyond the search window. Every scan keeps a pose and
// the run tracks on from where it believes it is (the shape after the gap holds); searching
// every turn after a gap found it in simulation but cost aces (APE 4.3 -> 6.4 m: flipped
// corridors), so it is not done.
TEST(BadData, AFiveSecondSensorGapIsTrackedOn) {
  const sim::SimulatedRun sim = walk(20.0);
  std::vector<Scan> scans;
  Trajectory truth_after;
  for (std::size_t k = 0; k < sim.scans.size(); ++k) {
    const Scan& s = sim.scans[k];
    if (s.timestamp >= 8.0 && s.timestamp < 13.0) continue;
    if (s.timestamp >= 13.0) truth_after.push_back(s.timestamp, sim.ground_truth[k].pose);
    scans.push_back(s);
  }
  Pipeline pipeline{SlamConfig{}};
  const Trajectory t = run(scans, {}, &pipeline);
  EXPECT_EQ(pipeline.stats().accepted, scans.size());
  EXPECT_LE(eval::ape(truth_after, t).translation.max, 0.05);
}

// The robot carried 1 m and 70 degrees away between two scans (kidnapped) in a room that
// looks alike when turned: SLAM cannot know it moved (global relocalisation is the
// localisation mode's), but every scan keeps a pose and the run tracks on from where it
// believes it is: after the jump, the trajectory has the shape of the true one.
TEST(BadData, AKidnappedRobotIsTrackedOn) {
  const sim::SimulatedRun sim = walk(20.0);
  std::vector<Scan> scans;
  Trajectory truth_after;
  for (std::size_t k = 0; k < sim.scans.size(); ++k) {
    if (k >= 60 && k < 90) continue;  // carried from scan 60's place to scan 90's, at once
    Scan s = sim.scans[k];
    if (k >= 90) {
      s.timestamp -= 30 * 0.1 - 0.1;  // the next scan, 0.1 s later
      truth_after.push_back(s.timestamp, sim.ground_truth[k].pose);
    }
    scans.push_back(std::move(s));
  }
  ASSERT_GT(sim.ground_truth[60].pose.between(sim.ground_truth[90].pose).translation().norm(), 0.8);
  Pipeline pipeline{SlamConfig{}};
  const Trajectory t = run(scans, {}, &pipeline);
  EXPECT_EQ(pipeline.stats().accepted, scans.size());
  EXPECT_LE(eval::ape(truth_after, t).translation.max, 0.05);
}

// Wheel odometry that jumps 100 m (a reset, an overflow) halfway: the scans disagree, and
// they win.
TEST(BadData, AnOdometryJumpDoesNotCarryTheEstimateAway) {
  const sim::SimulatedRun sim = walk(12.0);
  std::vector<std::optional<SE2>> odometry;
  for (std::size_t k = 0; k < sim.scans.size(); ++k) {
    const SE2 pose = sim.odometry[k].pose;
    odometry.push_back(k < 60 ? pose : SE2(100, -40, 1.0) * pose);
  }
  SlamConfig config;
  config.motion.use_odometry = true;
  Pipeline pipeline(config);
  const Trajectory t = run(sim.scans, odometry, &pipeline);
  EXPECT_EQ(pipeline.stats().accepted, sim.scans.size());
  EXPECT_EQ(pipeline.stats().odometry_jumps, 1u);
  EXPECT_LE(eval::ape(sim.ground_truth, t).translation.max, 0.05);
}

}  // namespace
}  // namespace a1slam
