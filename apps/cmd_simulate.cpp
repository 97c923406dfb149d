// a1slam simulate: a quadruped with a 2D LiDAR in a known world, written as sensor logs plus
// ground truth.
#include <fmt/core.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/bag.hpp"
#include "a1slam/io/carmen.hpp"
#include "a1slam/io/ros2_bag.hpp"
#include "a1slam/io/sim_files.hpp"
#include "a1slam/io/tum.hpp"
#include "a1slam/sim/simulator.hpp"
#include "commands.hpp"

namespace a1slam::app {

namespace {

struct SimulateOptions {
  std::string output;
  bool bag = false;
  std::string ros2_bag;
  std::string storage = "mcap";
  std::string preset = "a1_1";
  std::string world;
  std::string shape;
  double duration = 0.0, speed = 0.0, width = 0.0, height = 0.0;
  bool hard = false, aggressive = false, no_gait = false, no_distortion = false;
  int beams = 0;
  double fov = 0.0;
  double rate = 0.0, range_max = 0.0, noise = -1.0, dropout = -1.0;
  std::uint64_t seed = 0;
};

sim::SimulationSettings settings_from(const SimulateOptions& o) {
  sim::SimulationSettings s = sim::preset(o.preset, o.hard, o.aggressive);
  if (!o.world.empty()) {
    // A file is read; anything else (a directory of that name too) is a built-in's name.
    s.world = std::filesystem::is_regular_file(o.world) ? io::read_world(o.world)
                                                        : sim::builtin_world(o.world);
  }
  if (!o.shape.empty()) s.path.shape = o.shape;
  if (o.duration > 0.0) s.path.duration = o.duration;
  if (o.speed > 0.0) s.path.speed = o.speed;
  if (o.width > 0.0) s.path.width = o.width;
  if (o.height > 0.0) s.path.height = o.height;
  if (o.no_gait) s.gait.enabled = false;
  if (o.no_distortion) s.lidar.motion_distortion = false;
  if (o.beams > 0) s.lidar.beams = o.beams;
  if (o.fov > 0.0) s.lidar.field_of_view_deg = o.fov;
  if (o.rate > 0.0) s.lidar.rate = o.rate;
  if (o.range_max > 0.0) s.lidar.range_max = o.range_max;
  if (o.noise >= 0.0) s.lidar.noise_abs = o.noise, s.lidar.noise_rel = 0.0;
  if (o.dropout >= 0.0) s.lidar.dropout = o.dropout;
  if (o.seed > 0) s.seed = o.seed;
  return s;
}

int run_simulate(const SimulateOptions& options) {
  const sim::SimulationSettings settings = settings_from(options);
  const sim::SimulatedRun run = sim::simulate(settings);
  const std::filesystem::path dir(options.output);
  io::CarmenWriter log(settings.lidar.motion_distortion ? 1.0 / settings.lidar.rate : 0.0);
  for (std::size_t k = 0; k < run.scans.size(); ++k) {
    const SE2& odom = run.odometry[k].pose;
    log.add_odometry(run.scans[k].timestamp, odom, 0.0, 0.0);
    log.add_laser(run.scans[k], odom, odom);
  }
  io::write_file_atomic(dir / "scans.log", log.text());
  io::write_tum(dir / "ground_truth.tum", run.ground_truth);
  io::write_tum(dir / "odometry.tum", run.odometry);
  io::write_imu_csv(dir / "imu.csv", run.imu);
  io::write_file_atomic(dir / "world.yaml", io::format_world(settings.world));
  const nlohmann::json info = {
      {"preset", options.preset},
      {"world", settings.world.name},
      {"shape", settings.path.shape},
      {"duration_s", settings.path.duration},
      {"speed_mps", settings.path.speed},
      {"hard", options.hard},
      {"aggressive", settings.path.aggressive},
      {"beams", settings.lidar.beams},
      {"field_of_view_deg", settings.lidar.field_of_view_deg},
      {"beams_simultaneous", !settings.lidar.motion_distortion},
      {"rate_hz", settings.lidar.rate},
      {"range_max_m", settings.lidar.range_max},
      {"seed", settings.seed},
      {"scans", run.scans.size()},
      {"path_length_m", run.ground_truth.path_length()},
      {"ground_truth_instant", "start of each sweep (the scan timestamp)"}};
  io::write_file_atomic(dir / "simulation.json", info.dump(2) + "\n");
  if (options.bag) io::write_simulation_bag(dir / "run.bag", run);
  if (!options.ros2_bag.empty())
    io::write_simulation_ros2_bag(options.ros2_bag, run,
                                  io::ros2_storage_from_string(options.storage));
  fmt::print("simulated {} scans, {:.2f} m in {:.1f} s ({}{}{})\n", run.scans.size(),
             run.ground_truth.path_length(), settings.path.duration, options.preset,
             options.hard ? ", hard" : "", settings.path.aggressive ? ", aggressive" : "");
  fmt::print(
      "wrote {}/{{scans.log, ground_truth.tum, odometry.tum, imu.csv, world.yaml, "
      "simulation.json{}}}\n",
      dir.string(), options.bag ? ", run.bag" : "");
  if (!options.ros2_bag.empty())
    fmt::print("wrote {} (rosbag2, {} storage)\n", options.ros2_bag, options.storage);
  return 0;
}

}  // namespace

Command add_simulate_command(CLI::App& parent) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* sub = parent.add_subcommand(
      "simulate", "Simulate a quadruped with a 2D LiDAR: CARMEN log, ground truth, odometry, IMU");
  sub->add_option("-o,--output", o->output, "Output directory")->required();
  sub->add_option("--preset", o->preset, "a1_1, a1_2, a1_3, a1_4 (A1 experiments) or office_loop")
      ->capture_default_str();
  sub->add_option("--world", o->world,
                  "Built-in world (mocap_room, office, corridor) or a world YAML file");
  sub->add_option("--path", o->shape, "Path shape: circle, square, figure8, random_walk");
  sub->add_option("--duration", o->duration, "Seconds to simulate (default: the preset's)");
  sub->add_option("--speed", o->speed, "Walking speed, m/s (default: the preset's)");
  sub->add_option("--width", o->width, "Path width / diameter, m");
  sub->add_option("--height", o->height, "Path height, m");
  sub->add_flag("--hard", o->hard, "Hard profile: ±5° tilt with floor hits, 360 beams, more noise");
  sub->add_flag("--aggressive", o->aggressive,
                "Teleoperated motion: stop-and-go, sidesteps, 2 rad/s turn bursts");
  sub->add_flag("--no-gait", o->no_gait, "No legged sway, wobble or tilt");
  sub->add_flag("--no-distortion", o->no_distortion,
                "All beams of a sweep from one pose; scans.log says so (PARAM laser_sweep_time 0). "
                "A bag's LaserScan cannot: run a 360-degree one with --set "
                "preprocess.infer_sweep_time=false");
  sub->add_option("--beams", o->beams, "Beams per 360° sweep (default 720)");
  sub->add_option("--fov", o->fov,
                  "Degrees of the turn scanned, centred ahead (default 360; 180: a SICK LMS)")
      ->check(CLI::Range(1.0, 360.0));
  sub->add_option("--rate", o->rate, "Sweeps per second (default 10)");
  sub->add_option("--range-max", o->range_max, "Maximum range, m (default 12)");
  sub->add_option("--noise", o->noise, "Range noise standard deviation, m (replaces the preset's)");
  sub->add_option("--dropout", o->dropout, "Probability of a beam with no return");
  sub->add_option("--seed", o->seed, "Random seed (default: the preset's)");
  sub->add_flag("--bag", o->bag,
                "Also write run.bag (ROS1: LaserScan on /slamware_ros_sdk_server_node/scan, /imu, "
                "/odom, /ground_truth)");
  sub->add_option("--ros2-bag", o->ros2_bag,
                  "Also write a rosbag2 folder here, with the topics of --bag (ROS 2 types)");
  sub->add_option("--storage", o->storage, "Storage of --ros2-bag: mcap (zstd chunks) or sqlite3")
      ->check(CLI::IsMember({"mcap", "sqlite3"}))
      ->capture_default_str();
  return {sub, [o] { return run_simulate(*o); }};
}

}  // namespace a1slam::app
