// ROS 2 bags: the files written by rosbag2, libmcap and the MCAP conformance generator read as
// MANIFEST.json (written independently) says; the simulator's bags read back as their run, in
// both storages; corrupt, truncated and foreign input is an error naming the file, never a
// crash.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/cdr.hpp"
#include "a1slam/io/log_reader.hpp"
#include "a1slam/io/ros2_bag.hpp"
#include "a1slam/io/ros2_messages.hpp"
#include "a1slam/io/ros2_storage.hpp"
#include "a1slam/io/sim_files.hpp"
#include "a1slam/sim/simulator.hpp"
#include "cli_process.hpp"
#include "test_helpers.hpp"

namespace a1slam {
namespace {

sim::SimulatedRun short_run() {
  sim::SimulationSettings s = sim::preset("a1_2");
  s.path.duration = 3.0;
  return sim::simulate(s);
}

// Every message of a storage file: count per topic name, and the log times' range.
struct ReadBack {
  std::map<std::string, std::uint64_t> counts;
  std::uint64_t messages = 0;
  std::int64_t first = 0, last = 0;
};

ReadBack read_every_message(const std::filesystem::path& file) {
  const auto storage = io::open_ros2_storage(file);
  ReadBack out;
  io::StoredMessage m;
  while (storage->next(&m)) {
    ++out.counts[storage->summary().topics.at(m.topic).name];
    out.first = out.messages == 0 ? m.log_time : std::min(out.first, m.log_time);
    out.last = std::max(out.last, m.log_time);
    ++out.messages;
  }
  return out;
}

std::vector<std::int64_t> range_of(const nlohmann::json& j) {
  return {j.at(0).get<std::int64_t>(), j.at(1).get<std::int64_t>()};
}

TEST(Ros2Bag, EveryReferenceFileReadsAsItsManifestSays) {
  A1SLAM_REQUIRE_SHARED(manifest_path, "ros2/MANIFEST.json");
  const auto manifest = nlohmann::json::parse(io::read_file(manifest_path));
  const std::filesystem::path root = manifest_path.parent_path();
  std::size_t storage_files = 0, metadata_files = 0;
  for (const auto& [relative, entry] : manifest.items()) {
    SCOPED_TRACE(relative);
    const std::filesystem::path path = root / relative;
    if (entry.contains("mcap") || entry.contains("db3")) {
      ++storage_files;
      const bool is_mcap = entry.contains("mcap");
      const auto& expected = is_mcap ? entry["mcap"] : entry["db3"];
      const auto storage = io::open_ros2_storage(path);
      const io::Ros2StorageSummary& s = storage->summary();
      const auto& topics = is_mcap ? expected["channels"] : expected["topics"];
      ASSERT_EQ(s.topics.size(), topics.size());
      for (std::size_t i = 0; i < topics.size(); ++i) {
        const auto& t = topics[i];
        const auto found = std::find_if(s.topics.begin(), s.topics.end(), [&](const auto& x) {
          return x.name == t.at(is_mcap ? "topic" : "name").get<std::string>();
        });
        ASSERT_NE(found, s.topics.end()) << t.dump();
        EXPECT_EQ(found->type, t.at(is_mcap ? "schema" : "type").get<std::string>());
        EXPECT_EQ(found->serialization_format,
                  t.at(is_mcap ? "message_encoding" : "serialization_format").get<std::string>());
        EXPECT_EQ(found->message_count, t.at("messages").get<std::uint64_t>());
      }
      const auto total = expected.at("messages").get<std::uint64_t>();
      EXPECT_EQ(s.messages, total);
      ReadBack read = read_every_message(path);
      EXPECT_EQ(read.messages, total);
      for (const auto& topic : s.topics)
        EXPECT_EQ(read.counts[topic.name], topic.message_count) << topic.name;
      const char* range_key = is_mcap ? "log_time_range" : "timestamp_range";
      if (total > 0 && expected.contains(range_key)) {
        const auto range = range_of(expected[range_key]);
        EXPECT_EQ(s.start_ns, range[0]);
        EXPECT_EQ(s.end_ns, range[1]);
        EXPECT_EQ(read.first, range[0]);
        EXPECT_EQ(read.last, range[1]);
      }
    } else if (entry.contains("metadata_yaml")) {
      ++metadata_files;
      const auto& expected = entry["metadata_yaml"];
      const io::Ros2BagContents bag = io::inspect_ros2_bag(path.parent_path());
      EXPECT_EQ(bag.metadata_version, expected.at("version").get<int>());
      EXPECT_EQ(bag.storage, expected.at("storage_identifier").get<std::string>());
      EXPECT_EQ(bag.messages, expected.at("message_count").get<std::uint64_t>());
      EXPECT_EQ(bag.files.size(), expected.at("relative_file_paths").size());
    }
  }
  EXPECT_EQ(storage_files, 36u);
  EXPECT_EQ(metadata_files, 13u);
}

// Where metadata.yaml and the storage file disagree (a serialization format rosbag2's own test
// made wrong on purpose), the bag still lists, with a warning naming the topic.
TEST(Ros2Bag, ADisagreeingMetadataFileIsAWarning) {
  A1SLAM_REQUIRE_SHARED(bag, "ros2/rosbag2/sqlite3/wrong_rmw_test");
  const io::Ros2BagContents contents = io::inspect_ros2_bag(bag);
  ASSERT_EQ(contents.warnings.size(), 2u);
  EXPECT_NE(contents.warnings[0].find("'wrong_format', the files say 'cdr'"), std::string::npos)
      << contents.warnings[0];
}

// The Nav2 TurtleBot bag: 2639 odometry messages decode to a path no faster than the robot
// drives, and the one /tf_static message to the robot's fixed frames.
TEST(Ros2Bag, TheTurtlebotOdometryDecodesToAContinuousPath) {
  A1SLAM_REQUIRE_SHARED(path, "ros2/evo/nav2_turtlebot.mcap");
  const auto storage = io::open_ros2_storage(path);
  std::vector<io::Ros2Odometry> odometry;
  std::size_t transforms = 0;
  io::StoredMessage m;
  while (storage->next(&m)) {
    const std::string& topic = storage->summary().topics[m.topic].name;
    if (topic == "/odom") odometry.push_back(io::decode_odometry(m.data, topic));
    if (topic == "/tf_static") transforms += io::decode_tf(m.data, topic).size();
    if (topic == "/tf") {
      EXPECT_FALSE(io::decode_tf(m.data, topic).empty());
    }
  }
  ASSERT_EQ(odometry.size(), 2639u);
  EXPECT_GT(transforms, 0u);
  double length = 0.0;
  for (std::size_t i = 1; i < odometry.size(); ++i) {
    EXPECT_EQ(odometry[i].frame, "odom");
    EXPECT_EQ(odometry[i].child_frame, "base_link");
    EXPECT_GE(odometry[i].time, odometry[i - 1].time);
    const double step =
        (odometry[i].pose.translation() - odometry[i - 1].pose.translation()).norm();
    // A TurtleBot drives at most 0.26 m/s; the recording has gaps of up to 2 s.
    EXPECT_LT(step, 0.02 + 0.5 * (odometry[i].time - odometry[i - 1].time)) << "at " << i;
    length += step;
  }
  EXPECT_NEAR(odometry.front().time, 928.0, 30.0);  // simulation time
  EXPECT_GT(length, 1.0);
  // As eval reads it (`--odom-topic /odom`): the same poses, one per message.
  const Trajectory trajectory = io::read_trajectory(path, 10.0, "/odom");
  ASSERT_EQ(trajectory.size(), odometry.size());
  EXPECT_EQ(trajectory.poses().back().pose.x(), odometry.back().pose.x());
  EXPECT_THROW(io::read_trajectory(path, 10.0, "/tf"), io::InputError);  // not Odometry
}

void expect_reads_back_as(const std::filesystem::path& bag, const sim::SimulatedRun& run) {
  io::Ros2BagReader reader(bag, {});
  EXPECT_EQ(reader.scan_count(), run.scans.size());
  EXPECT_EQ(reader.topics().imu, "/imu");
  EXPECT_EQ(reader.topics().odometry, "/odom");
  std::size_t scans = 0, gyro = 0;
  while (auto record = reader.next()) {
    if (const auto* s = std::get_if<io::BagScan>(&*record)) {
      ASSERT_LT(scans, run.scans.size());
      const Scan& expected = run.scans[scans++];
      EXPECT_NEAR(s->scan.timestamp, expected.timestamp, 1e-9);
      ASSERT_EQ(s->scan.size(), expected.size());
      for (std::size_t i = 0; i < expected.size(); ++i) {
        if (expected.ranges[i] > 0.0 && expected.ranges[i] < expected.metadata.range_max) {
          EXPECT_FLOAT_EQ(s->scan.ranges[i], expected.ranges[i]);
        }
      }
      if (s->odometry) {
        const SE2& truth = run.odometry[scans - 1].pose;
        EXPECT_NEAR(s->odometry->x(), truth.x(), 1e-9);
        EXPECT_NEAR(s->odometry->theta(), truth.theta(), 1e-9);
      }
    } else {
      const auto& imu = std::get<io::BagImu>(*record);
      EXPECT_NEAR(imu.yaw_rate, run.imu[gyro].yaw_rate, 1e-12);
      ++gyro;
    }
  }
  EXPECT_EQ(scans, run.scans.size());
  EXPECT_EQ(gyro, run.imu.size());
}

TEST(Ros2Bag, TheSimulatorsBagReadsBackAsItsRunInBothStorages) {
  test::TempDir dir;
  const sim::SimulatedRun run = short_run();
  for (const auto storage : {io::Ros2StorageKind::mcap, io::Ros2StorageKind::sqlite3}) {
    const std::filesystem::path bag = dir / "run_ros2";
    io::write_simulation_ros2_bag(bag, run, storage);
    SCOPED_TRACE(bag);
    const io::Ros2BagContents contents = io::inspect_ros2_bag(bag);
    EXPECT_TRUE(contents.warnings.empty()) << contents.warnings.front();
    EXPECT_EQ(contents.storage, storage == io::Ros2StorageKind::mcap ? "mcap" : "sqlite3");
    EXPECT_EQ(contents.messages, 3 * run.scans.size() + run.imu.size());
    expect_reads_back_as(bag, run);
    expect_reads_back_as(contents.files.front(), run);  // the storage file alone
    EXPECT_FALSE(std::filesystem::exists(dir / "run_ros2.tmp"));
  }
}

// Chunks compressed with lz4, and none, read as zstd ones do; messages written out of time
// order within a chunk come out in order.
TEST(Ros2Bag, McapChunksOfEveryCompressionReadAlike) {
  test::TempDir dir;
  for (const auto compression :
       {io::McapCompression::none, io::McapCompression::zstd, io::McapCompression::lz4}) {
    const auto file = dir / "x.mcap";
    {
      auto writer = io::create_mcap(file, compression);
      const std::size_t topic = writer->add_topic("/imu", io::ros2_types::kImu, "");
      for (const int k : {3, 1, 2, 0})
        writer->write(topic, 1000 + k, io::encode_imu(k, 0.5 * k, "imu"));
      writer->finish();
    }
    const auto storage = io::open_mcap(file);
    EXPECT_EQ(storage->summary().messages, 4u);
    io::StoredMessage m;
    for (int k = 0; k < 4; ++k) {
      ASSERT_TRUE(storage->next(&m));
      EXPECT_EQ(m.log_time, 1000 + k);
      EXPECT_EQ(io::decode_imu(m.data, "x").yaw_rate, 0.5 * k);
    }
    EXPECT_FALSE(storage->next(&m));
  }
}

std::string error_reading(const std::filesystem::path& file) {
  try {
    const auto storage = io::open_ros2_storage(file);
    io::StoredMessage m;
    while (storage->next(&m)) {
    }
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "";
}

// Cut anywhere, an MCAP file is an error naming it (or, cut right after a whole record, reads
// what is there); one flipped byte in a chunk fails its CRC.
TEST(Ros2Bag, TruncatedAndCorruptMcapFilesAreNamedErrors) {
  test::TempDir dir;
  io::write_simulation_ros2_bag(dir / "bag", short_run(), io::Ros2StorageKind::mcap);
  const std::string bytes = io::read_file(dir / "bag" / "bag_0.mcap");
  const auto cut = dir / "cut.mcap";
  std::size_t errors = 0, tried = 0;
  for (std::size_t size = 0; size < bytes.size(); size += 1 + bytes.size() / 300) {
    io::write_file_atomic(cut, bytes.substr(0, size));
    const std::string error = error_reading(cut);
    ++tried;
    if (!error.empty()) {
      ++errors;
      EXPECT_NE(error.find("cut.mcap"), std::string::npos) << error;
    } else {  // cut between two records: what is there reads, and the file is said to be cut
      EXPECT_NE(io::open_mcap(cut)->summary().description.find("cut short"), std::string::npos);
    }
  }
  EXPECT_GE(errors, tried * 9 / 10);
  // A byte in the middle of the (zstd) chunk: the decompression or the CRC catches it.
  std::string corrupt = bytes;
  corrupt[bytes.size() / 3] = static_cast<char>(corrupt[bytes.size() / 3] ^ 0x10);
  io::write_file_atomic(dir / "corrupt.mcap", corrupt);
  const std::string error = error_reading(dir / "corrupt.mcap");
  EXPECT_TRUE(error.find("CRC") != std::string::npos || error.find("zstd") != std::string::npos)
      << error;
}

TEST(Ros2Bag, FoldersAndFilesThatAreNotBagsAreNamedErrors) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "empty");
  const std::pair<std::filesystem::path, std::string> cases[] = {
      {dir / "empty", "no metadata.yaml"},
      {dir / "none.mcap", "no such file"},
  };
  for (const auto& [path, expected] : cases) {
    try {
      io::inspect_ros2_bag(path);
      ADD_FAILURE() << "accepted " << path;
    } catch (const io::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  }
  io::write_file_atomic(dir / "text.mcap", "not an mcap file at all");
  EXPECT_NE(error_reading(dir / "text.mcap").find("not an MCAP file"), std::string::npos);
  io::write_file_atomic(dir / "text.db3", "not a database either, but long enough to be read");
  EXPECT_NE(error_reading(dir / "text.db3").find("text.db3"), std::string::npos);
  io::write_file_atomic(dir / "folder" / "metadata.yaml",
                        "rosbag2_bagfile_information:\n  version: 5\n  relative_file_paths:\n"
                        "    - gone_0.mcap\n");
  EXPECT_THROW(io::inspect_ros2_bag(dir / "folder"), io::InputError);
  // A bag whose only topics are of other types: the run says what is missing.
  io::write_simulation_ros2_bag(dir / "bag", short_run(), io::Ros2StorageKind::mcap);
  try {
    io::Ros2BagReader reader(dir / "bag", {"/imu", "", ""});
    ADD_FAILURE() << "read /imu as scans";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("has type sensor_msgs/msg/Imu"), std::string::npos)
        << e.what();
  }
}

// CDR as ROS 2 writes it: alignment from the end of the encapsulation header, either byte
// order, trailing padding allowed, a short message an error at its offset.
TEST(Cdr, FieldsAlignAndBothByteOrdersRead) {
  io::CdrWriter w;
  w.string("odom");  // 4 + 5 bytes: the double after it is aligned to 16
  w.f64(2.5);
  std::string bytes = w.bytes() + std::string(3, '\0');  // a writer's padding
  io::CdrReader little(bytes, "m");
  EXPECT_EQ(little.string(), "odom");
  EXPECT_EQ(little.f64(), 2.5);
  const std::string big(
      "\x00\x00\x00\x00"                   // CDR, big-endian
      "\x00\x00\x00\x02\x00\x00\x00\x00"   // 2, then padding to the double
      "\x40\x04\x00\x00\x00\x00\x00\x00",  // 2.5
      20);
  io::CdrReader b(big, "m");
  EXPECT_EQ(b.u32(), 2u);
  EXPECT_EQ(b.f64(), 2.5);
  const std::string cut = bytes.substr(0, 14);  // the reader views its bytes: they must live on
  io::CdrReader shorter(cut, "short message");
  shorter.string();
  EXPECT_THROW(shorter.f64(), io::InputError);
  const std::string huge_count("\x00\x01\x00\x00\xff\xff\xff\x7f", 8);
  io::CdrReader huge(huge_count, "m");
  EXPECT_THROW(huge.sequence_size(4), io::InputError);
  EXPECT_THROW(io::CdrReader(std::string("\x00\x03\x00\x00", 4), "m"), io::InputError);
}

TEST(Cdr, StampsRoundOnceFromNanoseconds) {
  EXPECT_EQ(io::seconds_of_stamp(12, 345678000), 12.345678);
  EXPECT_EQ(io::nanoseconds_of(12.345678), 12345678000);
  EXPECT_EQ(io::canonical_ros2_type("test_msgs/BasicTypes"), "test_msgs/msg/BasicTypes");
  EXPECT_EQ(io::canonical_ros2_type("nav_msgs/msg/Odometry"), "nav_msgs/msg/Odometry");
}

}  // namespace
}  // namespace a1slam

namespace a1slam {
namespace {

// The simulator's CARMEN log and its ROS 2 bag are the same input to the bit: every scan's
// time, geometry and ranges (so a run on either writes the same trajectory; the CLI test
// checks that).
TEST(Ros2Bag, ARunsLogAndItsBagReadAsTheSameScans) {
  test::TempDir dir;
  const auto simulated = test::cli(fmt::format("simulate -o {} --duration 3 --ros2-bag {}",
                                               dir.path().string(), (dir / "bag").string()));
  ASSERT_EQ(simulated.code, 0) << simulated.output;
  io::LogReader log(dir / "scans.log", {});
  io::LogReader bag(dir / "bag", {});
  std::size_t scans = 0;
  while (auto a = log.next_scan()) {
    const auto b = bag.next_scan();
    ASSERT_TRUE(b.has_value());
    SCOPED_TRACE(a->where);
    EXPECT_EQ(a->scan.timestamp, b->scan.timestamp);
    const ScanMetadata &ma = a->scan.metadata, &mb = b->scan.metadata;
    EXPECT_EQ(ma.angle_min, mb.angle_min);
    EXPECT_EQ(ma.angle_increment, mb.angle_increment);
    // range_min: CARMEN logs have none (the simulator gives no return below it).
    EXPECT_EQ(ma.range_max, mb.range_max);
    EXPECT_EQ(ma.scan_time, mb.scan_time);
    EXPECT_EQ(ma.time_increment, mb.time_increment);
    ASSERT_EQ(a->scan.size(), b->scan.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < a->scan.size(); ++i) {
      // Beams without a return are written as the driver does (+inf, NaN for a dropout).
      const bool valid = a->scan.beam_valid(i);
      if (valid != b->scan.beam_valid(i) || (valid && a->scan.ranges[i] != b->scan.ranges[i]))
        ++differ;
    }
    EXPECT_EQ(differ, 0u);
    ++scans;
  }
  EXPECT_FALSE(bag.next_scan().has_value());
  EXPECT_EQ(scans, 30u);
}

}  // namespace
}  // namespace a1slam

namespace a1slam {
namespace {

// The target of the ROS 2 reader: `a1slam run` on a simulated run's bag, in either storage,
// writes the trajectory and map its CARMEN log gives, byte for byte.
TEST(Ros2Bag, ARunOnTheBagWritesWhatItsLogGivesInBothStorages) {
  test::TempDir dir;
  const std::string d = dir.path().string();
  for (const std::string storage : {"mcap", "sqlite3"}) {
    const auto simulated = test::cli(fmt::format(
        "simulate -o {0} --duration 8 --ros2-bag {0}/bag_{1} --storage {1}", d, storage));
    ASSERT_EQ(simulated.code, 0) << simulated.output;
  }
  const auto from_log = test::cli(fmt::format("run {0}/scans.log -o {0}/log", d));
  ASSERT_EQ(from_log.code, 0) << from_log.output;
  for (const std::string storage : {"mcap", "sqlite3"}) {
    SCOPED_TRACE(storage);
    const auto from_bag = test::cli(fmt::format("run {0}/bag_{1} -o {0}/{1}", d, storage));
    ASSERT_EQ(from_bag.code, 0) << from_bag.output;
    EXPECT_NE(io::read_file(dir / storage / "stats.json")
                  .find("ROS 2 bag: scans on /slamware_ros_sdk_server_node/scan, gyro on /imu"),
              std::string::npos);
    for (const char* output : {"trajectory.tum", "online.tum", "map.pgm"})
      EXPECT_EQ(io::read_file(dir / storage / output), io::read_file(dir / "log" / output))
          << output;
    // The bag's odometry evaluates as the simulator's odometry file does.
    const auto of_bag = test::cli(
        fmt::format("eval ape {0}/ground_truth.tum {0}/bag_{1} --odom-topic /odom", d, storage));
    EXPECT_EQ(of_bag.output,
              test::cli(fmt::format("eval ape {0}/ground_truth.tum {0}/odometry.tum", d)).output);
  }
}

}  // namespace
}  // namespace a1slam

namespace a1slam {
namespace {

// `a1slam info` on every reference bag: exit 0, each topic listed with its message count.
TEST(Ros2Bag, InfoListsEveryReferenceBagsTopics) {
  A1SLAM_REQUIRE_SHARED(manifest_path, "ros2/MANIFEST.json");
  const auto manifest = nlohmann::json::parse(io::read_file(manifest_path));
  for (const auto& [relative, entry] : manifest.items()) {
    if (!entry.contains("mcap") && !entry.contains("db3")) continue;
    SCOPED_TRACE(relative);
    const auto info = test::cli("info " + (manifest_path.parent_path() / relative).string());
    ASSERT_EQ(info.code, 0) << info.output;
    const auto& topics =
        entry.contains("mcap") ? entry["mcap"]["channels"] : entry["db3"]["topics"];
    for (const auto& t : topics) {
      const std::string name = t.contains("topic") ? t["topic"] : t["name"];
      const std::size_t at = info.output.find(fmt::format("  {} ", name));
      ASSERT_NE(at, std::string::npos) << info.output;
      const std::string line = info.output.substr(at, info.output.find('\n', at) - at);
      EXPECT_NE(line.find(fmt::format(" {}  ", t["messages"].get<std::uint64_t>())),
                std::string::npos)
          << line;
    }
  }
}

// A WAL-mode database (rosbag2 writes them) read where it lies leaves nothing beside it: no
// -shm or -wal file appears, so a bag in a read-only folder reads too.
TEST(Ros2Bag, AWalDatabaseIsReadWithoutWritingBesideIt) {
  A1SLAM_REQUIRE_SHARED(original, "ros2/rosbag2/sqlite3/talker/talker.db3");
  test::TempDir dir;
  std::filesystem::copy_file(original, dir / "talker.db3");
  EXPECT_EQ(read_every_message(dir / "talker.db3").messages, 20u);
  EXPECT_FALSE(std::filesystem::exists(dir / "talker.db3-shm"));
  EXPECT_FALSE(std::filesystem::exists(dir / "talker.db3-wal"));
}

// A flipped byte in an uncompressed chunk fails its CRC; a compression a1slam does not know is
// named.
TEST(Ros2Bag, ABadChunkCrcAndAnUnknownCompressionAreNamed) {
  test::TempDir dir;
  const auto file = dir / "x.mcap";
  for (const auto compression : {io::McapCompression::none, io::McapCompression::zstd}) {
    auto writer = io::create_mcap(file, compression);
    const std::size_t topic = writer->add_topic("/imu", io::ros2_types::kImu, "");
    for (int k = 0; k < 20; ++k) writer->write(topic, k, io::encode_imu(k, 0.25 * k, "imu"));
    writer->finish();
    std::string bytes = io::read_file(file);
    if (compression == io::McapCompression::none) {
      const std::size_t at = bytes.find(io::encode_imu(7, 0.25 * 7, "imu"));
      ASSERT_NE(at, std::string::npos);
      bytes[at + 30] = static_cast<char>(bytes[at + 30] ^ 1);
      io::write_file_atomic(dir / "crc.mcap", bytes);
      EXPECT_NE(error_reading(dir / "crc.mcap").find("chunk CRC"), std::string::npos)
          << error_reading(dir / "crc.mcap");
    } else {
      const std::size_t at = bytes.find("zstd");
      ASSERT_NE(at, std::string::npos);
      bytes.replace(at, 4, "zstX");
      io::write_file_atomic(dir / "codec.mcap", bytes);
      EXPECT_NE(error_reading(dir / "codec.mcap").find("unknown compression 'zstX'"),
                std::string::npos)
          << error_reading(dir / "codec.mcap");
    }
  }
}

}  // namespace
}  // namespace a1slam
