// trajectory.hpp — a time-ordered sequence of planar poses, with interpolation.
#pragma once

#include <optional>
#include <vector>

#include "a1slam/se2.hpp"

namespace a1slam {

struct StampedPose {
  double time = 0.0;  ///< s
  SE2 pose;           ///< T_world_body at `time`
};

class Trajectory {
 public:
  Trajectory() = default;
  explicit Trajectory(std::vector<StampedPose> poses);

  /// Appends a pose; throws std::invalid_argument unless time is after the last one.
  void push_back(double time, const SE2& pose);
  const std::vector<StampedPose>& poses() const { return poses_; }
  std::size_t size() const { return poses_.size(); }
  bool empty() const { return poses_.empty(); }
  const StampedPose& operator[](std::size_t i) const { return poses_[i]; }
  double start_time() const;
  double end_time() const;

  /// The pose at `time`, interpolated on SE(2) between its neighbours (angles wrap correctly);
  /// nothing outside [start_time, end_time].
  std::optional<SE2> interpolate(double time) const;
  /// Length of the path through the translations (m).
  double path_length() const;

 private:
  std::vector<StampedPose> poses_;
};

}  // namespace a1slam
