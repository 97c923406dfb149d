#include <gtest/gtest.h>

#include <Eigen/LU>
#include <numbers>
#include <random>
#include <set>
#include <utility>

#include "a1slam/correlative_matcher.hpp"
#include "a1slam/io/carmen.hpp"
#include "a1slam/preprocess.hpp"
#include "scan_factory.hpp"
#include "test_helpers.hpp"

namespace a1slam {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::vector<Eigen::Vector2d> points_of(const Scan& scan) {
  return preprocess(scan, PreprocessSettings{}).points;
}

std::vector<Eigen::Vector2d> scan_points(const sim::World& world, const SE2& pose, int beams = 720,
                                         double noise = 0.0, unsigned seed = 1,
                                         double range_max = 12.0) {
  return points_of(test::static_scan(world, pose, beams, noise, range_max, seed));
}

void expect_pose_near(const SE2& a, const SE2& b, double tol_m, double tol_rad) {
  EXPECT_NEAR(a.x(), b.x(), tol_m);
  EXPECT_NEAR(a.y(), b.y(), tol_m);
  EXPECT_NEAR(normalize_angle(a.theta() - b.theta()), 0.0, tol_rad);
}

TEST(CorrelativeMatcher, RecoversOffsetsUpToTheWindowsEdge) {
  const sim::World office = sim::office();
  const SE2 a(-6.0, 5.0, 0.1);
  const CorrelativeSettings settings;  // ±2 m, ±90°
  const CorrelativeTarget target(scan_points(office, a, 720, 0.01, 1), settings);
  // The source seen from poses up to the window's edge away from where the prior puts it.
  const SE2 offsets[] = {SE2(1.9, 0.0, 0.0), SE2(-1.2, 0.4, 85 * kDeg), SE2(0.7, -0.45, -60 * kDeg),
                         SE2(1.85, 0.3, -88 * kDeg), SE2(-0.3, -0.5, 30 * kDeg)};
  for (const SE2& offset : offsets) {
    const SE2 b = a * SE2(offset.x(), offset.y(), 0.0) * SE2(0, 0, offset.theta());
    if (office.clearance(b.translation()) < 0.2) continue;
    const SE2 truth = a.between(b);
    const SE2 prior(truth.x() - offset.x(), truth.y() - offset.y(), truth.theta() - offset.theta());
    const CorrelativeMatch m = match(target, scan_points(office, b, 720, 0.01, 2), prior);
    ASSERT_TRUE(m.found) << "offset " << offset.x() << ", " << offset.y() << ", " << offset.theta();
    expect_pose_near(m.T_target_source, truth, 0.06, 1.0 * kDeg);
    EXPECT_GT(m.score, 0.5);
  }
}

TEST(CorrelativeMatcher, EachLevelIsTheMaximumOfTheFinestOverItsSquare) {
  const SE2 pose(0.2, 0.1, 0.3);
  const CorrelativeTarget target(scan_points(sim::mocap_room(), pose, 180), CorrelativeSettings{});
  ASSERT_EQ(target.levels(), 7);
  // On the east wall (x = 2.5 m), seen by the scan: likely; a metre inside the room: not.
  const Eigen::Vector2i wall = target.cell(pose.inverse() * Eigen::Vector2d(2.5, 0.0));
  const Eigen::Vector2i inside = target.cell(pose.inverse() * Eigen::Vector2d(1.5, 0.0));
  EXPECT_GT(target.value(0, wall.x(), wall.y()), 150);
  EXPECT_EQ(target.value(0, inside.x(), inside.y()), 0);
  for (int level = 1; level < target.levels(); ++level) {
    const int size = 1 << level;
    for (int y = 0; y < static_cast<int>(target.height()); y += 7) {
      for (int x = 0; x < static_cast<int>(target.width()); x += 5) {
        int finest = 0;
        for (int j = 0; j < size; ++j) {
          for (int i = 0; i < size; ++i)
            finest = std::max<int>(finest, target.value(0, x + i, y + j));
        }
        ASSERT_EQ(target.value(level, x, y), finest)
            << "level " << level << " at " << x << ", " << y;
      }
    }
  }
  EXPECT_EQ(target.value(3, -5, 2), 0);  // outside: empty
}

TEST(CorrelativeMatcher, BranchAndBoundEqualsExhaustiveSearch) {
  const sim::World room = sim::mocap_room();
  CorrelativeSettings settings;
  settings.linear_window = 0.6;  // the exhaustive search is slow
  settings.angular_window_deg = 25.0;
  for (const int depth : {1, 3, 5, 7}) {
    settings.depth = depth;
    // Priors on the turn and the translation keep bounds bounds.
    settings.turn_cost = depth == 5 ? 0.5 : 0.0;
    settings.translation_cost = depth >= 5 ? 0.3 : 0.0;
    const CorrelativeTarget target(scan_points(room, SE2(0.3, -0.2, 0.0), 180, 0.01, 3), settings);
    for (unsigned seed = 1; seed <= 3; ++seed) {
      const SE2 b(0.3 + 0.1 * seed, -0.2 - 0.15 * seed, 0.1 * seed);
      const auto source = scan_points(room, b, 180, 0.01, 10 + seed);
      const SE2 prior(0.05, 0.1, -0.05);
      // Some points counting several times, as matching_weights makes them.
      std::vector<std::uint8_t> weights(depth == 3 ? source.size() : 0);
      for (std::size_t i = 0; i < weights.size(); ++i) weights[i] = 1 + i % 4;
      const CorrelativeMatch fast = match(target, source, prior, {3, 0.5}, std::nullopt, weights);
      const CorrelativeMatch full = match_exhaustive(target, source, prior, {3, 0.5}, weights);
      ASSERT_TRUE(fast.found && full.found);
      EXPECT_DOUBLE_EQ(fast.score, full.score) << "depth " << depth << " seed " << seed;
      EXPECT_DOUBLE_EQ(fast.distinct_score, full.distinct_score);
      // The rivals too, each clearly different from the best and the rivals before it.
      ASSERT_EQ(fast.rivals.size(), full.rivals.size());
      for (std::size_t k = 0; k < fast.rivals.size(); ++k) {
        EXPECT_DOUBLE_EQ(fast.rivals[k].score, full.rivals[k].score) << "rival " << k;
        EXPECT_LE(fast.rivals[k].score, k == 0 ? fast.score : fast.rivals[k - 1].score);
        EXPECT_GE(
            (fast.rivals[k].T_target_source.translation() - fast.T_target_source.translation())
                    .norm() +
                (std::abs(fast.rivals[k].T_target_source.theta() - fast.T_target_source.theta()) >=
                         10.0 * kDeg
                     ? 1.0
                     : 0.0),
            0.5 - 1e-9);
      }
      EXPECT_EQ(fast.distinct_score, fast.rivals.empty() ? 0.0 : fast.rivals.front().score);
      if (fast.score == full.score)
        expect_pose_near(fast.T_target_source, full.T_target_source, 0.051, 1e-9);
      if (depth > 1) {
        EXPECT_LT(fast.evaluated, full.evaluated / 4) << "depth " << depth;
      }
    }
  }
}

// A search reads most cells through the grid's margin of zeros without a bounds test, and
// tests the rest (points beyond the margin, a window wider than it): every score is still
// the sum of the cells under the points, as value() reads them. The target fills a 3 m
// square, so that a read past a row's end would find another row's cells; the source has
// points in it and up to 5 m beyond it on every side, one per 0.2 m square (so the matcher
// keeps them all); the window of 7 m (140 cells) is wider than any margin.
TEST(CorrelativeMatcher, ScoresAreTheCellsUnderThePointsInsideAndBeyondTheMargin) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> in_square(0.0, 3.0), around(-5.0, 8.0);
  std::vector<Eigen::Vector2d> target_points, source;
  for (int i = 0; i < 3000; ++i) target_points.emplace_back(in_square(rng), in_square(rng));
  std::set<std::pair<int, int>> squares;
  for (int i = 0; i < 600; ++i) {
    const Eigen::Vector2d p = i % 2 ? target_points[i] : Eigen::Vector2d(around(rng), around(rng));
    const Eigen::Vector2i square = (p / 0.2).array().floor().cast<int>();
    if (squares.insert({square.x(), square.y()}).second) source.push_back(p);
  }
  const SE2 prior(0.02, -0.03, 0.01);
  CorrelativeSettings settings;
  settings.angular_window_deg = 2.0;
  settings.depth = 5;
  settings.min_score = 0.0;
  for (const double window : {0.5, 7.0}) {
    settings.linear_window = window;
    const CorrelativeTarget target(target_points, settings);
    const CorrelativeMatch m = match(target, source, prior, {1, 0.0});
    ASSERT_TRUE(m.found);
    // The cells as the search finds them: the rotated scan's at the prior, shifted.
    const Eigen::Vector2i shift(
        static_cast<int>(std::lround((m.T_target_source.x() - prior.x()) / settings.resolution)),
        static_cast<int>(std::lround((m.T_target_source.y() - prior.y()) / settings.resolution)));
    const Eigen::Matrix2d r = SE2(0.0, 0.0, m.T_target_source.theta()).rotation();
    double sum = 0.0;
    std::size_t outside = 0;
    for (const auto& p : source) {
      const Eigen::Vector2i c = target.cell(r * p + prior.translation()) + shift;
      sum += target.value(0, c.x(), c.y());
      outside += c.x() < 0 || c.y() < 0 || c.x() >= static_cast<int>(target.width()) ||
                 c.y() >= static_cast<int>(target.height());
    }
    EXPECT_NEAR(m.score, sum / (255.0 * static_cast<double>(source.size())), 1e-12)
        << "window " << window;
    EXPECT_GT(outside, source.size() / 4) << "the source reaches beyond the target";
  }
}

TEST(CorrelativeMatcher, ATurnCostPicksTheLeastTurnedOfLookAlikeMatches) {
  // An empty square room seen from its centre looks the same every quarter turn. Source and
  // target are taken at the same pose; from a prior turned 80°, the match at -80° from the
  // prior (the true one) and at +10° (the room's symmetry) score alike: the turn cost picks
  // the latter, the least turned from the prior; without the cost the scores tie.
  sim::World square;
  square.add_box({-3.0, -3.0}, {3.0, 3.0});
  CorrelativeSettings settings;
  const CorrelativeTarget plain(scan_points(square, SE2()), settings);
  settings.turn_cost = 0.05;
  const CorrelativeTarget costly(scan_points(square, SE2()), settings);
  const auto source = scan_points(square, SE2(), 720, 0.0, 2);
  const SE2 prior(0.0, 0.0, 80.0 * kDeg);
  const CorrelativeMatch m = match(costly, source, prior, {1, 0.5});
  ASSERT_TRUE(m.found);
  expect_pose_near(m.T_target_source, SE2(0.0, 0.0, 90.0 * kDeg), 0.06, 1.0 * kDeg);
  ASSERT_FALSE(m.rivals.empty());  // the true one, 80° from the prior: 0.1 below
  expect_pose_near(m.rivals.front().T_target_source, SE2(), 0.06, 1.0 * kDeg);
  EXPECT_LT(m.rivals.front().score, m.score - 0.08);
  const CorrelativeMatch tie = match(plain, source, prior, {1, 0.5});
  ASSERT_TRUE(tie.found);
  ASSERT_FALSE(tie.rivals.empty());
  EXPECT_GT(tie.rivals.front().score, 0.97 * tie.score);
  // The penalty is the cost times the squared turn: 0.05 × (10°)² in rad².
  EXPECT_NEAR(m.score, tie.score - 0.05 * std::pow(10.0 * kDeg, 2), 0.02);
}

TEST(CorrelativeMatcher, WholeCircleSearchFindsAnyTurn) {
  const sim::World room = sim::mocap_room();
  CorrelativeSettings settings;
  settings.angular_window_deg = 180.0;
  settings.linear_window = 1.0;
  const SE2 a(0.0, 0.0, 0.0);
  const CorrelativeTarget target(scan_points(room, a), settings);
  for (const double turn : {170.0, -150.0, 179.0, 95.0}) {
    const SE2 b(0.4, -0.3, turn * kDeg);
    const CorrelativeMatch m = match(target, scan_points(room, b, 720, 0.0, 5), SE2());
    ASSERT_TRUE(m.found);
    expect_pose_near(m.T_target_source, b, 0.06, 1.0 * kDeg);
  }
}

TEST(CorrelativeMatcher, AmbiguousCorridorMatchIsReportedAsSuch) {
  const sim::World corridor = sim::corridor();
  const sim::World office = sim::office();
  CorrelativeSettings settings;
  const CorrelativeTarget in_corridor(scan_points(corridor, SE2(0, 0, 0)), settings);
  const CorrelativeMatch along =
      match(in_corridor, scan_points(corridor, SE2(0.8, 0.05, 0.02)), SE2());
  ASSERT_TRUE(along.found);
  // Sliding along the corridor scores about as well as the true pose: no clear winner.
  EXPECT_GT(along.distinct_score, 0.9 * along.score)
      << along.score << " vs " << along.distinct_score;
  const SE2 a(-6.0, 5.0, 0.0);
  const CorrelativeTarget in_office(scan_points(office, a), settings);
  const CorrelativeMatch clear = match(in_office, scan_points(office, SE2(-5.2, 4.9, 0.3)), SE2());
  ASSERT_TRUE(clear.found);
  EXPECT_LT(clear.distinct_score, 0.8 * clear.score)
      << clear.score << " vs " << clear.distinct_score;
}

TEST(CorrelativeMatcher, ATranslationCostHoldsTheCorridorsAxisAtThePrior) {
  // Along a featureless corridor every offset scores alike; with a translation cost the
  // match stays at the prior's position along the axis (the motion model's), while the
  // across-axis offset and the turn, which the walls fix, are still found.
  const sim::World corridor = sim::corridor();
  CorrelativeSettings settings;
  settings.translation_cost = 0.02;
  std::vector<Eigen::Vector2d> walls;  // a submap reaching beyond the scan both ways
  for (const double x : {-3.0, 0.0, 3.0}) {
    const SE2 at(x, 0.0, 0.0);
    for (const auto& p : scan_points(corridor, at, 720, 0.0, 1, 8.0)) walls.push_back(at * p);
  }
  const CorrelativeTarget target(walls, settings);
  const SE2 truth(0.8, 0.05, 0.02);
  const SE2 prior(0.5, 0.3, 0.1);  // 0.3 m short along the axis, 0.25 m and 4.6° off across
  const CorrelativeMatch m = match(target, scan_points(corridor, truth, 720, 0.0, 2, 5.0), prior);
  ASSERT_TRUE(m.found);
  EXPECT_NEAR(m.T_target_source.x(), prior.x(), 0.051);
  EXPECT_NEAR(m.T_target_source.y(), truth.y(), 0.051);
  EXPECT_NEAR(m.T_target_source.theta(), truth.theta(), 1.0 * kDeg);
}

TEST(CorrelativeMatcher, CovarianceFollowsTheScoreSurface) {
  const sim::World corridor = sim::corridor();
  const sim::World room = sim::mocap_room();
  const CorrelativeSettings settings;
  // 4 m of range: the walls' points lie densely enough for a continuous likelihood along them.
  const auto near = [](const sim::World& w, const SE2& pose) {
    return scan_points(w, pose, 720, 0.0, 1, 4.0);
  };
  const CorrelativeMatch along = match(CorrelativeTarget(near(corridor, SE2()), settings),
                                       near(corridor, SE2(0.5, 0.0, 0.0)), SE2());
  const CorrelativeMatch boxed =
      match(CorrelativeTarget(near(room, SE2()), settings), near(room, SE2(0.5, 0.0, 0.0)), SE2());
  // Along the corridor (x) the surface is flat: larger spread than across it, and than in a room.
  EXPECT_GT(along.covariance(0, 0), 2.0 * along.covariance(1, 1));
  EXPECT_GT(along.covariance(0, 0), boxed.covariance(0, 0));
  EXPECT_GT(boxed.covariance.determinant(), 0.0);
}

TEST(CorrelativeMatcher, EmptyAndBadInputNeverCrash) {
  const CorrelativeSettings settings;
  const CorrelativeTarget empty({}, settings);
  const sim::World room = sim::mocap_room();
  const auto points = scan_points(room, SE2());
  EXPECT_FALSE(match(empty, points, SE2()).found);
  const CorrelativeTarget target(points, settings);
  EXPECT_FALSE(match(target, {}, SE2()).found);
  EXPECT_THROW(match(target, points, SE2(), {}, std::nullopt, {1, 2}), std::invalid_argument);
  EXPECT_FALSE(match(target, points, SE2(1e12, 0, 0)).found);
  std::vector<Eigen::Vector2d> with_nan = points;
  with_nan.push_back({std::nan(""), 0.0});
  EXPECT_TRUE(match(CorrelativeTarget(with_nan, settings), points, SE2()).found);
  CorrelativeSettings bad;
  bad.resolution = 0.0;
  EXPECT_THROW(CorrelativeTarget(points, bad), std::invalid_argument);
  bad = settings;
  bad.depth = 0;
  EXPECT_THROW(CorrelativeTarget(points, bad), std::invalid_argument);
  EXPECT_THROW(CorrelativeTarget({{0.0, 0.0}, {1e7, 1e7}}, settings), std::invalid_argument);
}

// Two scans of the Intel lab 1.5 s apart, related by the reference (GMapping-corrected) poses.
TEST(CorrelativeMatcher, RecoversARealPairFromIntel) {
  A1SLAM_REQUIRE_SHARED(log, "carmen/intel-corrected.log.gz");
  io::CarmenReader reader(log.string());
  std::vector<io::CarmenLaser> scans;
  while (auto message = reader.next()) {
    if (const auto* laser = std::get_if<io::CarmenLaser>(&*message)) scans.push_back(*laser);
    if (scans.size() > 120) break;
  }
  const CorrelativeSettings settings;
  int confident = 0;
  for (std::size_t i = 100; i + 1 < scans.size(); i += 2) {
    const SE2 truth = scans[i].pose->between(*scans[i + 1].pose);
    const CorrelativeTarget target(points_of(scans[i].scan), settings);
    const CorrelativeMatch m = match(target, points_of(scans[i + 1].scan), SE2());
    ASSERT_TRUE(m.found) << "scan " << i;
    // In a corridor a clearly different pose scores nearly as well: such a match is refused
    // by its users, so only the unambiguous ones must be right.
    if (m.distinct_score > 0.9 * m.score) continue;
    expect_pose_near(m.T_target_source, truth, 0.1, 2.0 * kDeg);
    ++confident;
  }
  EXPECT_GE(confident, 6);
}

}  // namespace
}  // namespace a1slam
