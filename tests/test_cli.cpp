// The a1slam tool as a user runs it: subcommands, outputs that parse back, clear errors.
#include <fmt/core.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "a1slam/eval/metrics.hpp"
#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/g2o.hpp"
#include "a1slam/io/tum.hpp"
#include "cli_process.hpp"
#include "test_helpers.hpp"

namespace a1slam {
namespace {

using Result = test::CliResult;
using test::cli;

TEST(Cli, SimulateRunEvalEndToEnd) {
  test::TempDir dir;
  const std::string sim = (dir / "sim").string(), out = (dir / "out").string();
  ASSERT_EQ(cli("simulate --preset a1_2 --duration 6 -o " + sim).code, 0);
  // --set before the log must not swallow it.
  const Result run = cli("run --set window.size=10 " + sim + "/scans.log -o " + out +
                         " --ground-truth " + sim + "/ground_truth.tum");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("60 scans (60 used"), std::string::npos) << run.output;
  for (const char* file : {"map.pgm", "map.yaml", "map.png", "report.html", "scans.tsv"}) {
    EXPECT_TRUE(std::filesystem::exists(out + "/" + file)) << file;
  }
  const std::string report = io::read_file(out + "/report.html");
  EXPECT_NE(report.find("data:image/png;base64,iVBOR"), std::string::npos);  // images inlined
  EXPECT_EQ(report.find("http"), std::string::npos);  // nothing fetched from a network
  EXPECT_NE(report.find("APE (final)"), std::string::npos);
  const Trajectory trajectory = io::read_tum(out + "/trajectory.tum");
  EXPECT_EQ(trajectory.size(), 60u);
  EXPECT_EQ(io::read_tum(out + "/online.tum").size(), 60u);
  EXPECT_EQ(io::read_g2o(out + "/graph.g2o").size(), 60u);
  const auto stats = nlohmann::json::parse(io::read_file(out + "/stats.json"));
  EXPECT_EQ(stats["scans"]["used"], 60);
  EXPECT_NE(stats["config"].get<std::string>().find("  size: 10  #"), std::string::npos);
  EXPECT_GT(stats["real_time_factor"].get<double>(), 1.0);
  EXPECT_TRUE(stats["timing_us"]["total"].contains("p99"));
  const Result ape = cli("eval ape " + sim + "/ground_truth.tum " + out + "/trajectory.tum --json");
  ASSERT_EQ(ape.code, 0) << ape.output;
  const auto j = nlohmann::json::parse(ape.output);
  EXPECT_LT(j["translation_m"]["rmse"].get<double>(), 0.01);
  EXPECT_EQ(j["translation_m"]["count"], 60);
  const Result rpe =
      cli("eval rpe " + sim + "/ground_truth.tum " + out + "/trajectory.tum --delta 1 --unit m");
  EXPECT_EQ(rpe.code, 0) << rpe.output;
  EXPECT_NE(rpe.output.find("RPE (delta 1 m)"), std::string::npos);
  const Result map =
      cli("map " + sim + "/scans.log " + out + "/trajectory.tum -o " + (dir / "map").string() +
          " --ground-truth " + sim + "/ground_truth.tum --set map.resolution=0.1");
  ASSERT_EQ(map.code, 0) << map.output;
  const auto yaml = io::read_file((dir / "map/map.yaml").string());
  EXPECT_NE(yaml.find("resolution: 0.1"), std::string::npos) << yaml;
  const Result plot = cli("eval ape " + sim + "/ground_truth.tum " + out +
                          "/trajectory.tum --plot " + (dir / "plots").string());
  EXPECT_EQ(plot.code, 0);
  EXPECT_TRUE(std::filesystem::exists(dir / "plots/trajectories.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "plots/ape_over_time.png"));
  const Result info = cli("info " + sim + "/scans.log");
  EXPECT_NE(info.output.find("720 per scan"), std::string::npos) << info.output;
}

TEST(Cli, TrackingAndSweepInferenceAreReported) {
  test::TempDir dir;
  const std::string sim = (dir / "sim").string(), out = (dir / "out").string();
  ASSERT_EQ(cli("simulate --preset a1_1 --duration 5 -o " + sim).code, 0);
  // The same log without its sweep time: a 360° scanner's sweep is inferred, and said so.
  std::string log = io::read_file(sim + "/scans.log");
  const auto param = log.find("PARAM laser_sweep_time");
  ASSERT_NE(param, std::string::npos);
  log.erase(param, log.find('\n', param) + 1 - param);
  io::write_file_atomic(dir / "untimed.log", log);
  const Result info = cli("info " + (dir / "untimed.log").string());
  EXPECT_NE(info.output.find("cover 360 degrees (a rotating scanner)"), std::string::npos)
      << info.output;
  const Result run = cli("run " + (dir / "untimed.log").string() + " -o " + out);
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("deskewed over the median scan period, 0.1000 s"), std::string::npos)
      << run.output;
  const auto stats = nlohmann::json::parse(io::read_file(out + "/stats.json"));
  EXPECT_GT(stats["sweep"]["inferred_scans"].get<int>(), 40);
  EXPECT_TRUE(stats["front_end"]["anchors"].contains("prediction"));
  const Result tracking =
      cli("eval tracking " + sim + "/ground_truth.tum " + out + "/trajectory.tum --json");
  ASSERT_EQ(tracking.code, 0) << tracking.output;
  const auto t = nlohmann::json::parse(tracking.output);
  EXPECT_EQ(t["pairs"], 49);
  EXPECT_EQ(t["bad"], 0);
  EXPECT_EQ(t["list"].size(), 49u);
  const Result tight = cli("eval tracking " + sim + "/ground_truth.tum " + out +
                           "/trajectory.tum --max-translation 1e-6");
  EXPECT_NE(tight.output.find("49 of 49 consecutive pairs bad"), std::string::npos) << tight.output;
  EXPECT_NE(tight.output.find("bad pairs by fault: turn 0, short "), std::string::npos)
      << tight.output;
  const auto faults =
      nlohmann::json::parse(cli("eval tracking " + sim + "/ground_truth.tum " + out +
                                "/trajectory.tum --max-translation 1e-6 --json")
                                .output)["faults"];
  EXPECT_EQ(faults["turn"].get<int>() + faults["short"].get<int>() + faults["long"].get<int>() +
                faults["sideways"].get<int>(),
            49);
}

// A keyframe log as the public CARMEN ones are (a scan a second, 180° ahead, beams at once,
// 30 m): simulated without distortion, its log says the beams are simultaneous and the run
// takes them so (before, the log said they spread over a second and every sweep was bent).
TEST(Cli, ASimultaneousSparseLogIsTrackedAsItSays) {
  test::TempDir dir;
  const std::string sim = (dir / "sim").string(), out = (dir / "out").string();
  ASSERT_EQ(cli("simulate --preset office_loop --rate 1 --fov 180 --beams 360 --range-max 30 "
                "--no-distortion --duration 80 -o " +
                sim)
                .code,
            0);
  EXPECT_NE(io::read_file(sim + "/scans.log").find("PARAM laser_sweep_time 0.000000"),
            std::string::npos);
  const Result info = cli("info " + sim + "/scans.log");
  EXPECT_NE(info.output.find("181 per scan"), std::string::npos) << info.output;
  EXPECT_NE(info.output.find("the log says its beams are simultaneous"), std::string::npos)
      << info.output;
  const Result run = cli("run " + sim + "/scans.log -o " + out);
  ASSERT_EQ(run.code, 0) << run.output;
  const auto stats = nlohmann::json::parse(io::read_file(out + "/stats.json"));
  EXPECT_EQ(stats["sweep"]["inferred_scans"].get<int>(), 0);
  const auto ape = nlohmann::json::parse(
      cli("eval ape " + sim + "/ground_truth.tum " + out + "/trajectory.tum --json").output);
  EXPECT_LT(ape["translation_m"]["rmse"].get<double>(), 0.05);
}

// Ten minutes of the CARMEN-like office (a scan a second round its ring of corridors, 180°
// ahead, beams at once, 30 m), simulated with `args` into `dir`/sim: that directory.
std::string simulate_sparse_office(const test::TempDir& dir, const std::string& args) {
  const std::string sim = (dir / "sim").string();
  const Result simulated =
      cli("simulate --preset office_loop --rate 1 --fov 180 --beams 360 --range-max 30 "
          "--no-distortion --duration 600 " +
          args + " -o " + sim);
  EXPECT_EQ(simulated.code, 0) << simulated.output;
  return sim;
}

struct Scored {
  double ape = 0.0;  ///< m, translation rmse
  int bad = 0;       ///< consecutive pairs outside eval tracking's default bounds
  double bad_share = 0.0;
};

// `a1slam run` on the simulated log in `sim` with `args`, into `out`, scored against its
// ground truth.
Scored run_and_score(const std::string& sim, const std::string& out, const std::string& args) {
  const Result run = cli("run " + sim + "/scans.log -q -o " + out + args);
  EXPECT_EQ(run.code, 0) << run.output;
  const std::string files = sim + "/ground_truth.tum " + out + "/trajectory.tum --json";
  const auto ape = nlohmann::json::parse(cli("eval ape " + files).output);
  const auto tracking = nlohmann::json::parse(cli("eval tracking " + files).output);
  return {ape["translation_m"]["rmse"].get<double>(), tracking["bad"].get<int>(),
          tracking["bad_share"].get<double>()};
}

// The office from a wheeled robot (no gait): every step within the bounds (measured: 0.0081 m
// APE, none of 599 pairs bad; the same on seeds 1-6).
TEST(Cli, ASparseLogRoundTheOfficeIsTracked) {
  test::TempDir dir;
  const std::string sim = simulate_sparse_office(dir, "--no-gait --seed 3");
  const Scored scored = run_and_score(sim, (dir / "out").string(), "");
  EXPECT_LT(scored.ape, 0.03);
  EXPECT_EQ(scored.bad, 0);
}

// The same with the A1's gait (seed 1): its pitch, sampled once a second, tilts every scan
// alike, and the floor shows as a wall 10-11 m ahead that moves with the robot. Unbalanced,
// that line outvotes the corridors' pillars and door jambs in the wide search (4.4 m APE, 15 %
// bad pairs, steps lost whole); balanced by their surfaces' directions
// (frontend.normal_balance_weight), the pillars, facing every way, hold each step.
TEST(Cli, ACorridorsPillarsOutvoteAFloorLineMovingWithTheRobot) {
  test::TempDir dir;
  const std::string sim = simulate_sparse_office(dir, "--seed 1");
  const Scored balanced = run_and_score(sim, (dir / "balanced").string(), "");
  EXPECT_LT(balanced.ape, 0.5);
  EXPECT_LT(balanced.bad_share, 0.1);
  const Scored unbalanced =
      run_and_score(sim, (dir / "unbalanced").string(), " --set frontend.normal_balance_weight=1");
  EXPECT_GT(unbalanced.ape, 2.0) << "the test would not notice the balance missing";
  EXPECT_GT(unbalanced.bad_share, 0.12);
}

// The room is seen again and again: the points of scans 30 s apart lie on each other, as
// closely with the estimate as with the ground truth.
TEST(Cli, MapConsistencyOfARunAndOfTheGroundTruth) {
  test::TempDir dir;
  const std::string sim = (dir / "sim").string(), out = (dir / "out").string();
  ASSERT_EQ(cli("simulate --preset a1_1 --duration 40 -o " + sim).code, 0);
  ASSERT_EQ(cli("run " + sim + "/scans.log -o " + out).code, 0);
  const auto measure = [&](const std::string& trajectory) {
    const Result r = cli("eval consistency " + sim + "/scans.log " + trajectory + " --json");
    EXPECT_EQ(r.code, 0) << r.output;
    return nlohmann::json::parse(r.output);
  };
  const auto estimate = measure(out + "/trajectory.tum");
  const auto truth = measure(sim + "/ground_truth.tum");
  EXPECT_EQ(estimate["scans"], 400);
  EXPECT_GT(estimate["share"].get<double>(), 0.5);
  EXPECT_LT(estimate["distance_m"]["mean"].get<double>(),
            1.5 * truth["distance_m"]["mean"].get<double>() + 0.002);
  const Result text = cli("eval consistency " + sim + "/scans.log " + out + "/trajectory.tum");
  EXPECT_NE(text.output.find("have a point of a scan 30 s or more apart within 0.3 m"),
            std::string::npos)
      << text.output;
  io::write_file_atomic(dir / "late.tum", "1000 0 0 0 0 0 0 1\n1001 0 0 0 0 0 0 1\n");
  const Result none = cli("eval consistency " + sim + "/scans.log " + (dir / "late.tum").string());
  EXPECT_NE(none.code, 0);
  EXPECT_NE(none.output.find("no scan has a trajectory pose"), std::string::npos) << none.output;
}

// A run that closes loops says so: in the report, in stats.json and as their own edges.
TEST(Cli, LoopClosuresAreReported) {
  test::TempDir dir;
  const std::string sim = (dir / "sim").string(), out = (dir / "out").string();
  ASSERT_EQ(cli("simulate --preset office_loop --duration 150 -o " + sim).code, 0);
  ASSERT_EQ(cli("run " + sim + "/scans.log -q -o " + out).code, 0);
  const auto stats = nlohmann::json::parse(io::read_file(out + "/stats.json"));
  const int accepted = stats["loops"]["accepted"];
  EXPECT_GT(accepted, 10);
  const std::string report = io::read_file(out + "/report.html");
  EXPECT_NE(report.find(fmt::format("loop closures</th><td>{} accepted of", accepted)),
            std::string::npos);
  EXPECT_EQ(test::report_data(report)["loops"].size(), static_cast<std::size_t>(accepted));
  const std::string graph = io::read_file(out + "/graph.g2o");
  std::size_t edges = 0;
  for (auto at = graph.find("EDGE_SE2_LOOP"); at != std::string::npos;
       at = graph.find("EDGE_SE2_LOOP", at + 1))
    ++edges;
  EXPECT_EQ(edges, static_cast<std::size_t>(accepted));
}

TEST(Cli, GyroInputIsAccepted) {
  test::TempDir dir;
  const std::string sim = (dir / "sim").string(), out = (dir / "out").string();
  ASSERT_EQ(cli("simulate --preset a1_1 --aggressive --rate 5 --duration 8 -o " + sim).code, 0);
  const Result run = cli("run " + sim + "/scans.log --imu " + sim + "/imu.csv -o " + out);
  ASSERT_EQ(run.code, 0) << run.output;
  const auto ape =
      eval::ape(io::read_tum(sim + "/ground_truth.tum"), io::read_tum(out + "/trajectory.tum"));
  EXPECT_LT(ape.translation.rmse, 0.05);
}

TEST(Cli, BadInputGivesAClearErrorAndNoCrash) {
  test::TempDir dir;
  io::write_file_atomic(dir / "empty.log", "");
  io::write_file_atomic(dir / "binary.log", std::string("\x7f"
                                                        "ELF\x02\x01\x01\0\0\0",
                                                        10));
  io::write_file_atomic(dir / "bad.yaml", "window:\n  sise: 3\n");
  io::write_file_atomic(dir / "twice.yaml", "window:\n  size: 5\n  size: 6\n");
  io::write_file_atomic(dir / "section.yaml", "window: 5\n");
  io::write_file_atomic(dir / "header.csv", "time,yaw_rate\n");
  io::write_file_atomic(dir / "spin.csv", "time,yaw_rate\n1.0,1000\n");
  io::write_file_atomic(dir / "one.tum", "1.0 0 0 0 0 0 0 1\n");
  const std::string out = (dir / "out").string();
  const std::pair<std::string, std::string> cases[] = {
      {"run " + (dir / "empty.log").string() + " -o " + out, "empty.log: only 0 of 0 scans usable"},
      {"run " + (dir / "binary.log").string() + " -o " + out,
       "binary.log:1: not a text CARMEN log"},
      {"run " + (dir / "missing.log").string() + " -o " + out, "missing.log: cannot open"},
      {"run x.log -o " + out + " -c " + (dir / "bad.yaml").string(),
       "bad.yaml:2: unknown key 'window.sise'"},
      {"run x.log -o " + out + " --set window.size=-1", "window.size must be"},
      // The reference is read before the log, so a bad one fails before any work is done.
      {"run x.log -o " + out + " --ground-truth " + (dir / "missing.tum").string(),
       "missing.tum: cannot open"},
      {"eval ape " + (dir / "missing.tum").string() + " " + (dir / "missing.tum").string(),
       "missing.tum: cannot open"},
      {"simulate --preset nowhere -o " + out, "unknown preset 'nowhere'"},
      // A directory is not a world file: its name is taken for a built-in's.
      {"simulate --world " + dir.path().string() + " -o " + out,
       "no such world file, nor a built-in"},
      {"run x.log -o " + out + " -c " + dir.path().string(), ": is a directory"},
      {"run x.log -o " + out + " -c " + (dir / "twice.yaml").string(),
       "twice.yaml:3: duplicate key 'window.size' (first on line 2)"},
      {"run x.log -o " + out + " -c " + (dir / "section.yaml").string(),
       "section.yaml:1: 'window' is a section, not a value"},
      {"run x.log -o " + out + " --imu " + (dir / "header.csv").string(), "no gyro samples"},
      {"run x.log -o " + out + " --imu " + (dir / "spin.csv").string(),
       "spin.csv:2: yaw rate 1000 rad/s is beyond any gyro's range"},
      {"eval ape " + (dir / "one.tum").string() + " " + (dir / "one.tum").string(),
       "an SE(2) alignment needs at least 2 associated poses, not 1"},
      {"run x.log -o " + out + " --initial-pose 1e20,0,0",
       "prior.x and prior.y (--initial-pose) must be finite and within 1e7 m"},
      {"run x.log -o " + out + " --initial-pose 0,0,nan", "prior.theta_deg (--initial-pose)"},
      {"run x.log -o " + out + " --set prior.x=1e9", "prior.x and prior.y"},
  };
  for (const auto& [args, expected] : cases) {
    const Result r = cli(args);
    EXPECT_EQ(r.code, 1) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << args << "\n" << r.output;
  }
  const std::pair<std::string, std::string> usage_errors[] = {
      // as CLI11 reports them
      {"run x.log -o " + out + " --threads 0", "--threads: Value 0 not in range 1 to 256"},
      {"run x.log -o " + out + " --threads -1", "--threads: Value -1 not in range 1 to 256"},
      {"run x.log -o " + out + " --sweep-time -0.1", "--sweep-time: must be a number >= 0"},
      {"run x.log -o " + out + " --sweep-time nan", "--sweep-time: must be a number >= 0"},
      {"eval ape a.tum b.tum --max-dt -1", "--max-dt: must be a number >= 0, got '-1'"},
      {"eval rpe a.tum b.tum --delta 0", "--delta: must be a number > 0"},
  };
  for (const auto& [args, expected] : usage_errors) {
    const Result r = cli(args);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_NE(r.output.find(expected), std::string::npos) << args << "\n" << r.output;
  }
}

TEST(CliShared, BrokenTimestampsInARealLogAreDetectedAndRunInScanOrder) {
  A1SLAM_REQUIRE_SHARED(path,
                        "carmen/infinite-corridor-corrected.log.gz");  // uint32 wrap after scan 1
  test::TempDir dir;
  const std::string out = (dir / "out").string();
  // Kept as logged, they are unusable: an error, not a silent success ...
  const Result kept = cli("run " + path.string() + " --timestamps log -o " + out);
  EXPECT_EQ(kept.code, 1) << kept.output;
  EXPECT_NE(kept.output.find("only 2 of 1941 scans usable; 1939 x timestamp not increasing"),
            std::string::npos)
      << kept.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "out/trajectory.tum"));  // what there was is kept
  // ... and by default they are found out and replaced by scan order, said so.
  const Result run = cli("run " + path.string() + " --max-scans 100 --rate 5 -o " + out);
  EXPECT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("1939 of 1941 scans (100 %) are not after the previous one"),
            std::string::npos)
      << run.output;
  const Trajectory t = io::read_tum(out + "/trajectory.tum");
  ASSERT_EQ(t.size(), 100u);
  EXPECT_NEAR(t[99].time - t[0].time, 99 * 0.2, 1e-6);
  // The same log as a reference is timed the same way.
  const Result ape = cli("eval ape " + path.string() + " " + out + "/trajectory.tum --rate 5");
  EXPECT_EQ(ape.code, 0) << ape.output;
  EXPECT_NE(ape.output.find("(100 poses)"), std::string::npos) << ape.output;
}

TEST(Cli, HelpAndDumpConfig) {
  for (const std::string sub : {"", "run ", "simulate ", "eval ", "eval ape ", "map ", "info "}) {
    const Result r = cli(sub + "--help");
    EXPECT_EQ(r.code, 0) << sub;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << sub << r.output;
  }
  const Result dump = cli("run --dump-config --set window.size=7");
  EXPECT_EQ(dump.code, 0);
  EXPECT_NE(dump.output.find("  size: 7  #"), std::string::npos) << dump.output;
  EXPECT_NE(cli("--version").output.find("a1slam 0."), std::string::npos);
}

}  // namespace
}  // namespace a1slam
