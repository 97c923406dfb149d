#include "a1slam/io/tum.hpp"

#include <fmt/format.h>

#include <cmath>
#include <vector>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/text_fields.hpp"

namespace a1slam::io {

std::string format_tum(const Trajectory& trajectory) {
  std::string out;
  for (const auto& p : trajectory.poses()) {
    const Quaternion q = quaternion_from_yaw(p.pose.theta());
    fmt::format_to(std::back_inserter(out), "{:.9f} {:.9g} {:.9g} 0 0 0 {:.12g} {:.12g}\n", p.time,
                   p.pose.x(), p.pose.y(), q.z, q.w);
  }
  return out;
}

void write_tum(const std::filesystem::path& path, const Trajectory& trajectory) {
  write_file_atomic(path, format_tum(trajectory));
}

Trajectory parse_tum(const std::string& text, const std::string& name) {
  Trajectory trajectory;
  for_each_data_line(text, name, [&](FieldCursor& fields) {
    std::vector<double> v;
    while (!fields.done()) v.push_back(fields.number());
    if (v.size() != 8) {
      throw std::invalid_argument("expected 8 numbers (t x y z qx qy qz qw), found " +
                                  std::to_string(v.size()));
    }
    for (double x : v) {
      if (!std::isfinite(x)) throw std::invalid_argument("non-finite value");
    }
    if (!trajectory.empty() && !(v[0] > trajectory.end_time())) {
      throw std::invalid_argument(
          fmt::format("time {} is not after the previous {}", v[0], trajectory.end_time()));
    }
    trajectory.push_back(v[0], SE2(v[1], v[2], yaw_from_quaternion({v[4], v[5], v[6], v[7]})));
  });
  return trajectory;
}

Trajectory read_tum(const std::filesystem::path& path) {
  return parse_tum(read_file(path), path.string());
}

}  // namespace a1slam::io
