#include <fmt/format.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <fstream>
#include <numbers>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/carmen.hpp"
#include "a1slam/io/log_reader.hpp"
#include "test_helpers.hpp"

namespace a1slam {
namespace {

struct Summary {
  std::size_t scans = 0;
  std::size_t beams = 0;
  double first = 0.0, last = 0.0;
  std::size_t odometry = 0;
};

Summary summarize(const std::filesystem::path& path, io::CarmenOptions options = {}) {
  io::CarmenReader reader(path, std::move(options));
  Summary s;
  while (auto m = reader.next()) {
    if (const auto* laser = std::get_if<io::CarmenLaser>(&*m)) {
      if (s.scans++ == 0) s.first = laser->scan.timestamp;
      s.last = laser->scan.timestamp;
      s.beams = laser->scan.size();
    } else {
      ++s.odometry;
    }
  }
  return s;
}

std::filesystem::path write(const test::TempDir& dir, const std::string& name,
                            const std::string& text) {
  io::write_file_atomic(dir / name, text);
  return dir / name;
}

std::string flaser(int beams, double range, double t) {
  std::string line = fmt::format("FLASER {}", beams);
  for (int i = 0; i < beams; ++i) fmt::format_to(std::back_inserter(line), " {}", range);
  fmt::format_to(std::back_inserter(line), " 1 2 0.5 1 2 0.5 {} host {}\n", t, t);
  return line;
}

struct SharedLog {
  const char* file;
  std::size_t scans, beams;
  double first, last;
};

TEST(CarmenShared, CountsAndTimestampsOfRealLogs) {
  const SharedLog logs[] = {
      {"carmen/intel-corrected.log.gz", 910, 180, 32.9068, 2683.77},
      {"carmen/aces-corrected.log.gz", 440, 180, 21.0199, 1339.08},
      {"carmen/freiburg-079-corrected.log.gz", 4791, 360, 0.227623, 1061.5},
      {"carmen/acapulco-corrected.log.gz", 861, 181, 18.9984, 1382.92},
      {"carmen/intel-rawodom.log.gz", 910, 180, 32.9068, 2683.77},
  };
  for (const auto& log : logs) {
    A1SLAM_REQUIRE_SHARED(path, log.file);
    const Summary s = summarize(path);
    EXPECT_EQ(s.scans, log.scans) << log.file;
    EXPECT_EQ(s.beams, log.beams) << log.file;
    EXPECT_NEAR(s.first, log.first, 1e-6) << log.file;
    EXPECT_NEAR(s.last, log.last, 1e-6) << log.file;
  }
}

TEST(CarmenShared, IntelOdometryAndBeamGeometry) {
  A1SLAM_REQUIRE_SHARED(path, "carmen/intel-corrected.log.gz");
  io::CarmenReader reader(path);
  std::optional<io::CarmenLaser> first;
  while (auto m = reader.next()) {
    if (auto* laser = std::get_if<io::CarmenLaser>(&*m)) {
      first = *laser;
      break;
    }
  }
  ASSERT_TRUE(first);
  EXPECT_EQ(first->type, "FLASER");
  EXPECT_NEAR(first->scan.angles.front(), -std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(first->scan.metadata.angle_increment, std::numbers::pi / 180, 1e-12);
  ASSERT_TRUE(first->odometry);
  EXPECT_NEAR(first->odometry->x(), 0.600266, 1e-9);
  EXPECT_GT(reader.counts().odometry, 0u);
  EXPECT_EQ(reader.counts().params, 2u);
}

TEST(Carmen, PlainFileWithAllMessageKinds) {
  test::TempDir dir;
  std::string text = "# header\nPARAM laser_sweep_time 0.1 host 0\n";
  text += "ODOM 1 2 0.5 0.3 0.1 0 1.0 host 1.0\n";
  text += flaser(180, 2.0, 1.5);
  text += "RAWLASER1 0 -3.14159 6.28318 0.0174533 30 0.01 0 4 1 2 3 nan 0 2.5 host 2.5\n";
  text += "ROBOTLASER1 0 -1.5 3 1 30 0.01 0 3 1 2 3 3 7 8 9 0 0 0 1 1 1 0 0 0 0 0 3.0 h 3.0\n";
  text += "TRUEPOS 0 0 0 0 0 0 4 host 4\nSYNC x\n";
  const auto path = write(dir, "all.log", text);
  io::CarmenReader reader(path);
  std::vector<io::CarmenLaser> lasers;
  while (auto m = reader.next()) {
    if (auto* l = std::get_if<io::CarmenLaser>(&*m)) lasers.push_back(*l);
  }
  ASSERT_EQ(lasers.size(), 3u);
  EXPECT_EQ(reader.counts().odometry, 1u);
  EXPECT_EQ(reader.counts().skipped.at("TRUEPOS"), 1u);
  EXPECT_EQ(reader.counts().skipped.at("SYNC"), 1u);
  ASSERT_TRUE(reader.stated_sweep_time());
  EXPECT_NEAR(*reader.stated_sweep_time(), 0.1, 1e-12);
  EXPECT_NEAR(lasers[0].scan.relative_times.back(), 0.1 * 179 / 180, 1e-12);
  EXPECT_NEAR(lasers[1].scan.angles[1], -3.14159 + 0.0174533, 1e-9);
  EXPECT_FALSE(lasers[1].scan.beam_valid(3));  // nan is an invalid beam, not a bad line
  EXPECT_EQ(lasers[2].type, "ROBOTLASER1");
  EXPECT_EQ(lasers[2].scan.intensities.size(), 3u);
  EXPECT_NEAR(lasers[2].odometry->x(), 1.0, 1e-12);
  EXPECT_NEAR(lasers[2].scan.timestamp, 3.0, 1e-12);
}

// A 360° scanner's log that says nothing of its sweep is a rotating one (the pipeline infers
// the sweep); one that states a sweep time of 0 takes its beams at once, as it says.
TEST(Carmen, AStatedSweepTimeOfZeroIsNotInferred) {
  test::TempDir dir;
  const std::string turn =
      "RAWLASER1 0 -3.14159 6.28318 1.5708 30 0.01 0 4 1 2 3 4 0 2.5 host 2.5\n";
  for (const auto& [header, stated] :
       {std::pair<std::string, bool>{"", false}, {"PARAM laser_sweep_time 0 host 0\n", true}}) {
    io::CarmenReader reader(write(dir, "turn.log", header + turn));
    std::optional<io::CarmenLaser> laser;
    while (auto m = reader.next())
      if (auto* l = std::get_if<io::CarmenLaser>(&*m)) laser = *l;
    ASSERT_TRUE(laser) << header;
    EXPECT_EQ(laser->scan.sweep_duration(), 0.0);
    EXPECT_EQ(laser->scan.metadata.timing_stated, stated) << header;
    EXPECT_EQ(laser->scan.needs_sweep_time(), !stated) << header;
    EXPECT_EQ(reader.stated_sweep_time().has_value(), stated) << header;
  }
}

TEST(Carmen, GzipFileReadsLikePlain) {
  test::TempDir dir;
  const std::string text = flaser(181, 1.0, 1.0) + flaser(181, 1.0, 2.0);
  const auto path = dir / "x.log.gz";
  gzFile gz = gzopen(path.c_str(), "wb");
  gzwrite(gz, text.data(), static_cast<unsigned>(text.size()));
  gzclose(gz);
  const Summary s = summarize(path);
  EXPECT_EQ(s.scans, 2u);
  EXPECT_EQ(s.beams, 181u);
}

TEST(Carmen, MalformedLinesAreSkippedWithLocatedWarnings) {
  test::TempDir dir;
  std::string text = flaser(180, 2.0, 1.0);
  text += "FLASER 180 1 2 3\n";                       // wrong count
  text += "FLASER 2 1 x 0 0 0 0 0 0 1.5 host 1.5\n";  // non-numeric
  text += flaser(180, 2.0, 2.0);
  std::string last = flaser(180, 2.0, 3.0);
  text += last.substr(0, last.size() / 2);  // truncated last line, no newline
  const auto path = write(dir, "bad.log", text);
  std::vector<std::string> warnings;
  io::CarmenOptions options;
  options.on_warning = [&](const std::string& w) { warnings.push_back(w); };
  const Summary s = summarize(path, options);
  EXPECT_EQ(s.scans, 2u);
  ASSERT_EQ(warnings.size(), 3u);
  EXPECT_NE(warnings[0].find("bad.log:2:"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[1].find("bad.log:3: not a number: 'x'"), std::string::npos) << warnings[1];
  EXPECT_NE(warnings[2].find("bad.log:5:"), std::string::npos) << warnings[2];

  io::CarmenOptions strict;
  strict.strict = true;
  try {
    summarize(path, strict);
    FAIL() << "strict mode accepted a bad line";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.log:2:"), std::string::npos) << e.what();
  }
}

std::string robotlaser(const std::string& geometry, int beams, double t) {
  std::string line = "ROBOTLASER1 0 " + geometry + " 0.01 0 " + std::to_string(beams);
  for (int i = 0; i < beams; ++i) line += " 2.0";
  fmt::format_to(std::back_inserter(line), " 0 0 0 0 0 0 0 0 0 0 0 0 {} host {}\n", t, t);
  return line;
}

// Each of these was read silently before: the first scan lost, nonsense beam angles, a
// negative sweep.
TEST(Carmen, ImpossibleGeometryAndSweepTimesAreLocatedWarnings) {
  test::TempDir dir;
  std::string text = "\xEF\xBB\xBF" + robotlaser("-1.57 3.14 0.0175 20", 181, 1.0);  // BOM
  text += robotlaser("-1.57 3.14 0 20", 181, 2.0);        // no angular step
  text += robotlaser("-1.57 nan 0.0175 20", 181, 3.0);    // field of view
  text += robotlaser("-1.57 -3.14 0.0175 20", 181, 4.0);  // negative field of view
  text += robotlaser("1e9 3.14 0.0175 20", 181, 5.0);     // start angle
  text += robotlaser("-1.57 3.14 0.1 20", 181, 6.0);      // 181 beams over 18 rad
  text += "PARAM laser_sweep_time -0.1\n";
  text += "PARAM laser_sweep_time nan\n";
  text += robotlaser("-3.14 6.2657 0.0087 20", 720, 7.0);  // a full turn is fine
  std::vector<std::string> warnings;
  io::CarmenOptions options;
  options.on_warning = [&](const std::string& w) { warnings.push_back(w); };
  const Summary s = summarize(write(dir, "geometry.log", text), options);
  EXPECT_EQ(s.scans, 2u);
  EXPECT_EQ(s.first, 1.0);  // the line after the byte order mark
  EXPECT_EQ(s.last, 7.0);
  const std::vector<std::string> expected{
      "geometry.log:2: angular resolution 0",    "geometry.log:3: field of view nan",
      "geometry.log:4: field of view -3.14",     "geometry.log:5: start angle 1000000000",
      "geometry.log:6: angular resolution 0.1",  "geometry.log:7: laser_sweep_time must be",
      "geometry.log:8: laser_sweep_time must be"};
  ASSERT_EQ(warnings.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i)
    EXPECT_NE(warnings[i].find(expected[i]), std::string::npos) << warnings[i];
}

// The log's stamps, unless they cannot be times: then scan order at the rate, said so.
TEST(LogReader, UnusableTimestampsAreFoundAndReplacedByScanOrder) {
  test::TempDir dir;
  const auto times_read = [&](const std::vector<double>& stamps, io::LogOptions options,
                              std::string* note) {
    std::string text;
    for (const double t : stamps) text += flaser(180, 2.0, t);
    io::LogReader reader(write(dir, "t.log", text), options);
    *note = reader.timestamp_note();
    std::vector<double> times;
    while (auto scan = reader.next_scan()) times.push_back(scan->scan.timestamp);
    return times;
  };
  std::string note;
  // A good log with one stamp out of order keeps its stamps.
  std::vector<double> good{1.0, 1.2, 1.4, 1.3, 1.6, 1.8, 2.0, 2.2, 2.4, 2.6, 2.8, 3.0};
  EXPECT_EQ(times_read(good, {}, &note), good);
  EXPECT_EQ(note, "");
  // All zero, and printed with six digits of a Unix time: scan order.
  io::LogOptions at_4hz;
  at_4hz.rate = 4.0;
  const auto zero = times_read(std::vector<double>(12, 0.0), at_4hz, &note);
  EXPECT_NE(note.find("all 12 scans have the timestamp 0"), std::string::npos) << note;
  EXPECT_DOUBLE_EQ(zero[11], 11 * 0.25);
  std::vector<double> coarse;
  for (int i = 0; i < 12; ++i) coarse.push_back(i < 8 ? 1.01893e9 : 1.01894e9);
  const auto retimed = times_read(coarse, {}, &note);
  EXPECT_NE(note.find("10 of 12 scans (91 %) are not after the previous one"), std::string::npos)
      << note;
  EXPECT_NEAR(retimed[11] - retimed[0], 1.1, 1e-6);
  // Asked for, either way.
  io::LogOptions keep;
  keep.timestamps = io::TimestampMode::log;
  EXPECT_EQ(times_read(coarse, keep, &note), coarse);
  io::LogOptions order;
  order.timestamps = io::TimestampMode::scan_order;
  EXPECT_DOUBLE_EQ(times_read(good, order, &note)[3], 1.3);
  EXPECT_EQ(io::timestamp_mode_from_string("scan-order"), io::TimestampMode::scan_order);
  EXPECT_THROW(io::timestamp_mode_from_string("wall"), std::invalid_argument);
}

TEST(Carmen, BinaryMissingAndTruncatedCompressedFilesAreClearErrors) {
  test::TempDir dir;
  EXPECT_THROW(io::CarmenReader(dir / "missing.log"), io::InputError);
  EXPECT_THROW(io::CarmenReader(dir.path()), io::InputError);
  const char bytes[] = "FLASER\0\x01\x02\xff garbage";
  const std::string binary(bytes, sizeof(bytes) - 1);  // the NUL inside is the point
  const auto bin = write(dir, "binary.log", binary);
  EXPECT_THROW(summarize(bin), io::InputError);

  std::string text;
  for (int i = 0; i < 200; ++i) text += flaser(180, 2.0, i);
  const auto gz_path = dir / "cut.log.gz";
  gzFile gz = gzopen(gz_path.c_str(), "wb");
  gzwrite(gz, text.data(), static_cast<unsigned>(text.size()));
  gzclose(gz);
  const std::string compressed = io::read_file(gz_path);
  const auto cut = write(dir, "cut2.log.gz", compressed.substr(0, compressed.size() / 2));
  try {
    summarize(cut);
    FAIL() << "truncated gzip accepted";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cut2.log.gz"), std::string::npos) << e.what();
  }
}

TEST(Carmen, EmptyFileHasNoMessages) {
  test::TempDir dir;
  const auto path = write(dir, "empty.log", "");
  EXPECT_EQ(summarize(path).scans, 0u);
}

TEST(Carmen, WriterOutputReadsBack) {
  test::TempDir dir;
  ScanMetadata m;
  m.angle_min = -3.0;
  m.angle_increment = 0.01;
  m.range_max = 12.0;
  io::CarmenWriter writer(0.1);
  writer.add_odometry(0.95, SE2(0.1, 0.2, 0.3), 0.5, 0.1);
  writer.add_laser(Scan::uniform(1.0, m, {1.0, 2.0, 20.0}), SE2(1, 2, 0.1), SE2(0.1, 0.2, 0.3));
  const auto path = write(dir, "w.log", writer.text());
  io::CarmenReader reader(path);
  auto odom = reader.next();
  ASSERT_TRUE(odom && std::holds_alternative<io::CarmenOdometry>(*odom));
  auto laser = reader.next();
  ASSERT_TRUE(laser && std::holds_alternative<io::CarmenLaser>(*laser));
  const auto& l = std::get<io::CarmenLaser>(*laser);
  EXPECT_NEAR(l.scan.angles[2], -2.98, 1e-9);
  EXPECT_FALSE(l.scan.beam_valid(2));
  EXPECT_NEAR(l.scan.relative_times[1], 0.1 / 3, 1e-9);
  EXPECT_NEAR(l.pose->theta(), 0.1, 1e-9);
  EXPECT_FALSE(reader.next());
}

}  // namespace
}  // namespace a1slam
