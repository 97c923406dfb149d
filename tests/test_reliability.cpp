// A run that is stopped, killed or handed what it cannot use: it says so, keeps what it has and
// never crashes.
#include <gtest/gtest.h>

#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/g2o.hpp"
#include "a1slam/io/tum.hpp"
#include "cli_process.hpp"
#include "test_helpers.hpp"

namespace a1slam {
namespace {

using test::BackgroundCli;
using test::cli;

// 4000 scans: about ten seconds of work, long enough to be stopped half way.
std::string simulate_long_run(const test::TempDir& dir) {
  const std::string sim = (dir / "sim").string();
  EXPECT_EQ(cli("simulate --preset office_loop --duration 400 -o " + sim).code, 0);
  return sim + "/scans.log";
}

// `a1slam run` on the long run in the background, output in dir/out, messages in
// dir/run.txt; null unless its first checkpoint appeared within a minute.
std::unique_ptr<BackgroundCli> start_long_run(const test::TempDir& dir,
                                              const std::string& options = "") {
  const std::string log = simulate_long_run(dir);
  auto run = std::make_unique<BackgroundCli>(
      "run " + log + " -q " + options + " -o " + (dir / "out").string(), dir / "run.txt");
  if (!BackgroundCli::wait_for_file(dir / "out/graph.g2o", 60)) return nullptr;
  return run;
}

bool wait_for_text(const std::filesystem::path& log, const std::string& text, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (std::filesystem::exists(log) && io::read_file(log).find(text) != std::string::npos)
      return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

TEST(Reliability, AStopSignalSavesTheEstimatesAsTheyAreAndExits130) {
  test::TempDir dir;
  const auto run = start_long_run(dir);
  ASSERT_NE(run, nullptr);
  const auto out = dir / "out";
  run->signal(SIGINT);
  EXPECT_EQ(run->wait(), 130) << io::read_file(dir / "run.txt");
  EXPECT_NE(io::read_file(dir / "run.txt").find("SIGINT: stopping"), std::string::npos);
  const auto stats = nlohmann::json::parse(io::read_file(out / "stats.json"));
  EXPECT_TRUE(stats["interrupted"].get<bool>());
  const std::size_t used = stats["scans"]["used"];
  EXPECT_LT(used, 4000u);                                        // stopped half way ...
  EXPECT_EQ(io::read_tum(out / "trajectory.tum").size(), used);  // ... with every output
  EXPECT_EQ(io::read_tum(out / "online.tum").size(), used);
  EXPECT_EQ(io::read_g2o(out / "graph.g2o").size(), used);
  EXPECT_TRUE(std::filesystem::exists(out / "map.png"));
  EXPECT_NE(io::read_file(out / "report.html").find("This run was stopped by a signal"),
            std::string::npos);
}

TEST(Reliability, ASecondSignalExitsAtOnceWithTheOnlineTrajectory) {
  test::TempDir dir;
  const auto run = start_long_run(dir, "--set map.resolution=0.02");
  ASSERT_NE(run, nullptr);
  const auto out = dir / "out";
  run->signal(SIGTERM);
  ASSERT_TRUE(wait_for_text(dir / "run.txt", "SIGTERM: stopping", 10));
  run->signal(SIGTERM);
  EXPECT_EQ(run->wait(), 143);
  const std::string said = io::read_file(dir / "run.txt");
  EXPECT_NE(said.find("SIGTERM again: exiting now"), std::string::npos) << said;
  EXPECT_GT(io::read_tum(out / "online.tum").size(), 50u);
}

TEST(Reliability, SighupIsHandledAsATermination) {
  test::TempDir dir;
  const auto run = start_long_run(dir);
  ASSERT_NE(run, nullptr);
  const auto out = dir / "out";
  run->signal(SIGHUP);
  EXPECT_EQ(run->wait(), 129);
  EXPECT_TRUE(nlohmann::json::parse(io::read_file(out / "stats.json"))["interrupted"].get<bool>());
}

// kill -9 cannot be caught: what survives is the last checkpoint, every 5 s of data.
TEST(Reliability, AKilledRunLeavesItsLastCheckpoint) {
  test::TempDir dir;
  const auto run = start_long_run(dir);
  ASSERT_NE(run, nullptr);
  const auto out = dir / "out";
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  run->signal(SIGKILL);
  EXPECT_EQ(run->wait(), 128 + SIGKILL);
  const Trajectory online = io::read_tum(out / "online.tum");
  EXPECT_GE(online.size(), 50u);  // 5 s at 10 Hz
  EXPECT_GE(io::read_tum(out / "trajectory.tum").size(), 50u);
  EXPECT_GE(io::read_g2o(out / "graph.g2o").size(), 50u);
}

// ... and the run resumed from it ends as the run would have, bit for bit (solves at once, so
// that both runs are repeatable).
TEST(Reliability, AKilledRunResumedFromItsCheckpointEndsAsIfNeverStopped) {
  test::TempDir dir;
  const std::string repeatable = "--set global.background=false";
  const auto run = start_long_run(dir, repeatable);
  ASSERT_NE(run, nullptr);
  const auto out = dir / "out";
  ASSERT_TRUE(BackgroundCli::wait_for_file(out / "session.a1s", 60));
  run->signal(SIGKILL);
  EXPECT_EQ(run->wait(), 128 + SIGKILL);
  const std::string log = (dir / "sim/scans.log").string();
  const std::size_t saved = io::read_tum(out / "online.tum").size();
  ASSERT_LT(saved, 4000u) << "killed before the end";

  const auto wrong = cli("run " + log + " -q -o " + out.string() + " --resume");
  EXPECT_NE(wrong.code, 0);
  EXPECT_NE(
      wrong.output.find(
          "settings differ from this command's: global.background: false (here background: true)"),
      std::string::npos)
      << wrong.output;
  const auto resumed = cli("run " + log + " -q -o " + out.string() + " --resume " + repeatable);
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  const auto whole = cli("run " + log + " -q -o " + (dir / "whole").string() + " " + repeatable);
  ASSERT_EQ(whole.code, 0) << whole.output;
  EXPECT_EQ(io::read_file(out / "trajectory.tum"), io::read_file(dir / "whole/trajectory.tum"))
      << "resumed after " << saved << " scans";
  EXPECT_EQ(io::read_file(out / "online.tum"), io::read_file(dir / "whole/online.tum"));
  const auto stats = nlohmann::json::parse(io::read_file(out / "stats.json"));
  EXPECT_EQ(stats["scans"]["used"], 4000);

  const auto elsewhere = cli("run " + (dir / "whole/trajectory.tum").string() + " -q -o " +
                             out.string() + " --resume " + repeatable);
  EXPECT_NE(elsewhere.output.find("--resume goes on with the same input"), std::string::npos)
      << elsewhere.output;
  const auto none = cli("run " + log + " -q -o " + (dir / "empty").string() + " --resume");
  EXPECT_NE(none.output.find("no session.a1s to resume from"), std::string::npos) << none.output;
}

TEST(Reliability, AMapThatCannotBeMadeLeavesEveryOtherOutput) {
  test::TempDir dir;
  const std::string sim = (dir / "sim").string(), out = (dir / "out").string();
  ASSERT_EQ(cli("simulate --preset a1_2 --duration 6 -o " + sim).code, 0);
  const auto run = cli("run " + sim + "/scans.log -o " + out + " --set map.max_memory_mib=0.01");
  EXPECT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("warning: no map: the map would span"), std::string::npos)
      << run.output;
  for (const char* file :
       {"trajectory.tum", "online.tum", "graph.g2o", "stats.json", "report.html"})
    EXPECT_TRUE(std::filesystem::exists(out + "/" + file)) << file;
  EXPECT_FALSE(std::filesystem::exists(out + "/map.pgm"));
  const auto stats = nlohmann::json::parse(io::read_file(out + "/stats.json"));
  EXPECT_NE(stats["map"]["error"].get<std::string>().find("map.max_memory_mib"), std::string::npos);
}

TEST(Reliability, ARunOwnsItsOutputDirectory) {
  test::TempDir dir;
  const std::string sim = (dir / "sim").string(), out = (dir / "out").string();
  ASSERT_EQ(cli("simulate --preset a1_2 --duration 3 -o " + sim).code, 0);
  std::filesystem::create_directories(out);
  io::write_file_atomic(out + "/ape_over_time.png", "from an earlier run with ground truth");
  io::write_file_atomic(out + "/notes.txt", "the user's own file");
  const auto refused = cli("run " + sim + "/scans.log --no-clobber -o " + out);
  EXPECT_EQ(refused.code, 1);
  EXPECT_NE(refused.output.find("holds an earlier run's outputs (ape_over_time.png)"),
            std::string::npos)
      << refused.output;
  ASSERT_EQ(cli("run " + sim + "/scans.log -o " + out).code, 0);
  EXPECT_FALSE(std::filesystem::exists(out + "/ape_over_time.png"));  // not this run's
  EXPECT_TRUE(std::filesystem::exists(out + "/notes.txt"));           // not a1slam's
  // An output directory that cannot be made fails before any work is done.
  const auto blocked = cli("run " + sim + "/scans.log -o " + out + "/notes.txt/sub");
  EXPECT_EQ(blocked.code, 1);
  EXPECT_NE(blocked.output.find("cannot make the output directory"), std::string::npos)
      << blocked.output;
}

}  // namespace
}  // namespace a1slam
