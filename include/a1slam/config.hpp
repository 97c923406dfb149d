// config.hpp — every setting of the SLAM system in one struct, with defaults, units and
// meanings in one place. File formats (YAML) live in io/; this header only lists the fields.
#pragma once

#include <string>
#include <string_view>

#include "a1slam/gicp.hpp"
#include "a1slam/occupancy_grid.hpp"
#include "a1slam/preprocess.hpp"
#include "a1slam/sliding_window.hpp"
#include "a1slam/solver.hpp"

namespace a1slam {

/// How registrations become skip factors.
struct FactorSettings {
  std::string information = "fixed";  ///< "fixed": the sigmas below; "gicp": registration information × gicp_scale
  double sigma_x = 0.01;        ///< m, fixed sigma along x of the target keyframe
  double sigma_y = 0.01;        ///< m, fixed sigma along y
  double sigma_theta_deg = 1.0;  ///< deg, fixed sigma of the rotation
  double gicp_scale = 1e-4;     ///< scale from GICP information (regularised covariances) to 1/m²
  double min_degeneracy = 0.01;  ///< registrations less constrained than this add no factor
  double max_fitness = 0.05;     ///< m, mean correspondence distance above which a registration adds no factor
  RobustKernel kernel = RobustKernel::none;  ///< on skip factors in the graph
  double kernel_width = 3.0;     ///< of that kernel, in sigmas
};

/// The first pose and how firmly it is held.
struct PriorSettings {
  double x = 0.0;          ///< m
  double y = 0.0;          ///< m
  double theta_deg = 0.0;  ///< deg
  double sigma_xy = 1e-3;  ///< m
  double sigma_theta_deg = 0.01;  ///< deg
};

/// Motion prediction between scans and the factors that hold the graph together without it.
struct MotionSettings {
  bool use_odometry = false;  ///< predict from odometry and add odometry factors
  double odometry_sigma_xy = 0.05;  ///< m per m travelled (odometry factors)
  double odometry_sigma_theta_deg = 2.0;  ///< deg per rad turned, plus 0.5 deg
  bool use_imu = false;       ///< predict the rotation from gyro yaw rates
  double max_gap = 1.0;       ///< s; after a longer gap between scans, predict no motion
  double velocity_span = 0.3;  ///< s of past poses the constant-velocity model averages over
  double redeskew_threshold = 0.005;  ///< m (and rad): deskew again when the registered motion moves the sweep's end this much
  double recovery_yaw_step_deg = 12.0;  ///< yaw offsets tried when registration against the newest keyframe fails
  int recovery_yaw_steps = 3;  ///< offsets tried on each side (0: no recovery search)
  double turn_rate_step = 1.0;  ///< rad/s; turn-rate hypotheses tried when most of the window fails to register
  int turn_rate_steps = 3;      ///< hypotheses on each side (0: none)
  double fallback_sigma_xy = 0.2;  ///< m, motion-model factor when no registration succeeded
  double fallback_sigma_theta_deg = 15.0;  ///< deg, of that factor
};

struct SlamConfig {
  int threads = 2;  ///< registrations run in parallel on this many threads
  PreprocessSettings preprocess;
  GicpSettings gicp;
  WindowSettings window;
  FactorSettings factors;
  PriorSettings prior;
  MotionSettings motion;
  SolverSettings solver;
  GridSettings map;  ///< occupancy grid made from the keyframes (by the CLI and the node)

  /// Throws std::invalid_argument naming the first bad field ("window.size must be >= 1").
  void validate() const;
};

/// Calls `v(name, field, doc)` for every field, in order; `name` is the dotted YAML path
/// ("gicp.max_correspondence_distance"), `doc` its unit and meaning. The one list of fields:
/// loading, --dump-config and the documentation all come from it.
template <class Config, class Visitor>
void visit_fields(Config& c, Visitor&& v) {
  v("threads", c.threads, "registrations run in parallel on this many threads");
  auto& p = c.preprocess;
  v("preprocess.range_min", p.range_min, "m; shorter beams are dropped");
  v("preprocess.range_max", p.range_max, "m; longer beams are dropped");
  v("preprocess.voxel_size", p.voxel_size, "m; points sharing a voxel are merged (0 = off)");
  v("preprocess.covariance_neighbors", p.covariance_neighbors, "points around each point, in sweep order, for its covariance");
  v("preprocess.neighbor_radius", p.neighbor_radius, "m; farther neighbours are not used");
  v("preprocess.covariance_epsilon", p.covariance_epsilon, "GICP regularisation: eigenvalues become (1, epsilon)");
  v("preprocess.deskew", p.deskew, "undo motion during the sweep with the predicted velocity");
  auto& g = c.gicp;
  v("gicp.max_correspondence_distance", g.max_correspondence_distance, "m, search radius for correspondences");
  v("gicp.coarse_correspondence_distance", g.coarse_correspondence_distance, "m, radius of a first coarse stage (0 = none)");
  v("gicp.max_iterations", g.max_iterations, "Gauss-Newton iterations per stage");
  v("gicp.translation_tolerance", g.translation_tolerance, "m; converged when an update is below both tolerances");
  v("gicp.rotation_tolerance", g.rotation_tolerance, "rad");
  v("gicp.kernel", g.kernel, "robust kernel on correspondences: none, huber, cauchy");
  v("gicp.kernel_width", g.kernel_width, "of that kernel, in Mahalanobis units");
  v("gicp.min_points", g.min_points, "fewer points in either scan: the registration fails");
  v("gicp.min_inlier_ratio", g.min_inlier_ratio, "fewer source points with a correspondence: the registration fails");
  auto& w = c.window;
  v("window.size", w.size, "keyframes each new scan is registered against");
  v("window.keyframe_distance", w.keyframe_distance, "m moved since the last keyframe to make a new one (0 with keyframe_angle 0: every scan)");
  v("window.keyframe_angle", w.keyframe_angle, "rad turned since the last keyframe to make a new one");
  auto& f = c.factors;
  v("factors.information", f.information, "fixed (the sigmas below) or gicp (registration information x gicp_scale)");
  v("factors.sigma_x", f.sigma_x, "m, fixed sigma along x");
  v("factors.sigma_y", f.sigma_y, "m, fixed sigma along y");
  v("factors.sigma_theta_deg", f.sigma_theta_deg, "deg, fixed sigma of the rotation");
  v("factors.gicp_scale", f.gicp_scale, "scale from GICP information to 1/m^2");
  v("factors.min_degeneracy", f.min_degeneracy, "registrations less constrained than this add no factor (0..1)");
  v("factors.max_fitness", f.max_fitness, "m, mean correspondence distance above which a registration adds no factor");
  v("factors.kernel", f.kernel, "robust kernel on skip factors: none, huber, cauchy");
  v("factors.kernel_width", f.kernel_width, "of that kernel, in sigmas");
  auto& pr = c.prior;
  v("prior.x", pr.x, "m, first pose");
  v("prior.y", pr.y, "m");
  v("prior.theta_deg", pr.theta_deg, "deg");
  v("prior.sigma_xy", pr.sigma_xy, "m, how firmly the first pose is held");
  v("prior.sigma_theta_deg", pr.sigma_theta_deg, "deg");
  auto& m = c.motion;
  v("motion.use_odometry", m.use_odometry, "predict from odometry and add odometry factors");
  v("motion.odometry_sigma_xy", m.odometry_sigma_xy, "m per m travelled, odometry factors");
  v("motion.odometry_sigma_theta_deg", m.odometry_sigma_theta_deg, "deg per rad turned (plus 0.5 deg), odometry factors");
  v("motion.use_imu", m.use_imu, "predict the rotation from gyro yaw rates");
  v("motion.max_gap", m.max_gap, "s; after a longer gap between scans, predict no motion");
  v("motion.velocity_span", m.velocity_span, "s of past poses the constant-velocity model (and deskewing) averages over");
  v("motion.redeskew_threshold", m.redeskew_threshold, "m and rad: deskew and register again when the registered motion moves the end of the sweep this much from the prediction");
  v("motion.recovery_yaw_step_deg", m.recovery_yaw_step_deg, "deg, yaw offsets tried when registration against the newest keyframe fails");
  v("motion.recovery_yaw_steps", m.recovery_yaw_steps, "offsets tried on each side (0 = no recovery search)");
  v("motion.turn_rate_step", m.turn_rate_step, "rad/s; when most of the window fails to register (a turn burst bent the sweep), the scan is tried again as if the robot had turned this much faster or slower since the last scan, deskewed and predicted so");
  v("motion.turn_rate_steps", m.turn_rate_steps, "such hypotheses on each side (0: none); the one most of the window agrees with is kept");
  v("motion.fallback_sigma_xy", m.fallback_sigma_xy, "m, motion-model factor when no registration succeeded");
  v("motion.fallback_sigma_theta_deg", m.fallback_sigma_theta_deg, "deg, of that factor");
  auto& s = c.solver;
  v("solver.window_iterations", s.window_iterations, "Gauss-Newton iterations per scan in the fixed-lag window");
  v("solver.batch_iterations", s.batch_iterations, "Gauss-Newton iterations of the final whole-graph solve");
  v("solver.tolerance", s.tolerance, "m and rad; stop when every update is below this");
  auto& g2 = c.map;
  v("map.resolution", g2.resolution, "m per cell of the occupancy grid");
  v("map.hit_probability", g2.hit_probability, "P(occupied) a beam's end adds to its cell");
  v("map.miss_probability", g2.miss_probability, "P(occupied) a beam adds to the cells it passes");
  v("map.clamp", g2.clamp, "largest |log odds| of a cell, so the map can change its mind");
  v("map.no_return_range", g2.no_return_range, "m of free space traced along beams with no return (0 = none)");
  v("map.max_range", g2.max_range, "m; longer returns are traced as free up to here, without a hit");
  v("map.occupied_threshold", g2.occupied_threshold, "P above which a cell is occupied (map_server)");
  v("map.free_threshold", g2.free_threshold, "P below which a cell is free (map_server)");
}

}  // namespace a1slam
