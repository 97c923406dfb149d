// sliding_window.hpp — the last N keyframes a new scan is registered against, and the rule
// for when a scan becomes a keyframe. The window owns keyframes; the graph owns poses.
#pragma once

#include <deque>
#include <memory>

#include "a1slam/preprocess.hpp"
#include "a1slam/se2.hpp"

namespace a1slam {

struct WindowSettings {
  int size = 12;  ///< keyframes every new scan is registered against
  double keyframe_distance =
      0.0;  ///< m moved since the last keyframe to make a new one; 0 = every scan
  double keyframe_angle = 0.0;  ///< rad turned since the last keyframe to make a new one
  /// A scan within both of these of the newest keyframe is standing still: it keeps its pose but
  /// is no keyframe, and its factors are not kept (a robot standing still for an hour adds
  /// nothing but poses). Not a scan no registration placed (Pipeline: the motion model's guess
  /// tells nothing of where it is; freiburg-campus from the scans alone lost track for good). m and
  /// deg; 0 and 0: off. Tight: a robot creeping or pausing in its gait is not standing (at 1 cm and
  /// 0.5° the office run's APE grew from 0.041 to 0.051 m).
  double still_distance = 0.003;
  double still_angle_deg = 0.2;
};

struct Keyframe {
  std::size_t pose = 0;  ///< pose id in the graph
  std::shared_ptr<const PreparedScan> scan;
};

class SlidingWindow {
 public:
  /// Throws std::invalid_argument unless size >= 1 and the thresholds are >= 0.
  explicit SlidingWindow(const WindowSettings& settings);
  /// Whether a scan estimated at `pose` should become a keyframe, given the newest keyframe's
  /// current estimate.
  bool wants_keyframe(const SE2& pose, const SE2& newest_keyframe_pose) const;
  /// Whether a scan estimated at `pose` has not moved from the newest keyframe (still_*).
  bool standing_still(const SE2& pose, const SE2& newest_keyframe_pose) const;
  /// Adds a keyframe; the oldest leaves once the window holds `size` (it stays in the graph).
  void add(Keyframe keyframe);
  const std::deque<Keyframe>& keyframes() const { return keyframes_; }
  bool empty() const { return keyframes_.empty(); }
  /// Empties the window (a new session starts elsewhere in the map).
  void clear() { keyframes_.clear(); }

 private:
  WindowSettings settings_;
  std::deque<Keyframe> keyframes_;
};

}  // namespace a1slam
