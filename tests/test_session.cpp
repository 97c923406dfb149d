// Session files: a run saved half way and read back goes on bit for bit as the run itself;
// truncated, corrupt, foreign and newer files, and states whose parts do not fit, are clear
// errors.
#include <gtest/gtest.h>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/session.hpp"
#include "a1slam/sim/simulator.hpp"

namespace a1slam {
namespace {

SlamConfig repeatable() {
  SlamConfig config;
  config.global.background = false;
  return config;
}

const sim::SimulatedRun& office_run() {
  static const sim::SimulatedRun run = [] {
    sim::SimulationSettings s = sim::preset("office_loop", true);  // noisier: it drifts
    s.path.duration = 300.0;  // four laps: loop closures and global solves before and after
    return sim::simulate(s);
  }();
  return run;
}

void expect_same(const Trajectory& a, const Trajectory& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].time, b[i].time) << what << " pose " << i;
    ASSERT_EQ(a[i].pose.x(), b[i].pose.x()) << what << " pose " << i;
    ASSERT_EQ(a[i].pose.y(), b[i].pose.y()) << what << " pose " << i;
    ASSERT_EQ(a[i].pose.theta(), b[i].pose.theta()) << what << " pose " << i;
  }
}

TEST(Session, ARunSavedHalfWayGoesOnBitForBit) {
  const sim::SimulatedRun& sim = office_run();
  Pipeline whole(repeatable());
  for (const Scan& scan : sim.scans) whole.add_scan(scan);

  const std::size_t half = 1500;
  std::string bytes;
  std::size_t first_solves = 0;
  {
    Pipeline first(repeatable());
    for (std::size_t i = 0; i < half; ++i) first.add_scan(sim.scans[i]);
    ASSERT_GT(first.loop_stats().accepted, 0u) << "the saved state holds loop closures";
    ASSERT_GT(first.stats().global_solves, 0u);
    first_solves = first.stats().global_solves;
    bytes = io::format_session(first, "office");
    const LoopCloserState saved = io::parse_session(bytes, "office.a1s").state.loops;
    const auto& kept = first.kept_keyframes();
    ASSERT_EQ(saved.kept.size(), kept.size());
    for (std::size_t i = 0; i < kept.size(); ++i) {
      ASSERT_FALSE(kept[i].place.empty());
      EXPECT_EQ(saved.kept[i].place.cells(), kept[i].place.cells()) << "place " << i;
    }
  }
  io::Session session = io::parse_session(bytes, "office.a1s");
  EXPECT_EQ(session.input, "office");
  EXPECT_EQ(session.config.global.background, false);
  const auto resumed = io::restore_pipeline(std::move(session), "office.a1s");
  for (std::size_t i = half; i < sim.scans.size(); ++i) resumed->add_scan(sim.scans[i]);

  EXPECT_GT(whole.stats().global_solves, first_solves) << "and more after it";
  EXPECT_EQ(resumed->stats().scans, whole.stats().scans);
  EXPECT_EQ(resumed->stats().global_solves, whole.stats().global_solves);
  EXPECT_EQ(resumed->loop_stats().accepted, whole.loop_stats().accepted);
  EXPECT_EQ(resumed->graph().factors().size(), whole.graph().factors().size());
  expect_same(resumed->online_trajectory(), whole.online_trajectory(), "online");
  whole.optimize_all();
  resumed->optimize_all();
  expect_same(resumed->trajectory(), whole.trajectory(), "final");
}

// A continued session saved half way (its own start, times and statistics) goes on bit for
// bit too.
TEST(Session, AContinuedSessionSavedHalfWayGoesOnBitForBit) {
  const sim::SimulatedRun& sim = office_run();
  const std::size_t mapped = 600, restart = 900, half = 1300;
  const auto continued = [&](Pipeline& p, std::size_t from, std::size_t to) {
    for (std::size_t i = from; i < to; ++i) {
      Scan scan = sim.scans[i];
      scan.timestamp -= sim.scans[restart].timestamp;  // the new log's clock starts at zero
      p.add_scan(scan);
    }
  };
  const SE2 start = sim.ground_truth[restart].pose;
  Pipeline whole(repeatable());
  for (std::size_t i = 0; i < mapped; ++i) whole.add_scan(sim.scans[i]);
  whole.begin_session(start);
  continued(whole, restart, sim.scans.size());
  std::string bytes;
  {
    Pipeline first(repeatable());
    for (std::size_t i = 0; i < mapped; ++i) first.add_scan(sim.scans[i]);
    first.begin_session(start);
    continued(first, restart, half);
    bytes = io::format_session(first, "office");
  }
  const auto resumed = io::restore_pipeline(io::parse_session(bytes, "office.a1s"), "office.a1s");
  EXPECT_EQ(resumed->session_start(), whole.session_start());
  continued(*resumed, half, sim.scans.size());
  EXPECT_EQ(resumed->stats().scans, sim.scans.size() - restart);
  EXPECT_EQ(resumed->stats().accepted, whole.stats().accepted);
  expect_same(resumed->online_trajectory(), whole.online_trajectory(), "online");
  whole.optimize_all();
  resumed->optimize_all();
  expect_same(resumed->trajectory(), whole.trajectory(), "final");
}

TEST(Session, BadFilesAreClearErrors) {
  const sim::SimulatedRun& sim = office_run();
  Pipeline pipeline(repeatable());
  for (std::size_t i = 0; i < 300; ++i) pipeline.add_scan(sim.scans[i]);
  const std::string good = io::format_session(pipeline, "office");
  ASSERT_NO_THROW(io::parse_session(good, "good.a1s"));
  const auto error = [](const std::string& bytes) {
    try {
      io::parse_session(bytes, "bad.a1s");
    } catch (const io::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  for (std::size_t cut = 0; cut < good.size(); cut += 1 + good.size() / 97)
    EXPECT_NE(error(good.substr(0, cut)).find("bad.a1s: "), std::string::npos) << cut;
  EXPECT_NE(error(good.substr(0, good.size() - 1)).find("truncated"), std::string::npos);
  std::string flipped = good;
  flipped[good.size() / 2] = static_cast<char>(flipped[good.size() / 2] ^ 0x10);
  EXPECT_NE(error(flipped).find("checksum does not match"), std::string::npos);
  std::string newer = good;
  newer[8] = static_cast<char>(io::kSessionVersion + 1);  // the version, little-endian
  EXPECT_NE(error(newer).find("written by a newer a1slam"), std::string::npos);
  std::string older = good;
  older[8] = static_cast<char>(io::kSessionVersion - 1);
  EXPECT_NE(error(older).find("written by an older a1slam"), std::string::npos);
  EXPECT_NE(error("# a TUM file\n1 0 0 0 0 0 0 1\n").find("not an a1slam session file"),
            std::string::npos);

  PipelineState state = pipeline.state();
  state.loop_factors.push_back(1);  // a skip factor
  EXPECT_THROW(Pipeline(repeatable(), state), std::invalid_argument);
  state = pipeline.state();
  state.window.front().pose = state.graph.size();
  EXPECT_THROW(Pipeline(repeatable(), state), std::invalid_argument);
  state = pipeline.state();
  state.online = Trajectory();
  EXPECT_THROW(Pipeline(repeatable(), state), std::invalid_argument);
}

TEST(Session, WrittenAtomicallyAndReadFromDisk) {
  Pipeline pipeline(repeatable());
  for (std::size_t i = 0; i < 50; ++i) pipeline.add_scan(office_run().scans[i]);
  const auto path = std::filesystem::temp_directory_path() / "a1slam_test_session.a1s";
  io::write_session(path, pipeline, "office");
  const auto restored = io::restore_pipeline(io::read_session(path), path.string());
  EXPECT_EQ(restored->stats().accepted, 50u);
  expect_same(restored->online_trajectory(), pipeline.online_trajectory(), "online");
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace a1slam
