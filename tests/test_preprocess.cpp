#include <gtest/gtest.h>

#include <algorithm>
#include <optional>

#include "a1slam/preprocess.hpp"
#include "a1slam/sim/simulator.hpp"
#include "scan_factory.hpp"

namespace a1slam {
namespace {

TEST(Preprocess, GatesInvalidBeamsAndBuildsLineCovariances) {
  sim::World box;
  box.add_box({-2, -2}, {2, 2});
  Scan scan = test::static_scan(box, SE2(), 720);
  scan.ranges[0] = std::nan("");
  scan.ranges[1] = -1.0;
  scan.ranges[2] = std::numeric_limits<double>::infinity();
  scan.ranges[3] = 0.0;
  PreprocessSettings settings;
  settings.voxel_size = 0.0;
  const PreparedScan p = preprocess(scan, settings);
  EXPECT_EQ(p.beams, 720u);
  EXPECT_EQ(p.valid_beams, 716u);
  EXPECT_EQ(p.size(), 716u);
  // On the wall x = 2 (the beam straight ahead), the covariance's small axis is the x axis.
  const auto i = p.nearest({2.0, 0.0}, 0.05);
  ASSERT_TRUE(i);
  const Eigen::Matrix2d& c = p.covariances[*i];
  EXPECT_NEAR(c(0, 0), 1e-3, 1e-4);
  EXPECT_NEAR(c(1, 1), 1.0, 1e-3);
  EXPECT_FALSE(p.nearest({0.0, 0.0}, 0.5));
}

// A 2° scanner's beams are 0.7 m apart on a wall 20 m ahead: beyond the 0.5 m radius, so each
// point would have no neighbour; within three beam spacings it has three either side.
TEST(Preprocess, AFarWallOfASparseScannerKeepsItsNeighbours) {
  sim::World hall;
  hall.add_box({-25, -25}, {20, 25});
  const Scan scan = test::static_scan(hall, SE2(), 180, 0.02, 30.0);
  const auto wall_covariance = [](const PreparedScan& p,
                                  const Eigen::Vector2d& ahead) -> std::optional<Eigen::Matrix2d> {
    const auto i = p.nearest(ahead, 0.1);
    if (!i) return std::nullopt;
    return p.covariances[*i];
  };
  PreprocessSettings radius_alone;
  radius_alone.neighbor_spacings = 0.0;
  EXPECT_FALSE(wall_covariance(preprocess(scan, radius_alone), {20.0, 0.0}));

  const PreparedScan p = preprocess(scan, {});
  const auto c = wall_covariance(p, {20.0, 0.0});
  ASSERT_TRUE(c);
  EXPECT_LT((*c)(0, 0), 0.01) << "the wall's normal is the x axis";
  EXPECT_GT((*c)(1, 1), 0.99);

  // The same sweep in a submap, seen from where it was taken: the same covariances.
  const SE2 T_submap_scan(-40.0, 30.0, 0.4);
  SubmapSweep sweep{T_submap_scan.translation(), {}};
  for (const Eigen::Vector2d& q : p.points) sweep.points.push_back(T_submap_scan * q);
  const PreparedScan submap = prepare_submap({sweep}, {});
  const auto moved = wall_covariance(submap, T_submap_scan * Eigen::Vector2d(20.0, 0.0));
  ASSERT_TRUE(moved);
  const Eigen::Matrix2d rotation = T_submap_scan.rotation();
  EXPECT_TRUE(moved->isApprox(rotation * *c * rotation.transpose(), 1e-6));
}

TEST(Preprocess, VoxelGridMergesPoints) {
  sim::World box;
  box.add_box({-2, -2}, {2, 2});
  const Scan scan = test::static_scan(box, SE2(), 1440);
  PreprocessSettings settings;
  settings.voxel_size = 0.1;
  const PreparedScan p = preprocess(scan, settings);
  EXPECT_LT(p.size(), 1440u / 2);
  EXPECT_GT(p.size(), 150u);  // at least one voxel per 0.1 m along 16 m of walls
}

TEST(Preprocess, EmptyAndAllInvalidScansGiveEmptyResults) {
  EXPECT_EQ(preprocess(Scan{}, PreprocessSettings{}).size(), 0u);
  ScanMetadata m;
  m.angle_increment = 0.01;
  m.range_max = 10.0;
  const PreparedScan p =
      preprocess(Scan::uniform(0, m, std::vector<double>(100, std::nan(""))), PreprocessSettings{});
  EXPECT_EQ(p.size(), 0u);
  EXPECT_FALSE(p.nearest({0, 0}, 1.0));
}

TEST(Preprocess, DeskewingUndoesMotionDuringTheSweep) {
  sim::SimulationSettings s = sim::preset("a1_2");
  s.gait.enabled = false;
  s.lidar.noise_abs = s.lidar.noise_rel = 0.0;
  s.lidar.dropout = 0.0;
  s.path.duration = 4.0;
  const sim::SimulatedRun run = sim::simulate(s);
  const std::size_t k = run.scans.size() - 2;
  const SE2 start = run.ground_truth[k].pose;
  const Eigen::Vector3d twist = start.between(run.ground_truth[k + 1].pose).log() * s.lidar.rate;
  const auto worst = [&](const std::vector<Eigen::Vector2d>& pts) {
    double w = 0.0;
    for (const auto& p : pts) w = std::max(w, s.world.clearance(start * p));
    return w;
  };
  const double raw = worst(deskewed_points(run.scans[k], SweepMotion{}, 0.1, 30));
  const double fixed = worst(deskewed_points(run.scans[k], SweepMotion{twist, {}}, 0.1, 30));
  EXPECT_GT(raw, 0.02);
  EXPECT_LT(fixed, 0.003);
}

TEST(Preprocess, RedeskewMovesPointsAsPreprocessingWithTheNewMotionWould) {
  sim::SimulationSettings s = sim::preset("a1_2");
  s.path.duration = 2.0;
  const sim::SimulatedRun run = sim::simulate(s);
  const Scan& scan = run.scans.back();
  const SweepMotion before{Eigen::Vector3d(0.3, 0.0, 0.2), {}},
      after{Eigen::Vector3d(0.5, 0.1, 1.5), {}};
  PreprocessSettings settings;
  settings.voxel_size = 0.0;  // one point per beam, so both results line up point by point
  const PreparedScan first = preprocess(scan, settings, before);
  const PreparedScan moved = redeskew(first, after);
  const PreparedScan direct = preprocess(scan, settings, after);
  ASSERT_EQ(moved.size(), direct.size());
  ASSERT_EQ(moved.times.size(), moved.size());
  double worst_point = 0.0, covariance_change = 0.0, old_offset = 0.0;
  for (std::size_t i = 0; i < moved.size(); ++i) {
    worst_point = std::max(worst_point, (direct.points[i] - moved.points[i]).norm());
    covariance_change +=
        (direct.covariances[i] - moved.covariances[i]).norm() / static_cast<double>(moved.size());
    old_offset = std::max(old_offset, (direct.points[i] - first.points[i]).norm());
  }
  EXPECT_GT(old_offset, 0.01);   // the two motions deskew visibly differently ...
  EXPECT_LT(worst_point, 1e-6);  // ... and the moved points are where the new one puts them
  // Lines turned with the points; neighbours seen at other times move a little differently
  // (1 rad/s more turn here: a fraction of a degree for most lines).
  EXPECT_LT(covariance_change, 0.02);
  EXPECT_FALSE(moved.index);  // a source; indexed, a target like the direct one
  PreparedScan target = moved;
  index_points(&target);
  EXPECT_TRUE(target.index);
  EXPECT_EQ(target.bearing_index.size(), direct.bearing_index.size());
}

// A thin post in the middle of a room, hit by one beam of a 2° scanner: no line to give it a
// covariance, so GICP cannot use it, but it is kept apart (down a corridor such points are what
// tells how far the robot went), moved by a new deskew like the rest.
TEST(Preprocess, IsolatedPointsAreKeptApartAndMoveWithTheDeskew) {
  sim::World room;
  room.add_box({-10, -10}, {10, 10});
  room.circles = {{{5.0, 0.5}, 0.03}};
  Scan scan = test::static_scan(room, SE2(), 180);
  for (std::size_t i = 0; i < scan.size(); ++i) scan.relative_times[i] = 0.1 * i / 180.0;
  const auto near_post = [](const std::vector<Eigen::Vector2d>& points, const Eigen::Vector2d& at) {
    return std::count_if(points.begin(), points.end(),
                         [&at](const Eigen::Vector2d& p) { return (p - at).norm() < 0.1; });
  };
  const PreparedScan p = preprocess(scan, {});
  const Eigen::Vector2d post(4.97, 0.5);
  EXPECT_EQ(near_post(p.points, post), 0);
  ASSERT_EQ(near_post(p.isolated, post), 1);
  ASSERT_EQ(p.isolated_times.size(), p.isolated.size());
  const std::vector<Eigen::Vector2d> all = matching_points(p);
  EXPECT_EQ(all.size(), p.size() + p.isolated.size());
  EXPECT_EQ(near_post(all, post), 1);

  const SweepMotion after{Eigen::Vector3d(1.0, 0.0, 2.0), {}};
  const PreparedScan moved = redeskew(p, after);
  const PreparedScan direct = preprocess(scan, {}, after);
  ASSERT_EQ(moved.isolated.size(), direct.isolated.size());
  const auto i = static_cast<std::size_t>(
      std::find_if(p.isolated.begin(), p.isolated.end(),
                   [&post](const Eigen::Vector2d& q) { return (q - post).norm() < 0.1; }) -
      p.isolated.begin());
  EXPECT_GT((moved.isolated[i] - p.isolated[i]).norm(), 0.05);       // the post's beam moved ...
  EXPECT_LT((moved.isolated[i] - direct.isolated[i]).norm(), 1e-6);  // ... where it belongs
}

// A wall seen along its length: half-degree beams land up to 0.3 m apart on it 6 m ahead, and
// the likelihood grid spreads each by centimetres. The target's points fill those gaps; a
// depth jump (a door jamb a metre deep) stays open, its sides facing along the gap.
TEST(Preprocess, TargetPointsFillAWallSeenAtAGrazingAngleButNoDepthJump) {
  sim::World corridor;
  corridor.add_box({-3.0, -1.0}, {30.0, 1.0});
  const PreparedScan p = preprocess(test::static_scan(corridor, SE2(), 720, 0.0, 40.0), {});
  const auto farthest_gap = [](const std::vector<Eigen::Vector2d>& points) {
    double worst = 0.0;
    for (double x = 3.0; x <= 6.0; x += 0.01) {
      double nearest = 1e9;
      for (const auto& q : points)
        nearest = std::min(nearest, (q - Eigen::Vector2d(x, 1.0)).norm());
      worst = std::max(worst, nearest);
    }
    return worst;
  };
  EXPECT_GT(farthest_gap(matching_points(p)), 0.1) << "m";
  EXPECT_LT(farthest_gap(target_points(p, 0.05, 1.5)), 0.04) << "m";
  EXPECT_EQ(target_points(p, 0.05, 0.0).size(), matching_points(p).size());  // 0: no fill

  sim::World jamb;
  jamb.segments = {{{5.0, -3.0}, {5.0, 0.0}}, {{6.0, 0.0}, {6.0, 3.0}}};
  const PreparedScan q = preprocess(test::static_scan(jamb, SE2(), 720, 0.0, 40.0), {});
  for (const auto& point : target_points(q, 0.05, 1.5)) {
    EXPECT_FALSE(point.x() > 5.1 && point.x() < 5.9) << point.transpose();
  }
}

// A corridor's far end is a handful of points among hundreds on its walls: they count more,
// up to the bound, and the walls once. A room's walls face two directions about equally:
// nothing counts more than once.
TEST(Preprocess, MatchingWeightsBalanceACorridorsFarEndAgainstItsWalls) {
  sim::World corridor;
  corridor.add_box({-3.0, -1.0}, {12.0, 1.0});
  const PreparedScan p = preprocess(test::static_scan(corridor, SE2(), 720, 0.0, 30.0), {});
  const std::vector<std::uint8_t> weights = matching_weights(p, 4, 0.5);
  ASSERT_EQ(weights.size(), matching_points(p).size());
  std::size_t end_points = 0, wall_points = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const bool far_end = p.points[i].x() > 11.9;
    const bool wall = std::abs(std::abs(p.points[i].y()) - 1.0) < 0.01 && p.points[i].x() < 11.0;
    if (far_end) {
      ++end_points;
      EXPECT_GT(weights[i], 1) << p.points[i].transpose();
      EXPECT_LE(weights[i], 4);
    }
    if (wall) {
      ++wall_points;
      EXPECT_EQ(weights[i], 1) << p.points[i].transpose();
    }
  }
  EXPECT_GE(end_points, 10u);
  EXPECT_GT(wall_points, 10 * end_points);
  EXPECT_TRUE(matching_weights(p, 1, 0.5).empty());  // 1: off

  sim::World room;
  room.add_box({-4.0, -4.0}, {4.0, 4.0});
  const PreparedScan q = preprocess(test::static_scan(room, SE2(0.3, -0.2, 0.0), 720), {});
  for (const std::uint8_t w : matching_weights(q, 4, 0.5)) EXPECT_EQ(w, 1);
}

}  // namespace
}  // namespace a1slam
