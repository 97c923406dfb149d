#include "a1slam/io/carmen.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/text_fields.hpp"

namespace a1slam::io {

namespace {

constexpr std::size_t kMaxBeams = 100000;

// A bad line, reported with its location by the caller.
struct LineError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

SE2 read_pose(FieldCursor& f) {
  const double x = f.number(), y = f.number(), theta = f.number();
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(theta)) {
    throw LineError("non-finite pose");
  }
  return {x, y, theta};
}

std::vector<double> read_ranges(FieldCursor& f, std::size_t count) {
  std::vector<double> ranges(count);
  for (auto& r : ranges) r = f.number();
  return ranges;
}

// The IPC timestamp and host name that end every message; the logger timestamp after them
// is optional (some tools drop it).
double read_timestamp(FieldCursor& f) {
  const double t = f.number();
  if (!std::isfinite(t)) throw LineError("non-finite timestamp");
  f.word();  // host name
  if (!f.done()) f.number();
  if (!f.done()) throw LineError("unexpected fields after the timestamp");
  return t;
}

// The beam geometry a ROBOTLASER1 / RAWLASER line gives, checked before a scan is made of it:
// no real scanner has a zero step, sees more than a turn or starts beyond one.
void check_geometry(double start, double fov, double resolution, double max_range,
                    std::size_t beams) {
  constexpr double turn = 2.0 * std::numbers::pi, slack = 1.05;
  if (!std::isfinite(start) || std::abs(start) > turn)
    throw LineError(fmt::format("start angle {} rad is not within one turn", start));
  if (!std::isfinite(fov) || fov <= 0.0 || fov > turn * slack)
    throw LineError(fmt::format("field of view {} rad is not in (0, 2 pi]", fov));
  if (!std::isfinite(resolution) || resolution <= 0.0 ||
      resolution * static_cast<double>(beams - 1) > turn * slack)
    throw LineError(fmt::format(
        "angular resolution {} rad for {} beams is not in (0, 2 pi / beams]", resolution, beams));
  if (!std::isfinite(max_range) || max_range < 0.0)
    throw LineError(fmt::format("maximum range {} is not a distance", max_range));
}

ScanMetadata spread_beams(double start_angle, double resolution, double max_range,
                          std::optional<double> sweep_time, std::size_t beams) {
  ScanMetadata m;
  m.angle_min = start_angle;
  m.angle_increment = resolution;
  m.range_min = 0.0;
  m.range_max = max_range;
  m.scan_time = sweep_time.value_or(0.0);
  m.time_increment = beams > 1 ? m.scan_time / static_cast<double>(beams) : 0.0;
  m.timing_stated = sweep_time.has_value();
  return m;
}

}  // namespace

CarmenReader::CarmenReader(const std::filesystem::path& path, CarmenOptions options)
    : path_(path), options_(std::move(options)) {
  if (std::filesystem::is_directory(path_)) throw InputError(path_.string() + ": is a directory");
  file_ = gzopen(path_.c_str(), "rb");
  if (file_ == nullptr) throw InputError(path_.string() + ": cannot open");
  gzbuffer(file_, 1 << 16);
}

CarmenReader::~CarmenReader() {
  if (file_ != nullptr) gzclose(file_);
}

std::optional<double> CarmenReader::stated_sweep_time() const {
  return options_.sweep_time > 0.0 ? std::optional<double>(options_.sweep_time)
                                   : logged_sweep_time_;
}

bool CarmenReader::read_line(std::string* line) {
  line->clear();
  while (true) {
    const std::size_t newline = buffer_.find('\n', buffer_pos_);
    if (newline != std::string::npos) {
      line->append(buffer_, buffer_pos_, newline - buffer_pos_);
      buffer_pos_ = newline + 1;
      return true;
    }
    line->append(buffer_, buffer_pos_, std::string::npos);
    buffer_.resize(1 << 16);
    buffer_pos_ = 0;
    const int n = gzread(file_, buffer_.data(), static_cast<unsigned>(buffer_.size()));
    if (n < 0) {
      int code = Z_OK;
      const char* message = gzerror(file_, &code);
      throw InputError(fmt::format("{}:{}: broken compressed data: {}", path_.string(),
                                   counts_.lines + 1, message));
    }
    buffer_.resize(static_cast<std::size_t>(n));
    if (n == 0) {
      int code = Z_OK;
      gzerror(file_, &code);
      if (code == Z_BUF_ERROR) {
        throw InputError(
            fmt::format("{}:{}: compressed file is truncated", path_.string(), counts_.lines + 1));
      }
      return !line->empty();  // a last line without a newline still counts
    }
  }
}

void CarmenReader::malformed(const std::string& what) {
  const std::string message = fmt::format("{}:{}: {}", path_.string(), counts_.lines, what);
  if (options_.strict) throw InputError(message);
  ++counts_.malformed;
  if (options_.on_warning) options_.on_warning(message + " (line skipped)");
}

std::optional<CarmenMessage> CarmenReader::next() {
  std::string line;
  while (read_line(&line)) {
    ++counts_.lines;
    // A UTF-8 byte order mark (editors on Windows) would make the first message's type unknown.
    if (counts_.lines == 1 && line.starts_with("\xEF\xBB\xBF")) line.erase(0, 3);
    for (const char c : line) {
      if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\r') {
        throw InputError(fmt::format("{}:{}: not a text CARMEN log (binary data)", path_.string(),
                                     counts_.lines));
      }
    }
    try {
      if (auto message = parse(line)) return message;
    } catch (const std::invalid_argument& e) {
      malformed(e.what());
    }
  }
  return std::nullopt;
}

std::optional<CarmenMessage> CarmenReader::parse(const std::string& line) {
  FieldCursor f(line);
  if (f.empty()) return std::nullopt;
  const std::string type(f.word());
  if (type.front() == '#') {
    ++counts_.comments;
    return std::nullopt;
  }
  if (type == "PARAM") {
    ++counts_.params;
    if (!f.done() && f.word() == "laser_sweep_time" && !f.done()) {
      const double value = f.number();
      if (!std::isfinite(value) || value < 0.0 || value > 10.0)
        throw LineError("laser_sweep_time must be between 0 and 10 s");
      logged_sweep_time_ = value;
    }
    return std::nullopt;
  }
  if (type == "ODOM") {
    CarmenOdometry odom;
    odom.line = counts_.lines;
    odom.pose = read_pose(f);
    odom.tv = f.number();
    odom.rv = f.number();
    f.number();  // acceleration
    odom.timestamp = read_timestamp(f);
    ++counts_.odometry;
    return odom;
  }
  CarmenLaser laser;
  laser.type = type;
  laser.line = counts_.lines;
  if (type == "FLASER" || type == "RLASER") {
    const std::size_t beams = f.count(kMaxBeams);
    if (beams == 0) throw LineError("scan with no beams");
    auto ranges = read_ranges(f, beams);
    laser.pose = read_pose(f);
    laser.odometry = read_pose(f);
    const double timestamp = read_timestamp(f);
    // 180° field of view: 180 or 181 beams are 1° apart, 360 or 361 are 0.5° apart.
    const double resolution = std::numbers::pi / static_cast<double>(beams - beams % 2);
    const double start = type == "FLASER" ? -0.5 * std::numbers::pi : 0.5 * std::numbers::pi;
    laser.scan = Scan::uniform(
        timestamp, spread_beams(start, resolution, options_.max_range, stated_sweep_time(), beams),
        std::move(ranges));
  } else if (type == "ROBOTLASER1" || type.starts_with("RAWLASER")) {
    f.number();  // laser type
    const double start = f.number();
    const double fov = f.number();
    const double resolution = f.number();
    const double max_range = f.number();
    f.number();  // accuracy
    f.number();  // remission mode
    const std::size_t beams = f.count(kMaxBeams);
    if (beams == 0) throw LineError("scan with no beams");
    check_geometry(start, fov, resolution, max_range, beams);
    auto ranges = read_ranges(f, beams);
    const std::size_t remissions = f.count(kMaxBeams);
    std::vector<double> intensities(remissions);
    for (auto& v : intensities) v = f.number();
    if (type == "ROBOTLASER1") {
      laser.pose = read_pose(f);
      laser.odometry = read_pose(f);
      for (int i = 0; i < 5; ++i) f.number();  // tv, rv, safety distances, turn axis
    }
    const double timestamp = read_timestamp(f);
    laser.scan = Scan::uniform(
        timestamp, spread_beams(start, resolution, max_range, stated_sweep_time(), beams),
        std::move(ranges));
    if (remissions == beams) laser.scan.intensities = std::move(intensities);
  } else {
    ++counts_.skipped[type];
    return std::nullopt;
  }
  ++counts_.lasers;
  return laser;
}

CarmenWriter::CarmenWriter(double sweep_time) {
  text_ =
      "# CARMEN log written by a1slam\n"
      "# message formats defined: PARAM ODOM ROBOTLASER1\n";
  fmt::format_to(std::back_inserter(text_), "PARAM laser_sweep_time {:.6f} a1slam 0\n", sweep_time);
}

void CarmenWriter::add_laser(const Scan& scan, const SE2& laser_pose, const SE2& odometry_pose) {
  // Beam geometry and ranges in single precision, each written with the fewest digits that
  // read back as the same float: the log then holds what a LaserScan of the scan would.
  const ScanMetadata& m = scan.metadata;
  const auto single = [](double v) { return static_cast<float>(v); };
  const float fov = single(m.angle_increment) * static_cast<float>(scan.size());
  auto out = std::back_inserter(text_);
  fmt::format_to(out, "ROBOTLASER1 0 {} {} {} {} 0.01 0 {}", single(m.angle_min), fov,
                 single(m.angle_increment), single(m.range_max), scan.size());
  for (const double r : scan.ranges) fmt::format_to(out, " {}", single(r));
  fmt::format_to(out, " {}", scan.intensities.size());
  for (const double v : scan.intensities) fmt::format_to(out, " {:.4g}", v);
  for (const SE2& p : {laser_pose, odometry_pose}) {
    fmt::format_to(out, " {:.6f} {:.6f} {:.6f}", p.x(), p.y(), p.theta());
  }
  fmt::format_to(out, " 0 0 0 0 0 {:.6f} a1slam {:.6f}\n", scan.timestamp, scan.timestamp);
}

void CarmenWriter::add_odometry(double timestamp, const SE2& pose, double tv, double rv) {
  fmt::format_to(std::back_inserter(text_),
                 "ODOM {:.6f} {:.6f} {:.6f} {:.6f} {:.6f} 0 {:.6f} a1slam {:.6f}\n", pose.x(),
                 pose.y(), pose.theta(), tv, rv, timestamp, timestamp);
}

}  // namespace a1slam::io
