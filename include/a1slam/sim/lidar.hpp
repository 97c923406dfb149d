// sim/lidar.hpp — a spinning 2D LiDAR like an RPLIDAR A2/A3: beams fired one after another
// over the sweep, each from the body pose at its own instant, ray cast exactly in 3D.
#pragma once

#include <random>

#include "a1slam/scan.hpp"
#include "a1slam/sim/motion.hpp"
#include "a1slam/sim/world.hpp"

namespace a1slam::sim {

struct LidarSettings {
  int beams = 720;                 ///< beams per sweep over 360°
  double field_of_view_deg = 360;  ///< the beams of the turn kept, centred ahead (180: a SICK LMS)
  double rate = 10.0;              ///< Hz, sweeps per second (one sweep takes 1/rate)
  double range_min = 0.15;         ///< m
  double range_max = 12.0;         ///< m; farther returns are "no return"
  double noise_abs = 0.003;        ///< m, range noise standard deviation ...
  double noise_rel = 0.002;        ///< ... plus this fraction of the range
  double dropout = 0.01;           ///< probability that a beam returns nothing (range 0)
  double height = 0.3;             ///< m, scan plane above the floor
  bool motion_distortion = true;   ///< false: every beam from the pose at the sweep start, and
                                   ///< the scan says so (no beam timing)
};

/// Produces one sweep starting at `start_time`. Invalid returns: range_max for "no return"
/// (nothing within range), 0 for a dropout.
Scan simulate_sweep(const World& world, const BodyMotion& motion, const LidarSettings& lidar,
                    double start_time, std::mt19937_64& rng);

}  // namespace a1slam::sim
