// sim/motion.hpp — how the simulated robot's body moves: a path through the world, a speed
// and turning profile (smooth, or teleoperated and aggressive), and the legged gait on top
// (sway, yaw wobble, stance jerks, roll and pitch).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "a1slam/se2.hpp"
#include "a1slam/sim/world.hpp"

namespace a1slam::sim {

struct PathSettings {
  std::string shape = "circle";      ///< circle, square, figure8, random_walk
  Eigen::Vector2d center{0.0, 0.0};  ///< m, centre of the shape
  double width = 1.6;          ///< m: circle diameter, square/rectangle width, figure-eight length
  double height = 1.6;         ///< m: rectangle height, figure-eight width
  double duration = 30.0;      ///< s
  double speed = 0.2;          ///< m/s, nominal walking speed
  double accel_time = 1.0;     ///< s to reach the nominal speed from standing
  bool aggressive = false;     ///< teleoperated motion: stop-and-go, sidesteps, fast turn bursts
  double max_turn_rate = 2.0;  ///< rad/s, rate of the aggressive turn bursts
  double heading_rate = 1.0;   ///< rad/s, fastest the body turns to follow the path's direction
  double heading_accel = 5.0;  ///< rad/s², how fast that turn rate can change
  double clearance = 0.5;      ///< m, random walk keeps this far from walls and posts
};

struct GaitSettings {
  bool enabled = true;
  double frequency = 2.0;    ///< Hz, stride frequency
  double sway = 0.01;        ///< m, lateral body sway amplitude
  double surge = 0.005;      ///< m, forward/back amplitude
  double yaw_wobble = 0.02;  ///< rad, yaw oscillation amplitude
  double roll = 0.035;       ///< rad, roll amplitude (±2°)
  double pitch = 0.035;      ///< rad, pitch amplitude (±2°)
  double jerk = 0.003;       ///< m, random lateral kick at each stance change
};

/// The body at one instant: planar pose in the world plus the tilt of the body.
struct BodyState {
  SE2 pose;            ///< T_world_body (the LiDAR sits on the body's vertical axis)
  double roll = 0.0;   ///< rad
  double pitch = 0.0;  ///< rad
};

class BodyMotion {
 public:
  /// Builds the motion on a 1 kHz table; throws std::invalid_argument on bad settings.
  BodyMotion(const World& world, const PathSettings& path, const GaitSettings& gait,
             std::uint64_t seed);
  double duration() const { return duration_; }
  /// State at time t (s, clamped to [0, duration]).
  BodyState at(double t) const;
  /// Nominal pose (path and turns, no gait) at time t: what ideal odometry follows.
  SE2 nominal(double t) const;
  /// Yaw rate of the full body motion at time t (rad/s).
  double yaw_rate(double t) const;

 private:
  struct Sample {
    SE2 nominal;
    SE2 body;
    double roll, pitch;
  };
  const Sample& sample(double t, double* fraction, std::size_t* index) const;

  double duration_ = 0.0;
  double dt_ = 1e-3;
  std::vector<Sample> table_;
};

}  // namespace a1slam::sim
