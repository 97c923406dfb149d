#include "a1slam/sliding_window.hpp"

#include <cmath>
#include <stdexcept>

namespace a1slam {

SlidingWindow::SlidingWindow(const WindowSettings& settings) : settings_(settings) {
  if (settings.size < 1 || !(settings.keyframe_distance >= 0.0) ||
      !(settings.keyframe_angle >= 0.0) || !(settings.still_distance >= 0.0) ||
      !(settings.still_angle_deg >= 0.0)) {
    throw std::invalid_argument("WindowSettings: size must be >= 1 and thresholds >= 0");
  }
}

bool SlidingWindow::standing_still(const SE2& pose, const SE2& newest_keyframe_pose) const {
  if (keyframes_.empty() || (settings_.still_distance <= 0.0 && settings_.still_angle_deg <= 0.0))
    return false;
  const SE2 motion = newest_keyframe_pose.between(pose);
  return motion.translation().norm() < settings_.still_distance &&
         std::abs(motion.theta()) < settings_.still_angle_deg * kRadPerDeg;
}

bool SlidingWindow::wants_keyframe(const SE2& pose, const SE2& newest_keyframe_pose) const {
  if (keyframes_.empty()) return true;
  if (standing_still(pose, newest_keyframe_pose)) return false;
  if (settings_.keyframe_distance <= 0.0 && settings_.keyframe_angle <= 0.0) return true;
  const SE2 motion = newest_keyframe_pose.between(pose);
  return (settings_.keyframe_distance > 0.0 &&
          motion.translation().norm() >= settings_.keyframe_distance) ||
         (settings_.keyframe_angle > 0.0 && std::abs(motion.theta()) >= settings_.keyframe_angle);
}

void SlidingWindow::add(Keyframe keyframe) {
  keyframes_.push_back(std::move(keyframe));
  if (keyframes_.size() > static_cast<std::size_t>(settings_.size)) keyframes_.pop_front();
}

}  // namespace a1slam
