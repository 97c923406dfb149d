// End-to-end accuracy of the SLAM pipeline on the simulator's A1 presets, with the bounds of
// the pipeline issue: trajectories within a stated error of ground truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "a1slam/eval/metrics.hpp"
#include "a1slam/io/log_reader.hpp"
#include "a1slam/io/sim_files.hpp"
#include "a1slam/pipeline.hpp"
#include "a1slam/sim/simulator.hpp"
#include "scan_factory.hpp"
#include "test_helpers.hpp"

namespace a1slam {
namespace {

struct Outcome {
  double online_ape = 0.0, final_ape = 0.0;
  std::size_t scans = 0, accepted = 0, motion_only = 0;
  Trajectory final_trajectory;
};

Outcome run(const sim::SimulatedRun& sim, SlamConfig config) {
  Pipeline pipeline(config);
  std::size_t next_imu = 0;
  for (const Scan& scan : sim.scans) {
    for (; next_imu < sim.imu.size() &&
           sim.imu[next_imu].time <= scan.timestamp + scan.sweep_duration();
         ++next_imu) {
      pipeline.add_imu(sim.imu[next_imu].time, sim.imu[next_imu].yaw_rate);
    }
    pipeline.add_scan(scan);
  }
  Outcome o;
  o.online_ape = eval::ape(sim.ground_truth, pipeline.online_trajectory()).translation.rmse;
  pipeline.optimize_all();
  o.final_trajectory = pipeline.trajectory();
  o.final_ape = eval::ape(sim.ground_truth, o.final_trajectory).translation.rmse;
  o.scans = sim.scans.size();
  o.accepted = pipeline.stats().accepted;
  o.motion_only = pipeline.stats().motion_only;
  return o;
}

class Presets : public ::testing::TestWithParam<std::string> {};

TEST_P(Presets, NormalWalkWithinOneCentimetre) {
  const Outcome o = run(sim::simulate(sim::preset(GetParam())), SlamConfig{});
  EXPECT_EQ(o.accepted, o.scans) << "scans lost";
  EXPECT_LE(o.final_ape, 0.01);
  EXPECT_LE(o.online_ape, 0.02);
  RecordProperty("final_ape_m", std::to_string(o.final_ape));
}

TEST_P(Presets, HardProfileWithinThreeCentimetres) {
  const Outcome o = run(sim::simulate(sim::preset(GetParam(), true)), SlamConfig{});
  EXPECT_EQ(o.accepted, o.scans);
  EXPECT_LE(o.final_ape, 0.03);
}

TEST_P(Presets, AggressiveMotionAtTenHertzWithinThreeCentimetres) {
  const Outcome o = run(sim::simulate(sim::preset(GetParam(), false, true)), SlamConfig{});
  EXPECT_EQ(o.accepted, o.scans);
  EXPECT_LE(o.final_ape, 0.03);
}

TEST_P(Presets, AggressiveMotionAtFiveHertzWithGyroWithinFiveCentimetres) {
  sim::SimulationSettings s = sim::preset(GetParam(), false, true);
  s.lidar.rate = 5.0;
  SlamConfig config;
  config.motion.use_imu = true;  // 0.2 s sweeps with 2 rad/s turn bursts need the gyro
  const Outcome o = run(sim::simulate(s), config);
  EXPECT_EQ(o.accepted, o.scans);
  EXPECT_EQ(o.motion_only, 0u);
  EXPECT_LE(o.final_ape, 0.05);
}

INSTANTIATE_TEST_SUITE_P(A1, Presets, ::testing::Values("a1_1", "a1_2", "a1_3", "a1_4"));

// Without a gyro, a 0.2 s sweep bent by a turn burst is found by turn-rate hypotheses, and a
// turn that outruns them by the correlative matcher (without it: 0.24-0.69 m on 3 of these 20
// runs; without either: 0.75-2.2 m).
class AggressiveFiveHertz : public ::testing::TestWithParam<std::string> {};

TEST_P(AggressiveFiveHertz, FromScansAloneWithinFiveCentimetresOnEverySeed) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    sim::SimulationSettings s = sim::preset(GetParam(), false, true);
    s.lidar.rate = 5.0;
    s.seed = seed;
    const Outcome o = run(sim::simulate(s), SlamConfig{});
    EXPECT_EQ(o.accepted, o.scans) << "seed " << seed;
    EXPECT_LE(o.final_ape, 0.05) << "seed " << seed;
  }
}

INSTANTIATE_TEST_SUITE_P(A1, AggressiveFiveHertz,
                         ::testing::Values("a1_1", "a1_2", "a1_3", "a1_4"));

// Where the office loop's corners end a turn, the motion model (past poses) still turns and the
// sweep is deskewed bent; the window's registrations measure the sweep's own twist.
TEST(Pipeline, TheSweepsTwistMeasuredByTheWindowKeepsCornersStraight) {
  sim::SimulationSettings s = sim::preset("office_loop");
  s.path.duration = 150.0;
  const sim::SimulatedRun sim = sim::simulate(s);
  SlamConfig off;
  off.motion.measure_sweep = false;
  const double measured = run(sim, SlamConfig{}).final_ape;
  const double extrapolated = run(sim, off).final_ape;
  EXPECT_LT(measured, 0.012);
  EXPECT_LT(2.0 * measured, extrapolated);
}

// A rotating 360° scanner whose log gives no beam timing: deskewed over the median scan period,
// as accurate as with the sweep time given (the A1 presets: 20-130 % worse without deskewing).
TEST(Pipeline, SweepTimeOfUntimedFullTurnsIsInferred) {
  for (const std::string preset : {"a1_1", "a1_3"}) {
    const sim::SimulatedRun timed = sim::simulate(sim::preset(preset));
    sim::SimulatedRun untimed = timed;
    for (Scan& scan : untimed.scans) {
      std::fill(scan.relative_times.begin(), scan.relative_times.end(), 0.0);
      scan.metadata.time_increment = 0.0;
      scan.metadata.timing_stated = false;  // as a source that does not say
      ASSERT_TRUE(scan.needs_sweep_time());
    }
    const double given = run(timed, SlamConfig{}).final_ape;
    const double inferred = run(untimed, SlamConfig{}).final_ape;
    SlamConfig off;
    off.preprocess.infer_sweep_time = false;
    const double simultaneous = run(untimed, off).final_ape;
    EXPECT_LE(inferred, 1.05 * given) << preset;
    EXPECT_GT(simultaneous, 1.15 * given)
        << preset << ": the test would not notice a missing inference";
  }
}

TEST(Pipeline, DistanceBasedKeyframesKeepTheAccuracy) {
  const sim::SimulatedRun sim = sim::simulate(sim::preset("a1_2"));
  SlamConfig config;
  config.window.keyframe_distance = 0.1;
  config.window.keyframe_angle = 0.2;
  Pipeline pipeline(config);
  for (const Scan& scan : sim.scans) pipeline.add_scan(scan);
  EXPECT_EQ(pipeline.stats().accepted, sim.scans.size());
  EXPECT_LT(pipeline.stats().keyframes, sim.scans.size() / 2);  // 0.34 m/s: about one in three
  EXPECT_GT(pipeline.stats().keyframes, sim.scans.size() / 8);
  EXPECT_EQ(pipeline.kept_keyframes().size(), pipeline.stats().kept_keyframes);
  pipeline.optimize_all();
  EXPECT_LE(eval::ape(sim.ground_truth, pipeline.trajectory()).translation.rmse, 0.01);
}

TEST(Pipeline, DeterministicWhateverTheThreadCount) {
  sim::SimulationSettings s = sim::preset("a1_3");
  s.path.duration = 8.0;
  const sim::SimulatedRun sim = sim::simulate(s);
  SlamConfig one, two;
  one.threads = 1;
  two.threads = 2;
  one.global.background = two.global.background = false;
  const Outcome a = run(sim, two), b = run(sim, two), c = run(sim, one);
  ASSERT_EQ(a.final_trajectory.size(), c.final_trajectory.size());
  for (std::size_t i = 0; i < a.final_trajectory.size(); ++i) {
    EXPECT_EQ(a.final_trajectory[i].pose.x(), b.final_trajectory[i].pose.x());
    EXPECT_EQ(a.final_trajectory[i].pose.x(), c.final_trajectory[i].pose.x());
    EXPECT_EQ(a.final_trajectory[i].pose.theta(), c.final_trajectory[i].pose.theta());
  }
}

// A robot that stops (its last scan, seen again and again): every scan keeps its pose, but once
// it has settled no keyframe and no factor is added while it stands still, so the graph grows by
// poses alone.
TEST(Pipeline, StandingStillAddsNothingButPoses) {
  sim::SimulationSettings s = sim::preset("a1_2");
  s.path.duration = 5.0;
  const sim::SimulatedRun sim = sim::simulate(s);
  Pipeline pipeline{SlamConfig{}};
  for (const Scan& scan : sim.scans) pipeline.add_scan(scan);
  Scan still = sim.scans.back();
  std::size_t factors = 0, keyframes = 0;
  SE2 settled;
  const std::size_t seconds = 100, settle = 50;
  for (std::size_t i = 1; i <= 10 * seconds; ++i) {
    still.timestamp += 0.1;
    const ScanResult r = pipeline.add_scan(still);
    ASSERT_TRUE(r.accepted);
    if (i == settle) {  // the motion model has stopped too: from here on nothing but poses
      factors = pipeline.graph().factors().size();
      keyframes = pipeline.stats().keyframes;
      settled = r.T_world_scan;
    } else if (i > settle) {
      // The scan repeated was taken walking: its sweep, deskewed as the window measures it
      // against its own earlier copies, moves it by up to a millimetre either way.
      ASSERT_LT((r.T_world_scan.translation() - settled.translation()).norm(), 2e-3) << i;
      EXPECT_TRUE(r.standing_still) << i;
    }
  }
  EXPECT_EQ(pipeline.graph().factors().size(), factors);
  EXPECT_EQ(pipeline.stats().keyframes, keyframes);
  EXPECT_GE(pipeline.stats().standing_still, 10 * seconds - settle);
  EXPECT_EQ(pipeline.graph().size(), sim.scans.size() + 10 * seconds);
  pipeline.optimize_all();
  EXPECT_LT(
      (pipeline.trajectory().poses().back().pose.translation() - settled.translation()).norm(),
      1e-3);
}

TEST(Pipeline, RejectsBadScansWithReasonsAndKeepsGoing) {
  sim::SimulationSettings s = sim::preset("a1_2");
  s.path.duration = 3.0;
  const sim::SimulatedRun sim = sim::simulate(s);
  Pipeline pipeline{SlamConfig{}};
  EXPECT_TRUE(pipeline.add_scan(sim.scans[0]).accepted);
  EXPECT_TRUE(pipeline.add_scan(sim.scans[1]).accepted);
  const ScanResult repeat = pipeline.add_scan(sim.scans[1]);
  EXPECT_FALSE(repeat.accepted);
  EXPECT_EQ(repeat.rejection, ScanRejection::timestamp_not_increasing) << repeat.rejection_detail;
  Scan empty = sim.scans[2];
  std::fill(empty.ranges.begin(), empty.ranges.end(), std::numeric_limits<double>::quiet_NaN());
  const ScanResult none = pipeline.add_scan(empty);
  EXPECT_FALSE(none.accepted);
  EXPECT_EQ(none.rejection, ScanRejection::too_few_points);
  Scan nan_time = sim.scans[3];
  nan_time.timestamp = std::nan("");
  EXPECT_FALSE(pipeline.add_scan(nan_time).accepted);
  for (std::size_t k = 3; k < sim.scans.size(); ++k)
    EXPECT_TRUE(pipeline.add_scan(sim.scans[k]).accepted) << k;
  EXPECT_EQ(pipeline.stats().rejected.size(), 3u);
  EXPECT_LE(eval::ape(sim.ground_truth, pipeline.trajectory()).translation.rmse, 0.01);
}

// Sparse scans (one a second, 0.8 m apart), three in a row of which register nowhere (arcs at
// random ranges, nothing the world has). The scan after them is placed by the motion model
// alone, predicting no motion since: where the newest keyframe is, but no robot standing still
// there. It becomes a keyframe, so that the scans after it register against what it saw, and
// they track as before. (Taken for standing still, it was no keyframe: on freiburg-campus
// every later scan was searched for at one keyframe, a metre further back each scan, below.)
TEST(Pipeline, AScanNothingRegistersIsAKeyframeWhereTheMotionModelPutsIt) {
  sim::SimulationSettings s = sim::preset("office_loop");
  s.lidar.rate = 1.0;
  s.lidar.field_of_view_deg = 180.0;
  s.lidar.beams = 360;
  s.lidar.range_max = 30.0;
  s.lidar.motion_distortion = false;
  s.path.duration = 60.0;
  sim::SimulatedRun sim = sim::simulate(s);
  const std::size_t first_lost = 20, after_gap = first_lost + 3;
  std::mt19937 random(7);
  std::uniform_real_distribution<double> anywhere(1.0, 15.0);
  for (std::size_t k = first_lost; k < after_gap; ++k) {
    std::vector<double>& ranges = sim.scans[k].ranges;
    for (std::size_t i = 0; i < ranges.size(); ++i)
      ranges[i] = i % 12 == 0 ? anywhere(random) : ranges[i - 1];
  }
  Pipeline pipeline{SlamConfig{}};
  Trajectory after;
  for (std::size_t k = 0; k < sim.scans.size(); ++k) {
    const ScanResult r = pipeline.add_scan(sim.scans[k]);
    ASSERT_TRUE(r.accepted) << k;
    if (k >= first_lost && k < after_gap) {
      EXPECT_TRUE(r.motion_only) << k;
    }
    if (k == after_gap) {
      EXPECT_TRUE(r.motion_only);
      EXPECT_TRUE(r.keyframe);
    }
    if (k > after_gap) after.push_back(r.timestamp, r.T_world_scan);
  }
  const eval::TrackingResult t = eval::tracking(sim.ground_truth, after);
  EXPECT_LE(t.bad_share, 0.05) << t.bad << " of " << t.pairs << " pairs bad";
}

TEST(Pipeline, InvalidConfigNamesTheField) {
  SlamConfig config;
  config.window.size = 0;
  try {
    Pipeline p(config);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("window.size"), std::string::npos);
  }
}

// Along a corridor the scans cannot fix the motion along it: registrations are degenerate,
// and odometry must carry the estimate there. 4 m of travel.
sim::SimulatedRun corridor_walk(const sim::OdometrySettings& odometry) {
  sim::SimulationSettings s = sim::preset("a1_2");
  s.world = sim::corridor();
  s.path.shape = "square";
  s.path.width = 20.0;
  s.path.height = 0.4;
  s.path.speed = 0.5;
  s.path.duration = 8.0;
  s.lidar.range_max = 8.0;
  s.gait.enabled = false;
  s.odometry = odometry;
  return sim::simulate(s);
}

eval::ApeResult run_with_odometry(const sim::SimulatedRun& sim, Pipeline* pipeline) {
  for (std::size_t k = 0; k < sim.scans.size(); ++k)
    pipeline->add_scan(sim.scans[k], sim.odometry[k].pose);
  pipeline->optimize_all();
  return eval::ape(sim.ground_truth, pipeline->trajectory());
}

TEST(Pipeline, OdometryFactorsHoldTheGraphInAFeaturelessCorridor) {
  const sim::SimulatedRun sim = corridor_walk(sim::OdometrySettings{});
  SlamConfig config;
  config.motion.use_odometry = true;
  Pipeline pipeline(config);
  const eval::ApeResult ape = run_with_odometry(sim, &pipeline);
  EXPECT_GT(pipeline.stats().registrations.degenerate, pipeline.stats().registrations.total / 2);
  // The odometry's own scale error (2 %) over 4 m of travel, not worse.
  EXPECT_LE(ape.translation.max, 0.12);
}

TEST(Pipeline, ACorridorsWallsHoldTheHeadingWhileOdometryTurnsAway) {
  // Odometry whose heading wanders 0.2 rad per metre (4 m: 3.9° at worst): the degenerate
  // registrations still fix the heading and the side, so mostly only the corridor's axis is
  // odometry's (dropping them, the estimate follows odometry's heading: 3.9°).
  sim::OdometrySettings drifting;
  drifting.yaw_drift = 0.2;
  drifting.yaw_bias = 0.0;
  const sim::SimulatedRun sim = corridor_walk(drifting);
  const eval::ApeResult odometry_alone = eval::ape(sim.ground_truth, sim.odometry);
  SlamConfig config;
  config.motion.use_odometry = true;
  Pipeline pipeline(config);
  const eval::ApeResult ape = run_with_odometry(sim, &pipeline);
  EXPECT_GT(pipeline.stats().registrations.degenerate, pipeline.stats().registrations.total / 2);
  EXPECT_GE(odometry_alone.rotation.max, 3.0);  // the drift to hold against
  EXPECT_LE(ape.rotation.max, 1.5);
  EXPECT_LE(ape.translation.max, 0.12);
}

// Forward-looking scans (180°, 4 m range) two seconds apart, walking 0.6 m each along a
// corridor past posts and doorways, then along bare walls: there every registration is
// degenerate, the correlative matcher runs (the gap bounds nothing), and its best along the
// axis is biased short (the scan overlaps the map the more, the less it moved). Along the axis
// the pose follows the velocity measured among the posts instead.
struct CorridorWalk {
  double true_x = 0.0, estimated_x = 0.0;
  std::size_t held = 0;
};

CorridorWalk walk_past_posts(const SlamConfig& config) {
  sim::World world;
  world.segments = {
      {{-2.0, -1.0}, {40.0, -1.0}}, {{-2.0, 1.0}, {40.0, 1.0}}, {{-2.0, -1.0}, {-2.0, 1.0}}};
  world.add_box({1.0, 0.7}, {1.6, 1.0});
  world.add_box({2.3, -1.0}, {2.5, -0.5});
  world.add_box({3.6, 0.4}, {4.4, 1.0});
  world.circles = {{{1.2, -0.4}, 0.2}, {{2.9, 0.3}, 0.1}, {{4.8, -0.6}, 0.15}};
  Pipeline pipeline(config);
  CorridorWalk walk;
  for (int k = 0; k < 30; ++k) {
    walk.true_x = 0.6 * k;
    Scan scan = test::static_scan(world, SE2(walk.true_x, 0.0, 0.0), 361, 0.005, 4.0, k + 1,
                                  std::numbers::pi);
    scan.timestamp = 2.0 * k;
    pipeline.add_scan(scan);
  }
  pipeline.optimize_all();
  walk.estimated_x = pipeline.trajectory().poses().back().pose.x();
  walk.held = pipeline.stats().held;
  return walk;
}

TEST(Pipeline, AlongABareCorridorThePoseFollowsTheMeasuredVelocity) {
  const CorridorWalk held = walk_past_posts(SlamConfig{});
  SlamConfig never;
  never.frontend.velocity_registrations = 0;
  const CorridorWalk matched = walk_past_posts(never);
  EXPECT_GT(held.held, 20u);  // the bare walls from the seventh scan on
  EXPECT_NEAR(held.estimated_x, held.true_x, 0.2);
  EXPECT_LT(matched.estimated_x, matched.true_x - 5.0);  // the matcher alone stops there
}

// Intel's raw odometry errs by up to 0.2 m and 11° a step (and its heading drifts): searched
// only within that of it, the scans match, and the whole run stays within 0.25 m of the
// reference (10.9 m before the search was bounded by odometry's error).
TEST(PipelineShared, RealLogWithOdometryWithinAQuarterMetre) {
  A1SLAM_REQUIRE_SHARED(path, "carmen/intel-rawodom.log.gz");
  A1SLAM_REQUIRE_SHARED(reference, "carmen/intel-corrected.log.gz");
  SlamConfig config;
  config.motion.use_odometry = true;
  Pipeline pipeline(config);
  io::LogReader reader(path, io::LogOptions{});
  while (auto record = reader.next_scan()) pipeline.add_scan(record->scan, record->odometry);
  EXPECT_EQ(pipeline.stats().accepted, 906u);  // 4 scans have timestamps that go back
  pipeline.optimize_all();
  const Trajectory t = pipeline.trajectory();
  // Consecutive scans of this thinned log are at most 1.15 m apart; allow twice that.
  for (std::size_t i = 1; i < t.size(); ++i) {
    EXPECT_LE((t[i].pose.translation() - t[i - 1].pose.translation()).norm(), 2.3)
        << "jump at pose " << i;
  }
  const eval::ApeResult ape = eval::ape(io::read_trajectory(reference), t);
  EXPECT_LE(ape.translation.rmse, 0.25);
  RecordProperty("ape_rmse", std::to_string(ape.translation.rmse));
}

// A whole real log mapped from its scans alone, with the default settings.
Trajectory mapped_from_scans_alone(const std::filesystem::path& log) {
  Pipeline pipeline{SlamConfig{}};
  io::LogReader reader(log, io::LogOptions{});
  while (auto record = reader.next_scan()) pipeline.add_scan(record->scan);
  pipeline.optimize_all();
  return pipeline.trajectory();
}

// The pair whose translation is furthest off the reference's.
const eval::TrackingPair& worst_step(const eval::TrackingResult& r) {
  return *std::max_element(r.list.begin(), r.list.end(), [](const auto& a, const auto& b) {
    return a.translation_error < b.translation_error;
  });
}

// A real log thinned to keyframes (GMapping's result log of freiburg-079), from the scans
// alone: at most 3 % of consecutive pairs off the reference's motion by 0.1 m or 2°.
TEST(PipelineShared, ThinnedRealLogTracksFromScansAlone) {
  A1SLAM_REQUIRE_SHARED(path, "carmen/freiburg-079-corrected.log.gz");
  const auto r = eval::tracking(io::read_trajectory(path), mapped_from_scans_alone(path));
  EXPECT_GT(r.pairs, 4700u);
  EXPECT_LE(r.bad_share, 0.03) << r.bad << " of " << r.pairs << " pairs bad";
  RecordProperty("bad_share", std::to_string(r.bad_share));
}

// The front end alone (no closures to mend it) on the first `scans` scans of a real log,
// with `voxel_size`: its consecutive pairs against the log's reference poses.
eval::TrackingResult front_end_tracking(const std::filesystem::path& log, double voxel_size,
                                        int scans) {
  SlamConfig config;
  config.preprocess.voxel_size = voxel_size;
  config.loop.enabled = false;
  Pipeline pipeline(config);
  io::LogReader reader(log, io::LogOptions{});
  for (int n = 0; n < scans; ++n) {
    auto record = reader.next_scan();
    if (!record) break;
    pipeline.add_scan(record->scan);
  }
  pipeline.optimize_all();
  return eval::tracking(io::read_trajectory(log), pipeline.trajectory());
}

// Freiburg's campus, outdoors (keyframes a metre apart, its stamps all 0: taken in order at
// 10 Hz): at scan 95 a few scans in a row register nowhere, the motion model then predicts no
// motion, and the next scan, placed at the newest keyframe by the motion model alone, was
// taken for standing still there. No keyframe after it, every later scan was searched for at
// that one and the front end never found itself again: 95 % of the pairs bad.
TEST(PipelineShared, TrackingResumesWhereScansRegisteredNowhere) {
  A1SLAM_REQUIRE_SHARED(path, "carmen/freiburg-campus-corrected.log.gz");
  const eval::TrackingResult r = front_end_tracking(path, 0.04, 400);
  EXPECT_LE(r.bad_share, 0.2) << r.bad << " of " << r.pairs << " pairs bad";
  RecordProperty("bad_share", std::to_string(r.bad_share));
}

// No pair's turn more than `max_deg` off the reference's; the largest recorded.
void expect_every_turn_within(const eval::TrackingResult& r, double max_deg) {
  ASSERT_FALSE(r.list.empty());
  const auto worst = std::max_element(
      r.list.begin(), r.list.end(),
      [](const auto& a, const auto& b) { return a.rotation_error < b.rotation_error; });
  EXPECT_LE(worst->rotation_error, max_deg) << "deg, at " << worst->t1 << " s";
  ::testing::Test::RecordProperty("largest_rotation_error_deg",
                                  std::to_string(worst->rotation_error));
}

// GICP turning a scan further from the prediction than the wide search looks found another
// minimum: on acapulco (0.036 m voxels) the one registration of scan 154 that made a factor
// turned a straight walk 93° until such registrations were refused.
TEST(PipelineShared, NoRegistrationTurnsAScanBeyondTheWideSearch) {
  A1SLAM_REQUIRE_SHARED(path, "carmen/acapulco-corrected.log.gz");
  const auto r = front_end_tracking(path, 0.036, 200);
  EXPECT_EQ(r.pairs, 199u);
  expect_every_turn_within(r, 10.0);
}

// Nor one that turned further from its own initial guess than GICP's basin reaches: on intel
// (0.038 m voxels), turning on the spot at 1596 s, the window's registrations from the
// prediction slid 89° into a look-alike of the room, and four of them made the scan's factors.
TEST(PipelineShared, NoRegistrationSlidesBeyondGicpsBasin) {
  A1SLAM_REQUIRE_SHARED(path, "carmen/intel-corrected.log.gz");
  const auto r = front_end_tracking(path, 0.038, 545);
  EXPECT_GE(r.pairs, 540u);
  expect_every_turn_within(r, 10.0);
}

// Down aces' corridor (148-185 s, a metre a scan) every registration is degenerate and the
// correlative match places each scan: its walls tell nothing along the corridor, a few door
// frames and posts far ahead (points too isolated for a covariance) tell how far it went, and
// without them each scan was laid about a metre short.
TEST(PipelineShared, ACorridorsLengthComesFromItsIsolatedPoints) {
  A1SLAM_REQUIRE_SHARED(path, "carmen/aces-corrected.log.gz");
  const auto r = front_end_tracking(path, 0.04, 62);
  EXPECT_EQ(r.pairs, 61u);
  ASSERT_FALSE(r.list.empty());
  const auto& worst = worst_step(r);
  EXPECT_LE(worst.translation_error, 0.3) << "m, at " << worst.t1 << " s";
  RecordProperty("largest_translation_error_m", std::to_string(worst.translation_error));
}

// Fhw's scan at 1334.85 s, turning a corner into a corridor: the wide search and the newest
// keyframe's registration from the plain prediction put it where the reference does, but
// every other registration there is degenerate, and from the plain prediction seven older
// keyframes agreed on a pose 1.5 m along the corridor; theirs replaced the anchored ones (the
// closures found later locked the error in: 0.59 m APE). Now the two that agree keep it.
TEST(PipelineShared, TheNewestKeyframeConfirmingTheWideSearchKeepsItsPose) {
  A1SLAM_REQUIRE_SHARED(path, "carmen/fhw-corrected.log.gz");
  const auto r = front_end_tracking(path, 0.04, 262);
  EXPECT_EQ(r.pairs, 261u);
  std::size_t checked = 0;
  for (const auto& pair : r.list) {
    if (pair.t1 < 1320.0) continue;
    ++checked;
    EXPECT_LE(pair.translation_error, 0.15) << "m, at " << pair.t1 << " s";
  }
  EXPECT_GE(checked, 10u);
}

// Intel, 360-395 s, from the scans alone: the robot walks a corridor, slows down, spins on the
// spot and walks on. The first scan of the spin registers degenerately everywhere; held along
// the corridor to the walking speed measured before, it was placed 0.8 m on, and the spin and
// the step out of it with it (1.7 m off). A scan turned further than the prediction is trusted
// keeps where the wide search and GICP put it: every step within 0.35 m (0.29 m).
TEST(PipelineShared, AScanThatTurnedWhereTheVelocityDidNotIsNotHeldToIt) {
  A1SLAM_REQUIRE_SHARED(path, "carmen/intel-corrected.log.gz");
  const auto r = front_end_tracking(path, 0.04, 115);
  std::size_t checked = 0;
  for (const auto& pair : r.list) {
    if (pair.t1 < 360.0 || pair.t1 > 395.0) continue;
    ++checked;
    EXPECT_LE(pair.translation_error, 0.35) << "m, at " << pair.t1 << " s";
  }
  EXPECT_GE(checked, 15u);
}

// Edmonton's convention centre, from the scans alone: open halls whose far walls hold each
// registration's rotation better than its translation, and few revisits to mend drift. Its
// skip factors weighing what each registration measured keep it within 1 m of the reference
// (0.77 m); with one fixed sigma for every registration 1.24 m.
TEST(PipelineShared, AnOpenHallsFarWallsHoldTheRotation) {
  A1SLAM_REQUIRE_SHARED(path, "carmen/edmonton-corrected.log.gz");
  const eval::ApeResult ape = eval::ape(io::read_trajectory(path), mapped_from_scans_alone(path));
  EXPECT_LE(ape.translation.rmse, 1.0);
  RecordProperty("ape_rmse", std::to_string(ape.translation.rmse));
}

// Fhw from the scans alone: a spin on the spot at 476 s loses about 60° of heading, which
// closures 150 scans later undo. Where the map bends is where the front end was unsure (a
// weak link: one registration or none); with two registrations weak too, it shifted by 3.5 m
// at scan 22 (two registrations, both right) and APE was 1.12 m. Elsewhere closures move a
// step by up to 1.7 m at every voxel size. Within 0.3 m (0.18 m) since a corridor's scan the
// wide search and the newest keyframe agree on keeps its pose (0.59 m before).
TEST(PipelineShared, ClosuresBendTheMapWhereTheFrontEndWasUnsure) {
  A1SLAM_REQUIRE_SHARED(path, "carmen/fhw-corrected.log.gz");
  const Trajectory reference = io::read_trajectory(path);
  const Trajectory t = mapped_from_scans_alone(path);
  const auto r = eval::tracking(reference, t);
  ASSERT_FALSE(r.list.empty());
  const auto& worst = worst_step(r);
  EXPECT_LE(worst.translation_error, 2.0) << "m, at " << worst.t1 << " s";
  const eval::ApeResult ape = eval::ape(reference, t);
  EXPECT_LE(ape.translation.rmse, 0.3);
  RecordProperty("ape_rmse", std::to_string(ape.translation.rmse));
}

}  // namespace
}  // namespace a1slam
