// sim/simulator.hpp — a whole simulated run: LiDAR sweeps, ground truth, drifting odometry
// and a gyro, from a world, a motion and sensor models. Deterministic for a given seed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "a1slam/scan.hpp"
#include "a1slam/sim/lidar.hpp"
#include "a1slam/sim/motion.hpp"
#include "a1slam/sim/world.hpp"
#include "a1slam/trajectory.hpp"

namespace a1slam::sim {

struct OdometrySettings {
  double scale_bias = 0.02;  ///< fraction, systematic distance scale error
  double noise = 0.03;       ///< fraction of each step's length, random (forward and lateral)
  double yaw_bias = 0.01;    ///< fraction, systematic turn scale error
  double yaw_noise = 0.02;   ///< fraction of each step's turn, random
  double yaw_drift = 0.005;  ///< rad per metre travelled, random walk
};

struct ImuSettings {
  double rate = 100.0;        ///< Hz
  double gyro_noise = 0.005;  ///< rad/s, white noise standard deviation per sample
  double gyro_bias = 0.003;   ///< rad/s, constant bias
};

struct SimulationSettings {
  World world = mocap_room();
  PathSettings path;
  GaitSettings gait;
  LidarSettings lidar;
  OdometrySettings odometry;
  ImuSettings imu;
  std::uint64_t seed = 1;
  double start_time =
      1.0;  ///< s, time of the first sweep in every output (ROS reads time 0 as "unset")
};

struct ImuSample {
  double time = 0.0;      ///< s
  double yaw_rate = 0.0;  ///< rad/s, measured about the body's z axis
};

struct SimulatedRun {
  std::vector<Scan> scans;
  Trajectory ground_truth;  ///< body pose at each scan's timestamp (start of its sweep)
  Trajectory odometry;      ///< drifting wheel/leg odometry at each scan's timestamp
  std::vector<ImuSample> imu;
};

SimulatedRun simulate(const SimulationSettings& settings);

/// Names of the presets: a1_1 .. a1_4 (the A1 experiments: 34.5 s at 0.15 m/s, 14.4 s at
/// 0.34 m/s, 22.4 s at 0.22 m/s, 44.3 s at 0.12 m/s in the motion-capture room) and
/// office_loop (the corridor ring of the office, for loop closure).
std::vector<std::string> preset_names();
/// A preset; `hard` adds tilt with floor hits, 360 beams and more noise; `aggressive` adds
/// teleoperated motion. Throws std::invalid_argument for an unknown name.
SimulationSettings preset(const std::string& name, bool hard = false, bool aggressive = false);

}  // namespace a1slam::sim
