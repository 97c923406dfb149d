#include <gtest/gtest.h>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/sim_files.hpp"
#include "test_helpers.hpp"

namespace a1slam {
namespace {

TEST(WorldFile, RoundTripsAndRejectsBadInput) {
  test::TempDir dir;
  const sim::World room = sim::mocap_room();
  io::write_file_atomic(dir / "room.yaml", io::format_world(room));
  const sim::World back = io::read_world(dir / "room.yaml");
  EXPECT_EQ(back.segments.size(), room.segments.size());
  ASSERT_EQ(back.circles.size(), room.circles.size());
  EXPECT_NEAR(back.cast_horizontal({0, 0}, {0, 1}), room.cast_horizontal({0, 0}, {0, 1}), 1e-12);

  io::write_file_atomic(dir / "box.yaml", "boxes: [[0, 0, 4, 3]]\ncircles: [[2, 1.5, 0.1]]\n");
  EXPECT_EQ(io::read_world(dir / "box.yaml").segments.size(), 4u);

  const std::pair<const char*, const char*> bad[] = {
      {"typo.yaml", "segmens: [[0, 0, 1, 1]]\n"}, {"short.yaml", "segments: [[0, 0, 1]]\n"},
      {"text.yaml", "circles: [[0, 0, big]]\n"},  {"syntax.yaml", "segments: [[0, 0\n"},
      {"empty.yaml", "name: nothing\n"},
  };
  for (const auto& [name, text] : bad) {
    io::write_file_atomic(dir / name, text);
    try {
      io::read_world(dir / name);
      ADD_FAILURE() << name << " accepted";
    } catch (const io::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

TEST(ImuCsv, RoundTripAndErrors) {
  test::TempDir dir;
  io::write_imu_csv(dir / "imu.csv", {{0.0, 0.1}, {0.01, -0.25}});
  const auto imu = io::read_imu_csv(dir / "imu.csv");
  ASSERT_EQ(imu.size(), 2u);
  EXPECT_DOUBLE_EQ(imu[1].yaw_rate, -0.25);
  io::write_file_atomic(dir / "bad.csv", "time,yaw_rate\n0.0,0.1\n0.0,0.2\n");
  EXPECT_THROW(io::read_imu_csv(dir / "bad.csv"), io::InputError);
}

TEST(Relations, ParsesBenchmarkFormat) {
  test::TempDir dir;
  io::write_file_atomic(dir / "r.relations",
                        "# t1 t2 x y z roll pitch yaw\n1.5 2.5 0.5 -0.1 0 0 0 0.2\n");
  const auto r = io::read_relations(dir / "r.relations");
  ASSERT_EQ(r.size(), 1u);
  EXPECT_DOUBLE_EQ(r[0].t2, 2.5);
  EXPECT_DOUBLE_EQ(r[0].motion.theta(), 0.2);
  io::write_file_atomic(dir / "bad.relations", "1 2 3\n");
  EXPECT_THROW(io::read_relations(dir / "bad.relations"), io::InputError);
}

TEST(ReadTrajectory, FromCarmenPosesSkippingStuckTimestamps) {
  A1SLAM_REQUIRE_SHARED(path, "carmen/intel-corrected.log.gz");
  const Trajectory t = io::read_trajectory(path);
  EXPECT_EQ(t.size(), 906u);  // 910 scans, 4 with timestamps that do not advance
}

}  // namespace
}  // namespace a1slam
