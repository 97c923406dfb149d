// ROS1 bags: the simulator's bag reads back as the run it came from, and a corrupt bag is a
// clear error, never a crash inside rosbag_storage.
#include <gtest/gtest.h>

#include <cstring>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/bag.hpp"
#include "a1slam/io/bag_structure.hpp"
#include "a1slam/sim/simulator.hpp"
#include "test_helpers.hpp"

namespace a1slam {
namespace {

sim::SimulatedRun short_run() {
  sim::SimulationSettings s = sim::preset("a1_2");
  s.path.duration = 2.0;
  return sim::simulate(s);
}

// Every scan and gyro sample of the bag, or the reader's error.
std::size_t read_all(const std::filesystem::path& path) {
  io::BagReader reader(path, {});
  std::size_t messages = 0;
  while (reader.next()) ++messages;
  return messages;
}

TEST(Bag, TheSimulatorsBagReadsBackAsItsRun) {
  if (!io::bag_support()) GTEST_SKIP() << "built without ROS1 (A1SLAM_WITH_ROS)";
  test::TempDir dir;
  const sim::SimulatedRun run = short_run();
  io::write_simulation_bag(dir / "run.bag", run);
  EXPECT_NO_THROW(io::check_bag_structure(dir / "run.bag"));
  io::BagReader reader(dir / "run.bag", {});
  EXPECT_EQ(reader.scan_count(), run.scans.size());
  std::size_t scans = 0, gyro = 0;
  while (auto record = reader.next()) {
    if (const auto* s = std::get_if<io::BagScan>(&*record)) {
      ASSERT_LT(scans, run.scans.size());
      const Scan& expected = run.scans[scans++];
      EXPECT_NEAR(s->scan.timestamp, expected.timestamp, 1e-6);
      ASSERT_EQ(s->scan.size(), expected.size());
      for (std::size_t i = 0; i < expected.size(); ++i) {
        if (expected.ranges[i] > 0.0) {  // no return: 0 in the run, NaN in the bag
          EXPECT_FLOAT_EQ(s->scan.ranges[i], expected.ranges[i]);
        }
      }
      EXPECT_TRUE(s->odometry.has_value() || scans == 1);
    } else {
      ++gyro;
    }
  }
  EXPECT_EQ(scans, run.scans.size());
  EXPECT_EQ(gyro, run.imu.size());
}

// Where each top-level record's header (its lengths and fields) lies, walked independently of
// the reader: [start, data) of every record.
std::vector<std::pair<std::size_t, std::size_t>> record_headers(const std::string& bag) {
  const auto u32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    std::memcpy(&v, bag.data() + at, 4);
    return static_cast<std::size_t>(v);
  };
  std::vector<std::pair<std::size_t, std::size_t>> headers;
  for (std::size_t at = 13; at + 8 <= bag.size();) {
    const std::size_t data = at + 4 + u32(at) + 4;
    headers.emplace_back(at, data);
    at = data + u32(data - 4);
  }
  return headers;
}

// Every byte of every record header set to 0xff: the reader opens and reads the bag or throws
// InputError naming it, and never crashes; where the byte is the top byte of a length, it is
// always an error. Before the structure check, a chunk header's length crashed rosbag_storage.
TEST(Bag, ACorruptRecordHeaderIsAnErrorNotACrash) {
  if (!io::bag_support()) GTEST_SKIP() << "built without ROS1 (A1SLAM_WITH_ROS)";
  test::TempDir dir;
  io::write_simulation_bag(dir / "run.bag", short_run());
  const std::string bag = io::read_file(dir / "run.bag");
  const auto headers = record_headers(bag);
  ASSERT_GE(headers.size(), 6u);  // bag header, chunk, index data, connections, chunk info
  std::size_t lengths = 0;
  for (const auto& [start, data] : headers) {
    for (std::size_t at = start; at < data; ++at) {
      std::string corrupt = bag;
      corrupt[at] = '\xff';
      io::write_file_atomic(dir / "corrupt.bag", corrupt);
      const bool top_of_length = at == start + 3 || at == data - 1;
      try {
        read_all(dir / "corrupt.bag");
        EXPECT_FALSE(top_of_length) << "a length of 0xff...... at byte " << at << " was read";
      } catch (const io::InputError& e) {
        lengths += top_of_length ? 1 : 0;
        EXPECT_NE(std::string(e.what()).find("corrupt.bag"), std::string::npos) << e.what();
      }
    }
  }
  EXPECT_EQ(lengths, 2 * headers.size());
}

TEST(BagStructure, TruncatedUnindexedAndForeignFilesAreNamedErrors) {
  test::TempDir dir;
  const std::pair<std::string, std::string> cases[] = {
      {"not a bag at all", "not a ROS1 bag"},
      {std::string("#ROSBAG V2.0\n\x45\x00", 15), "a length runs past the end"},
      {std::string("#ROSBAG V2.0\n\x45\x00\x00\x00", 17), "a record header of 69 bytes"},
      {std::string("#ROSBAG V2.0\n\xff\xff\xff\x7f", 17), "a record header of 2147483647 bytes"},
  };
  for (const auto& [bytes, expected] : cases) {
    try {
      io::check_bag_structure(bytes, "x.bag");
      FAIL() << "accepted: " << expected;
    } catch (const io::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  }
  if (!io::bag_support()) return;
  io::write_simulation_bag(dir / "run.bag", short_run());
  const std::string bag = io::read_file(dir / "run.bag");
  EXPECT_THROW(io::check_bag_structure(bag.substr(0, bag.size() - 100), "cut.bag"), io::InputError);
}

}  // namespace
}  // namespace a1slam
