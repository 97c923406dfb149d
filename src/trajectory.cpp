#include "a1slam/trajectory.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace a1slam {

Trajectory::Trajectory(std::vector<StampedPose> poses) {
  poses_.reserve(poses.size());
  for (const auto& p : poses) push_back(p.time, p.pose);
}

void Trajectory::push_back(double time, const SE2& pose) {
  if (!poses_.empty() && !(time > poses_.back().time)) {
    throw std::invalid_argument("Trajectory: time " + std::to_string(time) +
                                " is not after the previous " + std::to_string(poses_.back().time));
  }
  poses_.push_back({time, pose});
}

double Trajectory::start_time() const { return poses_.empty() ? 0.0 : poses_.front().time; }
double Trajectory::end_time() const { return poses_.empty() ? 0.0 : poses_.back().time; }

std::optional<SE2> Trajectory::interpolate(double time) const {
  if (poses_.empty() || time < poses_.front().time || time > poses_.back().time) {
    return std::nullopt;
  }
  auto after = std::lower_bound(poses_.begin(), poses_.end(), time,
                                [](const StampedPose& p, double t) { return p.time < t; });
  if (after->time == time || after == poses_.begin()) return after->pose;
  const auto before = std::prev(after);
  const double s = (time - before->time) / (after->time - before->time);
  return SE2::interpolate(before->pose, after->pose, s);
}

double Trajectory::path_length() const {
  double length = 0.0;
  for (std::size_t i = 1; i < poses_.size(); ++i) {
    length += (poses_[i].pose.translation() - poses_[i - 1].pose.translation()).norm();
  }
  return length;
}

}  // namespace a1slam
