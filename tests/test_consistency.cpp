// Map consistency: distances to the nearest point of a scan taken long before or after, exact
// on made-up scans, and a doubled wall seen on a simulated revisit.
#include <gtest/gtest.h>

#include "a1slam/eval/consistency.hpp"
#include "a1slam/sim/simulator.hpp"

namespace a1slam::eval {
namespace {

std::vector<Eigen::Vector2d> wall(double offset) {
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < 50; ++i) points.emplace_back(2.0 + offset, -1.0 + 0.04 * i);
  return points;
}

TEST(Consistency, DistanceToTheScansLongBeforeOrAfterOnly) {
  // Three views of one wall from the same pose: at 0 s, at 10 s 2 cm off (the same pass as the
  // first: they do not count for each other) and at 45 s 5 cm off (a revisit of both).
  const std::vector<TimedPoints> scans{
      {0.0, wall(0.0), {}}, {10.0, wall(0.02), {}}, {45.0, wall(0.05), {}}};
  Trajectory poses;
  for (const double t : {0.0, 10.0, 45.0}) poses.push_back(t, SE2(1.0, 2.0, 0.5));
  const ConsistencyResult r = consistency(scans, poses);
  EXPECT_EQ(r.scans, 3u);
  EXPECT_EQ(r.points, 150u);
  EXPECT_EQ(r.with_neighbour, 150u);
  EXPECT_NEAR(r.distance.min, 0.03, 1e-9);  // the 10 s and the 45 s scan, both ways
  EXPECT_NEAR(r.distance.max, 0.05, 1e-9);  // the first scan's nearest revisit
  EXPECT_NEAR(r.distance.mean, (0.05 + 0.03 + 0.03) / 3, 1e-9);

  ConsistencySettings tight;
  tight.max_distance = 0.04;  // the first scan's points have no revisit this close
  const ConsistencyResult t = consistency(scans, poses, tight);
  EXPECT_EQ(t.with_neighbour, 100u);
  EXPECT_NEAR(t.share, 2.0 / 3, 1e-12);

  Trajectory two;  // the 10 s scan has no pose: left out and counted
  two.push_back(0.0, SE2()), two.push_back(45.0, SE2());
  EXPECT_EQ(consistency(scans, two).scans_without_pose, 1u);
  EXPECT_THROW(consistency(scans, Trajectory({{100.0, SE2()}})), std::invalid_argument);
  tight.min_time_apart = 0.0;
  EXPECT_THROW(consistency(scans, poses, tight), std::invalid_argument);
}

TEST(Consistency, ADoubledWallOnARevisitShowsAsItsOffset) {
  sim::SimulationSettings s = sim::preset("office_loop");
  s.path.duration = 125.0;  // a lap takes 69 s: the rest of the run revisits the first lap
  const sim::SimulatedRun sim = sim::simulate(s);
  std::vector<TimedPoints> scans;
  for (const Scan& scan : sim.scans) scans.push_back(timed_points(scan));
  // The second lap placed 5 cm off in x and y (every wall of the office is 5 cm off), as a
  // missed loop closure leaves it. Scans a minute apart: the second lap's points then meet
  // only the first lap's (30 s apart, the long corridors see their own walls again).
  Trajectory doubled;
  const double second_lap = sim.ground_truth.start_time() + 70.0;
  for (const StampedPose& p : sim.ground_truth.poses())
    doubled.push_back(p.time, p.time < second_lap ? p.pose : SE2(0.05, 0.05, 0.0) * p.pose);
  ConsistencySettings minute;
  minute.min_time_apart = 60.0;
  const ConsistencyResult truth = consistency(scans, sim.ground_truth, minute);
  const ConsistencyResult off = consistency(scans, doubled, minute);
  EXPECT_GT(truth.share, 0.5) << "the revisit sees most of the first lap's walls";
  EXPECT_LT(truth.distance.mean, 0.01);
  // Not the whole 5 cm: a shifted point may land near a wall end, a pillar or a wall it runs
  // along; measured 2.5 cm against 0.3 cm.
  EXPECT_GT(off.distance.mean, 0.02) << truth.distance.mean << " m true";
  EXPECT_GT(off.distance.mean, 4.0 * truth.distance.mean);
}

}  // namespace
}  // namespace a1slam::eval
