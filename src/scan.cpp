#include "a1slam/scan.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "a1slam/se2.hpp"

namespace a1slam {

std::size_t ScanPoints::valid_count() const {
  return static_cast<std::size_t>(std::count(valid.begin(), valid.end(), 1));
}

Scan Scan::uniform(double timestamp, const ScanMetadata& metadata, std::vector<double> ranges) {
  Scan scan;
  scan.timestamp = timestamp;
  scan.metadata = metadata;
  scan.ranges = std::move(ranges);
  const std::size_t n = scan.ranges.size();
  scan.angles.resize(n);
  scan.relative_times.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    scan.angles[i] = metadata.angle_min + static_cast<double>(i) * metadata.angle_increment;
    scan.relative_times[i] = static_cast<double>(i) * metadata.time_increment;
  }
  return scan;
}

bool Scan::beam_valid(std::size_t i) const {
  const double r = ranges[i];
  return std::isfinite(r) && r > 0.0 && r >= metadata.range_min &&
         (metadata.range_max <= 0.0 || r < metadata.range_max);
}

double Scan::sweep_duration() const { return relative_times.empty() ? 0.0 : relative_times.back(); }

double Scan::field_of_view() const {
  if (angles.size() < 2) return 0.0;
  const double span = std::abs(angles.back() - angles.front());
  return span * static_cast<double>(angles.size()) / static_cast<double>(angles.size() - 1);
}

bool Scan::needs_sweep_time() const {
  constexpr double kFullTurn = 350.0 * kRadPerDeg;
  return !metadata.timing_stated && sweep_duration() == 0.0 && field_of_view() >= kFullTurn;
}

Scan Scan::with_sweep_time(double duration) const {
  Scan timed = *this;
  const std::size_t n = size();
  timed.metadata.time_increment = n > 0 ? duration / static_cast<double>(n) : 0.0;
  for (std::size_t i = 0; i < n; ++i)
    timed.relative_times[i] = static_cast<double>(i) * timed.metadata.time_increment;
  return timed;
}

ScanPoints Scan::to_points() const {
  check_consistent();
  ScanPoints out;
  out.points.resize(size(), Eigen::Vector2d::Zero());
  out.valid.resize(size(), 0);
  for (std::size_t i = 0; i < size(); ++i) {
    if (!beam_valid(i) || !std::isfinite(angles[i])) continue;
    out.points[i] = ranges[i] * Eigen::Vector2d(std::cos(angles[i]), std::sin(angles[i]));
    out.valid[i] = 1;
  }
  return out;
}

void Scan::check_consistent() const {
  if (angles.size() != ranges.size() || relative_times.size() != ranges.size() ||
      (!intensities.empty() && intensities.size() != ranges.size())) {
    throw std::invalid_argument("Scan: per-beam arrays differ in length (" +
                                std::to_string(ranges.size()) + " ranges, " +
                                std::to_string(angles.size()) + " angles, " +
                                std::to_string(relative_times.size()) + " times)");
  }
}

}  // namespace a1slam
