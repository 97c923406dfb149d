// scan_factory.hpp — static scans of the simulator's worlds for registration tests.
#pragma once

#include <cmath>
#include <numbers>
#include <random>

#include "a1slam/scan.hpp"
#include "a1slam/sim/world.hpp"

namespace a1slam::test {

/// A scan taken from `pose` in `world`, all beams at once, with Gaussian range noise: 360°, or
/// `field_of_view` radians centred ahead.
inline Scan static_scan(const sim::World& world, const SE2& pose, int beams = 720,
                        double noise = 0.0, double range_max = 12.0, unsigned seed = 1,
                        double field_of_view = 2 * std::numbers::pi) {
  ScanMetadata m;
  m.angle_min = -0.5 * field_of_view;
  m.angle_increment = field_of_view / beams;
  m.range_min = 0.05;
  m.range_max = range_max;
  Scan scan = Scan::uniform(0.0, m, std::vector<double>(static_cast<std::size_t>(beams)));
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise > 0 ? noise : 1.0);
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const double a = pose.theta() + scan.angles[i];
    const double r = world.cast_horizontal(pose.translation(), {std::cos(a), std::sin(a)});
    scan.ranges[i] =
        std::isfinite(r) && r < range_max ? r + (noise > 0 ? noise * n(rng) : 0.0) : range_max;
  }
  return scan;
}

}  // namespace a1slam::test
