// Localization in a saved map: a second simulated run in the mapped world, on another path,
// tracked scan to map; found from an unknown start; a kidnapping detected and recovered.
#include <fmt/core.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "a1slam/config.hpp"
#include "a1slam/eval/metrics.hpp"
#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/g2o.hpp"
#include "a1slam/io/log_reader.hpp"
#include "a1slam/io/sim_files.hpp"
#include "a1slam/io/tum.hpp"
#include "a1slam/localizer.hpp"
#include "a1slam/pipeline.hpp"
#include "a1slam/sim/simulator.hpp"
#include "cli_process.hpp"
#include "test_helpers.hpp"

namespace a1slam {
namespace {

// A preset's run mapped by the pipeline: the map, and where the map frame lies in the world.
struct MappedWorld {
  LocalizationMap map;
  SE2 T_world_map;
};

MappedWorld map_run(const sim::SimulationSettings& settings) {
  SlamConfig config;
  config.global.background = false;
  Pipeline pipeline(config);
  const sim::SimulatedRun run = sim::simulate(settings);
  for (const Scan& scan : run.scans) pipeline.add_scan(scan);
  pipeline.optimize_all();
  const auto ape = eval::ape(run.ground_truth, pipeline.trajectory(), 1e-6);
  return {LocalizationMap::from_keyframes(pipeline.map_keyframes()), ape.alignment};
}

const MappedWorld& mocap_room_map() {
  static const MappedWorld mapped = map_run(sim::preset("a1_1"));
  return mapped;
}

// Every scan of `run` localized; the poses in the world frame (through the map's placement,
// no alignment of their own) against the run's ground truth, from scan `settled` on.
struct Localized {
  std::vector<LocalizationResult> results;
  double max_error = 0.0, rmse = 0.0;
};

Localized localize(const MappedWorld& mapped, const std::vector<Scan>& scans,
                   const Trajectory& truth, std::optional<SE2> initial, std::size_t settled) {
  SlamConfig config;
  Localizer localizer(mapped.map, config, initial);
  Localized out;
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    out.results.push_back(localizer.add_scan(scans[i]));
    const auto& r = out.results.back();
    if (i < settled || r.status == LocalizationStatus::lost) continue;
    const auto reference = truth.interpolate(r.time);
    const double e =
        ((mapped.T_world_map * r.pose).translation() - reference->translation()).norm();
    out.max_error = std::max(out.max_error, e);
    sum += e * e;
    ++n;
  }
  out.rmse = n > 0 ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
  return out;
}

// The first scan that was not lost.
std::size_t first_placed(const Localized& localized) {
  std::size_t first = 0;
  while (first < localized.results.size() &&
         localized.results[first].status == LocalizationStatus::lost)
    ++first;
  return first;
}

TEST(Localization, ASecondRunOnAnotherPathIsTrackedInTheMap) {
  const MappedWorld& mapped = mocap_room_map();
  for (const char* preset : {"a1_2", "a1_3", "a1_4"}) {
    const sim::SimulatedRun run = sim::simulate(sim::preset(preset));
    const SE2 start = mapped.T_world_map.inverse() * run.ground_truth[0].pose;
    const Localized known = localize(mapped, run.scans, run.ground_truth, start, 0);
    std::size_t tracked = 0;
    for (const auto& r : known.results) tracked += r.status == LocalizationStatus::tracked;
    fmt::print("{}: rmse {:.4f} max {:.4f} tracked {}/{}\n", preset, known.rmse, known.max_error,
               tracked, known.results.size());
    EXPECT_LT(known.rmse, 0.01) << preset;
    EXPECT_EQ(tracked, known.results.size()) << preset;
    // From an unknown start: found by the whole-map search within 3 scans.
    const Localized unknown = localize(mapped, run.scans, run.ground_truth, std::nullopt, 3);
    const std::size_t first = first_placed(unknown);
    fmt::print("{}: unknown start found at scan {}, rmse after {:.4f} max {:.4f}\n", preset, first,
               unknown.rmse, unknown.max_error);
    EXPECT_LT(first, 3u) << preset;
    EXPECT_LT(unknown.rmse, 0.01) << preset;
  }
}

// The robot carried off mid-run: after 200 scans of one run, the scans of another run
// continue (in time) from far across the room.
TEST(Localization, AKidnappingIsDetectedAndRecoveredWithinTenScans) {
  const MappedWorld& mapped = mocap_room_map();
  const sim::SimulatedRun first = sim::simulate(sim::preset("a1_4"));
  const sim::SimulatedRun second = sim::simulate(sim::preset("a1_2"));
  const std::size_t before = 200;
  const Eigen::Vector2d there = first.ground_truth[before - 1].pose.translation();
  std::size_t from = 0;  // the second run's scan furthest from where the robot was taken
  for (std::size_t i = 0; i < second.scans.size() / 2; ++i) {
    if ((second.ground_truth[i].pose.translation() - there).norm() >
        (second.ground_truth[from].pose.translation() - there).norm())
      from = i;
  }
  const double carried = (second.ground_truth[from].pose.translation() - there).norm();
  ASSERT_GT(carried, 1.5);
  std::vector<Scan> scans(first.scans.begin(), first.scans.begin() + before);
  Trajectory truth;
  for (std::size_t i = 0; i < before; ++i)
    truth.push_back(first.ground_truth[i].time, first.ground_truth[i].pose);
  const double shift = second.scans[from].timestamp - first.scans[before - 1].timestamp - 0.1;
  for (std::size_t i = from; i < second.scans.size(); ++i) {
    scans.push_back(second.scans[i]);
    scans.back().timestamp -= shift;
    truth.push_back(second.ground_truth[i].time - shift, second.ground_truth[i].pose);
  }
  SlamConfig config;
  Localizer localizer(mapped.map, config,
                      mapped.T_world_map.inverse() * first.ground_truth[0].pose);
  std::size_t recovered_at = 0;
  double max_error_after = 0.0;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const LocalizationResult r = localizer.add_scan(scans[i]);
    if (i < before) {
      ASSERT_EQ(r.status, LocalizationStatus::tracked) << i;
      continue;
    }
    if (recovered_at == 0 && r.status == LocalizationStatus::found) recovered_at = i;
    if (recovered_at == 0) continue;
    ASSERT_NE(r.status, LocalizationStatus::lost) << i;
    const double e =
        ((mapped.T_world_map * r.pose).translation() - truth.interpolate(r.time)->translation())
            .norm();
    max_error_after = std::max(max_error_after, e);
  }
  fmt::print("carried {:.2f} m; found again {} scans after; max error after {:.4f} m\n", carried,
             recovered_at - before, max_error_after);
  ASSERT_GT(recovered_at, 0u);
  EXPECT_LE(recovered_at - before, 10u);
  EXPECT_LT(max_error_after, 0.03);
  EXPECT_EQ(localizer.stats().relocalized, 1u);
  EXPECT_EQ(localizer.stats().searches, 1u);  // the first search after the loss found it
}

// The lidar blinded for two seconds (20 scans with no return): tracking is lost. With odometry
// the pose is dead-reckoned meanwhile, and the first scan that sees again is tracked where it
// reckoned to, between two whole-map searches; without odometry that scan waits for the next
// search. Without motion.use_odometry the odometry given is ignored (here one walking off at
// 5 m/s: a corrected CARMEN log's odometry is its reference).
TEST(Localization, WithOdometryALossIsTakenUpWhereItDeadReckonedTo) {
  const MappedWorld& mapped = mocap_room_map();
  sim::SimulatedRun run = sim::simulate(sim::preset("a1_2"));
  const std::size_t blind_from = 50, blind_to = 70;
  for (std::size_t i = blind_from; i < blind_to; ++i)
    std::fill(run.scans[i].ranges.begin(), run.scans[i].ranges.end(), 0.0);
  const double moved = (run.ground_truth[blind_to].pose.translation() -
                        run.ground_truth[blind_from - 1].pose.translation())
                           .norm();
  ASSERT_GT(moved, 0.3);
  const SE2 start = mapped.T_world_map.inverse() * run.ground_truth[0].pose;
  const auto error = [&](const LocalizationResult& r) {
    return ((mapped.T_world_map * r.pose).translation() -
            run.ground_truth.interpolate(r.time)->translation())
        .norm();
  };
  SlamConfig config;
  config.motion.use_odometry = true;
  Localizer with_odometry(mapped.map, config, start);
  double max_error_after = 0.0;
  for (std::size_t i = 0; i < run.scans.size(); ++i) {
    const LocalizationResult r = with_odometry.add_scan(run.scans[i], run.odometry[i].pose);
    if (i < blind_from) {
      ASSERT_EQ(r.status, LocalizationStatus::tracked) << i;
    } else if (i < blind_to) {
      ASSERT_NE(r.status, LocalizationStatus::tracked) << i;
    } else {
      ASSERT_EQ(r.status, LocalizationStatus::tracked) << i;
      EXPECT_FALSE(r.searched) << i;
      max_error_after = std::max(max_error_after, error(r));
    }
  }
  fmt::print("blinded over {:.2f} m; max error after {:.4f} m\n", moved, max_error_after);
  EXPECT_LT(max_error_after, 0.03);
  EXPECT_EQ(with_odometry.stats().relocalized, 1u);
  EXPECT_EQ(with_odometry.stats().found, 0u);  // no search placed it

  Localizer without(mapped.map, SlamConfig{}, start);
  for (std::size_t i = 0; i <= blind_to; ++i) {
    const SE2 walking_off(0.5 * static_cast<double>(i), 0.0, 0.0);
    const LocalizationResult r = without.add_scan(run.scans[i], walking_off);
    if (i < blind_from) {
      ASSERT_EQ(r.status, LocalizationStatus::tracked) << i;
    } else if (i == blind_to) {
      EXPECT_EQ(r.status, LocalizationStatus::lost);
    }
  }
}

// The office's corridor ring, where a single scan rarely tells one stretch of corridor from
// another: from an unknown start at five places around the ring, the search's best pose and
// its rival are followed until one matches the scan clearly better.
TEST(Localization, TheOfficeIsFoundFromAnUnknownStartWithinThreeScans) {
  sim::SimulationSettings mapping = sim::preset("office_loop");
  mapping.path.duration = 300.0;
  const MappedWorld office = map_run(mapping);
  sim::SimulationSettings second = mapping;
  second.seed = 2;
  const sim::SimulatedRun run = sim::simulate(second);
  for (const std::size_t from : {0u, 520u, 1170u, 1830u, 2440u}) {
    const std::vector<Scan> scans(run.scans.begin() + from, run.scans.begin() + from + 100);
    const Localized unknown = localize(office, scans, run.ground_truth, std::nullopt, 3);
    const std::size_t first = first_placed(unknown);
    fmt::print("office from scan {}: found at scan {}, rmse after {:.4f} max {:.4f}\n", from, first,
               unknown.rmse, unknown.max_error);
    EXPECT_LT(first, 3u) << from;
    EXPECT_LT(unknown.rmse, 0.01) << from;
  }
}

// Scans of a place the map does not hold match parts of it here and there: none may be taken
// for a pose in it. The office's scans (its corridors, rooms and corners) localized in the
// motion-capture room's map, from an unknown start.
TEST(Localization, ScansOfAnotherWorldAreNeverFound) {
  sim::SimulationSettings office = sim::preset("office_loop");
  office.path.duration = 100.0;
  const sim::SimulatedRun run = sim::simulate(office);
  const Localized elsewhere =
      localize(mocap_room_map(), run.scans, run.ground_truth, std::nullopt, 0);
  std::size_t placed = 0, searches = 0;
  for (const auto& r : elsewhere.results) {
    placed += r.status != LocalizationStatus::lost ? 1 : 0;
    searches += r.searched ? 1 : 0;
  }
  fmt::print("office scans in the room's map: {} of {} placed, {} searches\n", placed,
             elsewhere.results.size(), searches);
  EXPECT_EQ(placed, 0u);
  EXPECT_GT(searches, 100u);
}

// Intel's log with its noisy odometry split at its middle scan: the first half mapped, the
// second localized in it, odometry predicting both. Of the second half's scans within 1 m of
// the first half's reference path, at least 80 % are localized within 0.1 m of the
// reference, placed through the first half's alignment: 88 % (194 of 220; 80 % before a loss
// was taken up where the odometry dead-reckoned to). With a submap of the 6 keyframes nearest
// the prediction 52 %: these scans, a metre or more apart, see further than those.
TEST(LocalizationShared, ARealLogsSecondHalfIsLocalizedInItsFirst) {
  A1SLAM_REQUIRE_SHARED(path, "carmen/intel-noisyodom.log.gz");
  A1SLAM_REQUIRE_SHARED(reference_path, "carmen/intel-corrected.log.gz");
  std::vector<io::LogScan> scans;
  io::LogReader reader(path, io::LogOptions{});
  while (auto record = reader.next_scan()) scans.push_back(std::move(*record));
  const std::size_t half = scans.size() / 2;
  SlamConfig config;
  config.motion.use_odometry = true;
  config.global.background = false;
  Pipeline pipeline(config);
  for (std::size_t i = 0; i < half; ++i) pipeline.add_scan(scans[i].scan, scans[i].odometry);
  pipeline.optimize_all();
  const Trajectory reference = io::read_trajectory(reference_path);
  const SE2 T_reference_map = eval::ape(reference, pipeline.trajectory()).alignment;
  std::vector<Eigen::Vector2d> first_path;
  for (const StampedPose& p : reference.poses())
    if (p.time <= scans[half - 1].scan.timestamp) first_path.push_back(p.pose.translation());
  Localizer localizer(LocalizationMap::from_keyframes(pipeline.map_keyframes()), config);
  std::size_t near = 0, within = 0;
  for (std::size_t i = half; i < scans.size(); ++i) {
    const LocalizationResult r = localizer.add_scan(scans[i].scan, scans[i].odometry);
    const std::optional<SE2> truth = reference.interpolate(r.time);
    if (!truth || std::none_of(first_path.begin(), first_path.end(), [&](const auto& p) {
          return (p - truth->translation()).norm() <= 1.0;
        }))
      continue;
    ++near;
    if (r.status == LocalizationStatus::lost || r.status == LocalizationStatus::skipped) continue;
    if (((T_reference_map * r.pose).translation() - truth->translation()).norm() <= 0.1) ++within;
  }
  EXPECT_GT(near, 150u);
  EXPECT_GE(static_cast<double>(within), 0.8 * static_cast<double>(near))
      << within << " of " << near << " scans near the first half's path within 0.1 m";
  RecordProperty("share_within_0_1_m",
                 std::to_string(static_cast<double>(within) / static_cast<double>(near)));
}

// Continuing a saved session: the room mapped from one run, a second run (its times starting
// over) begun where the ground truth puts it in the map, mapped on into the same graph.
TEST(ContinuedSession, TheSecondRunIsMappedIntoTheFirstAndClosesLoopsWithIt) {
  SlamConfig config;
  config.global.background = false;
  Pipeline pipeline(config);
  const sim::SimulatedRun first = sim::simulate(sim::preset("a1_1"));
  for (const Scan& scan : first.scans) pipeline.add_scan(scan);
  pipeline.optimize_all();
  const SE2 T_world_map = eval::ape(first.ground_truth, pipeline.trajectory(), 1e-6).alignment;
  const Trajectory mapped = pipeline.trajectory();
  const std::size_t old_poses = pipeline.graph().size(),
                    old_kept = pipeline.kept_keyframes().size();

  const sim::SimulatedRun second = sim::simulate(sim::preset("a1_3"));
  ASSERT_LT(second.scans.front().timestamp, first.scans.back().timestamp);
  pipeline.begin_session(T_world_map.inverse() * second.ground_truth[0].pose);
  EXPECT_EQ(pipeline.session_start(), old_poses);
  EXPECT_EQ(pipeline.stats().scans, 0u);
  EXPECT_TRUE(pipeline.trajectory().empty());
  std::size_t accepted = 0;
  for (const Scan& scan : second.scans) accepted += pipeline.add_scan(scan).accepted ? 1 : 0;
  EXPECT_EQ(accepted, second.scans.size()) << "times starting over are not out of order";
  pipeline.optimize_all();

  // This session's poses, in the world through the first run's placement of the map.
  const Trajectory continued = pipeline.trajectory();
  ASSERT_EQ(continued.size(), second.scans.size());
  double sum = 0.0, worst = 0.0;
  for (const StampedPose& p : continued.poses()) {
    const double e = ((T_world_map * p.pose).translation() -
                      second.ground_truth.interpolate(p.time)->translation())
                         .norm();
    sum += e * e;
    worst = std::max(worst, e);
  }
  const double rmse = std::sqrt(sum / static_cast<double>(continued.size()));
  // Loop factors between the sessions' keyframes: the start's link and the closures found.
  std::size_t across = 0;
  for (const Factor& f : pipeline.graph().factors())
    across += f.kind == FactorKind::loop && f.from < old_poses && f.to >= old_poses ? 1 : 0;
  double moved = 0.0;  // the first run's poses, moved by the second
  for (std::size_t i = 0; i < old_poses; ++i)
    moved = std::max(
        moved, (pipeline.graph().pose(i).translation() - mapped[i].pose.translation()).norm());
  fmt::print(
      "continued: rmse {:.4f} max {:.4f} m; {} loop factors across; first run moved {:.4f} m\n",
      rmse, worst, across, moved);
  EXPECT_LT(rmse, 0.01);
  EXPECT_LT(worst, 0.03);
  EXPECT_GE(across, 5u);
  EXPECT_LT(moved, 0.01);
  EXPECT_GT(pipeline.kept_keyframes().size(), old_kept);
  EXPECT_EQ(pipeline.stats().scans, second.scans.size()) << "the statistics are this session's";
  EXPECT_THROW(Pipeline(config).begin_session(SE2()), std::invalid_argument);
}

// A grid becomes keyframes by views rendered from its free space: a 4 m x 3 m room, walls one
// cell thick, seen from every free cell a metre apart, each view the wall cells in its beams.
TEST(Localization, AGridIsRenderedIntoViewsOfItsWalls) {
  OccupancyImage grid;
  grid.resolution = 0.05;
  grid.width = 80;
  grid.height = 60;
  grid.origin = Eigen::Vector2d(-2.0, -1.5);
  grid.cells.assign(static_cast<std::size_t>(grid.width * grid.height), OccupancyGrid::Cell::free);
  for (int x = 0; x < grid.width; ++x) {
    for (int y = 0; y < grid.height; ++y) {
      if (x == 0 || y == 0 || x == grid.width - 1 || y == grid.height - 1)
        grid.cells[static_cast<std::size_t>(y * grid.width + x)] = OccupancyGrid::Cell::occupied;
    }
  }
  const LocalizationMap map = LocalizationMap::from_grid(grid, 1.0, 20.0, 720);
  ASSERT_EQ(map.size(), 12u);  // 4 x 3 views, one per metre
  for (std::size_t i = 0; i < map.size(); ++i) {
    EXPECT_GT(map.scans[i].size(), 150u);
    for (const auto& p : map.scans[i]) {
      const Eigen::Vector2d w = map.poses[i] * p;  // on a wall's cell centre
      const double to_wall = std::min({std::abs(w.x() + 1.975), std::abs(w.x() - 1.975),
                                       std::abs(w.y() + 1.475), std::abs(w.y() - 1.475)});
      EXPECT_LT(to_wall, 1e-9) << w.transpose();
    }
  }
  // Unknown space ends a beam unseen: with the room's walls unknown, nothing is in view.
  OccupancyImage unknown = grid;
  for (auto& c : unknown.cells) {
    if (c == OccupancyGrid::Cell::occupied) c = OccupancyGrid::Cell::unknown;
  }
  EXPECT_EQ(LocalizationMap::from_grid(unknown).size(), 0u);
  EXPECT_THROW(LocalizationMap::from_grid(grid, 0.0), std::invalid_argument);
  OccupancyImage wrong = grid;
  wrong.cells.pop_back();
  EXPECT_THROW(LocalizationMap::from_grid(wrong), std::invalid_argument);
  EXPECT_THROW(Localizer(LocalizationMap{}, SlamConfig{}), std::invalid_argument);
  SlamConfig bad;
  bad.localization.search_interval = 0;
  EXPECT_THROW(Localizer(map, bad), std::invalid_argument);
}

// The tool: a run's session, or its map_server map, as the map; what a user gets wrong.
TEST(Localization, TheLocalizeCommandInASessionOrAMapServerMap) {
  using test::cli;
  test::TempDir dir;
  const std::string mapped = (dir / "mapped").string(), second = (dir / "second").string(),
                    map = (dir / "map").string();
  ASSERT_EQ(cli("simulate --preset a1_1 -o " + mapped).code, 0);
  ASSERT_EQ(cli("simulate --preset a1_3 -o " + second).code, 0);
  const std::string saved = (dir / "saved.a1s").string();
  ASSERT_EQ(cli("run -q " + mapped + "/scans.log -o " + map + " --save-session " + saved).code, 0);
  EXPECT_EQ(io::read_file(saved), io::read_file(map + "/session.a1s"));
  const Trajectory truth = io::read_tum(second + "/ground_truth.tum");
  for (const std::string& source :
       {"--session " + map + "/session.a1s", "--map " + map + "/map.yaml"}) {
    const std::string out = (dir / "out").string();
    const auto run = cli("localize " + second + "/scans.log " + source + " -o " + out);
    ASSERT_EQ(run.code, 0) << run.output;
    EXPECT_NE(run.output.find(fmt::format("{} scans localized", truth.size())), std::string::npos)
        << run.output;
    const auto stats = nlohmann::json::parse(io::read_file(out + "/stats.json"));
    EXPECT_EQ(stats["scans"]["total"], truth.size());
    EXPECT_EQ(stats["scans"]["lost"], 0);
    EXPECT_GE(stats["scans"]["tracked"].get<double>(), 0.99 * static_cast<double>(truth.size()));
    EXPECT_GE(stats["searches"], 1);  // no --initial-pose: the start was searched for
    const Trajectory localized = io::read_tum(out + "/trajectory.tum");
    ASSERT_EQ(localized.size(), truth.size());
    const double rmse = eval::ape(truth, localized, 1e-6).translation.rmse;
    EXPECT_LT(rmse, 0.01) << source;
    const std::string table = io::read_file(out + "/localization.tsv");
    EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), static_cast<long>(truth.size()) + 1);
    EXPECT_NE(table.find("\tfound\t"), std::string::npos);
  }
  const auto none = cli("localize " + second + "/scans.log -o " + (dir / "x").string());
  EXPECT_EQ(none.code, 1);
  EXPECT_NE(none.output.find("give one of --session or --map"), std::string::npos) << none.output;
  const auto both = cli("localize " + second + "/scans.log --session " + map +
                        "/session.a1s --map " + map + "/map.yaml -o " + (dir / "x").string());
  EXPECT_NE(both.output.find("give one of --session or --map"), std::string::npos) << both.output;
  const auto foreign = cli("localize " + second + "/scans.log --session " + map +
                           "/trajectory.tum -o " + (dir / "x").string());
  EXPECT_EQ(foreign.code, 1);
  EXPECT_NE(foreign.output.find(map + "/trajectory.tum"), std::string::npos) << foreign.output;
  EXPECT_NE(foreign.output.find("not an a1slam session file"), std::string::npos);
  const auto into_map =
      cli("localize " + second + "/scans.log --session " + map + "/session.a1s -o " + map);
  EXPECT_EQ(into_map.code, 1);
  EXPECT_NE(into_map.output.find("which the outputs written there would replace"),
            std::string::npos)
      << into_map.output;
  EXPECT_TRUE(std::filesystem::exists(map + "/session.a1s"));
  const auto pose = cli("localize " + second + "/scans.log --map " + map +
                        "/map.yaml --initial-pose 1,2 -o " + (dir / "x").string());
  EXPECT_NE(pose.output.find("--initial-pose expects x,y,theta_deg"), std::string::npos);
}

// The tool: `run --session` places the new log's first scan in the session's map by a
// whole-map search, maps on, and writes the merged graph, map and session.
TEST(ContinuedSession, TheRunCommandContinuesASavedSession) {
  using test::cli;
  test::TempDir dir;
  const std::string first = (dir / "first").string(), second = (dir / "second").string(),
                    map = (dir / "map").string(), out = (dir / "out").string();
  ASSERT_EQ(cli("simulate --preset a1_1 -o " + first).code, 0);
  ASSERT_EQ(cli("simulate --preset a1_4 -o " + second).code, 0);
  ASSERT_EQ(cli("run -q " + first + "/scans.log -o " + map).code, 0);
  const std::string session = map + "/session.a1s";
  const auto run = cli("run " + second + "/scans.log --session " + session + " -o " + out);
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("the first scan found by a whole-map search"), std::string::npos)
      << run.output;
  const Trajectory truth = io::read_tum(second + "/ground_truth.tum");
  const Trajectory continued = io::read_tum(out + "/trajectory.tum");
  EXPECT_GE(continued.size() + 3, truth.size());  // placed within three scans
  EXPECT_LT(eval::ape(truth, continued, 1e-6).translation.rmse, 0.01);
  const auto stats = nlohmann::json::parse(io::read_file(out + "/stats.json"));
  EXPECT_EQ(stats["continued"]["session"], session);
  EXPECT_EQ(stats["continued"]["searched"], true);
  const auto before = nlohmann::json::parse(io::read_file(map + "/stats.json"));
  EXPECT_GT(stats["graph"]["poses"], before["graph"]["poses"]) << "the graph holds both runs";
  const PoseGraph graph = io::read_g2o(out + "/graph.g2o");
  const std::size_t old_poses = before["graph"]["poses"];
  std::size_t across = 0;  // loop factors from the first run's keyframes to the second's
  for (const Factor& f : graph.factors())
    across += f.kind == FactorKind::loop && f.from < old_poses && f.to >= old_poses ? 1 : 0;
  EXPECT_GE(across, 5u);
  // The merged session goes on again, and bad combinations are refused.
  const auto again = cli("run -q " + first + "/scans.log --session " + out +
                         "/session.a1s --initial-pose 0,0,0 -o " + (dir / "again").string());
  EXPECT_EQ(again.code, 0) << again.output;
  const auto into = cli("run " + second + "/scans.log --session " + session + " -o " + map);
  EXPECT_EQ(into.code, 1);
  EXPECT_NE(into.output.find("which the outputs written there would replace"), std::string::npos)
      << into.output;
  EXPECT_TRUE(std::filesystem::exists(session));
  const auto both = cli("run " + second + "/scans.log --session " + session + " --resume -o " +
                        (dir / "x").string());
  EXPECT_NE(both.output.find("give one"), std::string::npos) << both.output;
}

}  // namespace
}  // namespace a1slam
