#include "a1slam/sim/simulator.hpp"

#include <cmath>
#include <random>
#include <stdexcept>

namespace a1slam::sim {

namespace {

// Odometry integrates the nominal motion (the legs' commanded path, not the body sway) with
// scale errors and noise per step, so it drifts like real leg or wheel odometry.
class OdometryModel {
 public:
  OdometryModel(const OdometrySettings& s, std::uint64_t seed) : s_(s), rng_(seed) {}
  SE2 step(const SE2& from, const SE2& to) {
    const SE2 delta = from.between(to);
    const double length = delta.translation().norm();
    std::normal_distribution<double> unit(0.0, 1.0);
    const double scale = 1.0 + s_.scale_bias + s_.noise * unit(rng_);
    const double dx = delta.x() * scale + s_.noise * length * unit(rng_) * 0.5;
    const double dy = delta.y() * scale + s_.noise * length * unit(rng_) * 0.5;
    const double dtheta = delta.theta() * (1.0 + s_.yaw_bias + s_.yaw_noise * unit(rng_)) +
                          s_.yaw_drift * length * unit(rng_);
    pose_ = pose_ * SE2(dx, dy, dtheta);
    return pose_;
  }
  void reset(const SE2& pose) { pose_ = pose; }

 private:
  OdometrySettings s_;
  std::mt19937_64 rng_;
  SE2 pose_;
};

}  // namespace

SimulatedRun simulate(const SimulationSettings& settings) {
  settings.world.validate();
  if (settings.lidar.beams < 8 || !(settings.lidar.rate > 0.0) ||
      !(settings.lidar.range_max > settings.lidar.range_min) ||
      !(settings.lidar.field_of_view_deg > 0.0 && settings.lidar.field_of_view_deg <= 360.0)) {
    throw std::invalid_argument(
        "simulate: lidar needs >= 8 beams, rate > 0, range_max > range_min, a field of view in "
        "(0, 360] degrees");
  }
  const BodyMotion motion(settings.world, settings.path, settings.gait, settings.seed);
  std::mt19937_64 rng(settings.seed * 7919 + 17);
  SimulatedRun run;
  const double period = 1.0 / settings.lidar.rate;
  const auto sweeps = static_cast<std::size_t>(std::floor(motion.duration() / period + 1e-9));
  OdometryModel odometry(settings.odometry, settings.seed * 104729 + 3);
  odometry.reset(motion.nominal(0.0));
  SE2 last_nominal = motion.nominal(0.0);
  const double t0 = settings.start_time;
  for (std::size_t k = 0; k < sweeps; ++k) {
    const double t = static_cast<double>(k) * period;
    run.scans.push_back(simulate_sweep(settings.world, motion, settings.lidar, t, rng));
    run.scans.back().timestamp += t0;
    run.ground_truth.push_back(t0 + t, motion.at(t).pose);
    const SE2 nominal = motion.nominal(t);
    run.odometry.push_back(t0 + t, k == 0 ? odometry.step(last_nominal, last_nominal)
                                          : odometry.step(last_nominal, nominal));
    last_nominal = nominal;
  }
  std::normal_distribution<double> gyro(0.0, settings.imu.gyro_noise);
  const auto imu_samples = static_cast<std::size_t>(motion.duration() * settings.imu.rate);
  for (std::size_t k = 0; k < imu_samples; ++k) {
    const double t = static_cast<double>(k) / settings.imu.rate;
    run.imu.push_back({t0 + t, motion.yaw_rate(t) + settings.imu.gyro_bias + gyro(rng)});
  }
  return run;
}

std::vector<std::string> preset_names() { return {"a1_1", "a1_2", "a1_3", "a1_4", "office_loop"}; }

SimulationSettings preset(const std::string& name, bool hard, bool aggressive) {
  SimulationSettings s;
  PathSettings& p = s.path;
  if (name == "a1_1") {
    p.shape = "square", p.duration = 34.5, p.speed = 0.15, p.width = p.height = 1.3;
  } else if (name == "a1_2") {
    p.shape = "circle", p.duration = 14.4, p.speed = 0.34, p.width = 1.6;
  } else if (name == "a1_3") {
    p.shape = "figure8", p.duration = 22.4, p.speed = 0.22, p.width = 2.6, p.height = 1.4;
  } else if (name == "a1_4") {
    p.shape = "random_walk", p.duration = 44.3, p.speed = 0.12, p.width = p.height = 3.4;
  } else if (name == "office_loop") {
    s.world = office();
    p.shape = "square", p.width = 18.0, p.height = 10.0, p.speed = 0.8, p.duration = 75.0;
    s.lidar.range_max = 25.0;
  } else {
    throw std::invalid_argument("unknown preset '" + name +
                                "' (a1_1, a1_2, a1_3, a1_4, office_loop)");
  }
  s.seed = 1 + static_cast<std::uint64_t>(name.back());
  if (hard) {
    s.lidar.beams = 360;
    s.lidar.noise_abs = 0.01;
    s.lidar.noise_rel = 0.005;
    s.lidar.dropout = 0.05;
    s.gait.roll = s.gait.pitch = 0.087;  // ±5°: beams tilted down hit the floor
    s.gait.sway = 0.02;
    s.gait.yaw_wobble = 0.035;
    s.gait.jerk = 0.006;
  }
  if (aggressive) {
    p.aggressive = true;
    p.speed *= 1.5;
  }
  return s;
}

}  // namespace a1slam::sim
