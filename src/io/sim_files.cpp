#include "a1slam/io/sim_files.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/carmen.hpp"
#include "a1slam/io/log_reader.hpp"
#include "a1slam/io/ros2_bag.hpp"
#include "a1slam/io/text_fields.hpp"
#include "a1slam/io/tum.hpp"
#include "a1slam/motion_model.hpp"

namespace a1slam::io {

namespace {

std::vector<double> numbers(const YAML::Node& node, std::size_t count, const std::string& where) {
  if (!node.IsSequence() || node.size() != count) {
    throw InputError(fmt::format("{}: expected a list of {} numbers", where, count));
  }
  std::vector<double> v;
  for (const auto& x : node) {
    try {
      v.push_back(x.as<double>());
    } catch (const YAML::Exception&) {
      throw InputError(where + ": not a number");
    }
    if (!std::isfinite(v.back())) throw InputError(where + ": not a finite number");
  }
  return v;
}

template <class F>
void for_each_entry(const YAML::Node& root, const char* key, const std::string& file, F f) {
  const YAML::Node list = root[key];
  if (!list) return;
  if (!list.IsSequence()) throw InputError(fmt::format("{}: '{}' must be a list", file, key));
  for (std::size_t i = 0; i < list.size(); ++i) f(list[i], fmt::format("{}: {}[{}]", file, key, i));
}

bool is_carmen(const std::filesystem::path& path) {
  const std::string name = path.filename().string();
  return name.ends_with(".log") || name.ends_with(".clf") || name.ends_with(".log.gz") ||
         name.ends_with(".clf.gz");
}

}  // namespace

namespace {

sim::World world_of(const YAML::Node& root, const std::filesystem::path& path) {
  const std::string file = path.string();
  if (!root.IsMap()) throw InputError(file + ": a world file is a YAML map");
  for (const auto& kv : root) {
    const auto key = kv.first.as<std::string>();
    if (key != "name" && key != "wall_height" && key != "segments" && key != "boxes" &&
        key != "circles") {
      throw InputError(file + ": unknown key '" + key +
                       "' (name, wall_height, segments, boxes, circles)");
    }
  }
  sim::World world;
  world.name = root["name"] ? root["name"].as<std::string>() : path.stem().string();
  if (root["wall_height"]) world.wall_height = root["wall_height"].as<double>();
  for_each_entry(root, "segments", file, [&](const YAML::Node& n, const std::string& where) {
    const auto v = numbers(n, 4, where);
    world.segments.push_back({{v[0], v[1]}, {v[2], v[3]}});
  });
  for_each_entry(root, "boxes", file, [&](const YAML::Node& n, const std::string& where) {
    const auto v = numbers(n, 4, where);
    world.add_box({std::min(v[0], v[2]), std::min(v[1], v[3])},
                  {std::max(v[0], v[2]), std::max(v[1], v[3])});
  });
  for_each_entry(root, "circles", file, [&](const YAML::Node& n, const std::string& where) {
    const auto v = numbers(n, 3, where);
    world.circles.push_back({{v[0], v[1]}, v[2]});
  });
  try {
    world.validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(file + ": " + e.what());
  }
  return world;
}

}  // namespace

sim::World read_world(const std::filesystem::path& path) {
  // yaml-cpp throws on a value of the wrong kind (a map for a name, text for a height):
  // every such error names the line.
  try {
    return world_of(YAML::Load(read_file(path)), path);
  } catch (const YAML::Exception& e) {
    throw InputError(fmt::format("{}:{}: {}", path.string(), e.mark.line + 1, e.msg));
  }
}

std::string format_world(const sim::World& world) {
  std::string out =
      fmt::format("name: {}\nwall_height: {}\nsegments:\n", world.name, world.wall_height);
  for (const auto& s : world.segments) {
    fmt::format_to(std::back_inserter(out), "  - [{}, {}, {}, {}]\n", s.a.x(), s.a.y(), s.b.x(),
                   s.b.y());
  }
  out += world.circles.empty() ? "circles: []\n" : "circles:\n";
  for (const auto& c : world.circles) {
    fmt::format_to(std::back_inserter(out), "  - [{}, {}, {}]\n", c.center.x(), c.center.y(),
                   c.radius);
  }
  return out;
}

void write_imu_csv(const std::filesystem::path& path, const std::vector<sim::ImuSample>& imu) {
  std::string out = "time,yaw_rate\n";
  for (const auto& s : imu)
    fmt::format_to(std::back_inserter(out), "{:.6f},{:.9g}\n", s.time, s.yaw_rate);
  write_file_atomic(path, out);
}

std::vector<sim::ImuSample> read_imu_csv(const std::filesystem::path& path) {
  std::istringstream lines(read_file(path));
  std::string line;
  std::vector<sim::ImuSample> imu;
  std::size_t number = 0;
  while (std::getline(lines, line)) {
    ++number;
    if (number == 1 && line.starts_with("time")) continue;
    if (line.empty()) continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    FieldCursor f(line);
    try {
      const double t = f.number(), rate = f.number();
      if (!f.done()) throw std::invalid_argument("expected 2 fields: time,yaw_rate");
      if (!std::isfinite(t) || !std::isfinite(rate))
        throw std::invalid_argument("non-finite value");
      if (std::abs(rate) > MotionModel::kMaxYawRate)
        throw std::invalid_argument(
            fmt::format("yaw rate {} rad/s is beyond any gyro's range ({} rad/s)", rate,
                        MotionModel::kMaxYawRate));
      if (!imu.empty() && !(t > imu.back().time))
        throw std::invalid_argument("time does not advance");
      imu.push_back({t, rate});
    } catch (const std::invalid_argument& e) {
      throw InputError(fmt::format("{}:{}: {}", path.string(), number, e.what()));
    }
  }
  if (imu.empty()) throw InputError(path.string() + ": no gyro samples (time,yaw_rate lines)");
  return imu;
}

std::vector<eval::Relation> read_relations(const std::filesystem::path& path) {
  std::vector<eval::Relation> out;
  for_each_data_line(read_file(path), path.string(), [&](FieldCursor& f) {
    double v[8];
    for (double& x : v) x = f.number();
    if (!f.done()) throw std::invalid_argument("expected 8 fields: t1 t2 x y z roll pitch yaw");
    for (double x : v) {
      if (!std::isfinite(x)) throw std::invalid_argument("non-finite value");
    }
    out.push_back({v[0], v[1], SE2(v[2], v[3], v[7])});
  });
  return out;
}

Trajectory read_trajectory(const std::filesystem::path& path, double rate,
                           const std::string& odometry_topic) {
  if (is_ros2_bag(path)) return read_ros2_odometry(path, odometry_topic);
  if (!is_carmen(path)) return read_tum(path);
  LogOptions options;
  options.rate = rate;
  LogReader reader(path, options);  // timed as `run` times the same log
  Trajectory trajectory;
  while (auto scan = reader.next_scan()) {
    if (!scan->pose) continue;
    if (!trajectory.empty() && !(scan->scan.timestamp > trajectory.end_time())) continue;
    trajectory.push_back(scan->scan.timestamp, *scan->pose);
  }
  if (trajectory.empty()) throw InputError(path.string() + ": no laser poses in this log");
  return trajectory;
}

}  // namespace a1slam::io
