// config.hpp — every setting of the SLAM system in one struct, with defaults, units and
// meanings in one place. File formats (YAML) live in io/; this header only lists the fields.
#pragma once

#include <string>
#include <string_view>

#include "a1slam/correlative_matcher.hpp"
#include "a1slam/factor_policy.hpp"
#include "a1slam/frontend.hpp"
#include "a1slam/gicp.hpp"
#include "a1slam/global_optimizer.hpp"
#include "a1slam/localizer.hpp"
#include "a1slam/loop_closure.hpp"
#include "a1slam/motion_model.hpp"
#include "a1slam/occupancy_grid.hpp"
#include "a1slam/preprocess.hpp"
#include "a1slam/sliding_window.hpp"
#include "a1slam/solver.hpp"

namespace a1slam {

struct SlamConfig {
  int threads = 2;  ///< registrations run in parallel on this many threads
  PreprocessSettings preprocess;
  GicpSettings gicp;
  WindowSettings window;
  FactorSettings factors;
  PriorSettings prior;
  MotionSettings motion;
  FrontEndSettings frontend;
  CorrelativeSettings correlative;
  LoopSettings loop;
  GlobalSettings global;
  SolverSettings solver;
  GridSettings map;  ///< occupancy grid made from the keyframes (by the CLI and the node)
  LocalizationSettings localization;  ///< a1slam localize: in a saved map

  /// Throws std::invalid_argument naming the first bad field ("window.size must be >= 1").
  void validate() const;
};

/// Parses an enum setting by name; throws std::invalid_argument listing the names it knows.
void parse_setting(const std::string& name, SkipInformation* value);
void parse_setting(const std::string& name, RobustKernel* value);
std::string to_string(SkipInformation information);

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
  v("preprocess.covariance_neighbors", p.covariance_neighbors,
    "points around each point, in sweep order, for its covariance");
  v("preprocess.neighbor_radius", p.neighbor_radius,
    "m; farther neighbours are not used, unless within neighbor_spacings");
  v("preprocess.neighbor_spacings", p.neighbor_spacings,
    "beam spacings at a point's range its neighbours may be apart (0 = the radius alone)");
  v("preprocess.covariance_epsilon", p.covariance_epsilon,
    "GICP regularisation: eigenvalues become (1, epsilon)");
  v("preprocess.deskew", p.deskew, "undo motion during the sweep with the predicted velocity");
  v("preprocess.infer_sweep_time", p.infer_sweep_time,
    "360-degree scans without beam timing: spread their beams over the median scan period (a "
    "rotating scanner)");
  auto& g = c.gicp;
  v("gicp.max_correspondence_distance", g.max_correspondence_distance,
    "m, search radius for correspondences");
  v("gicp.coarse_correspondence_distance", g.coarse_correspondence_distance,
    "m, radius of a first coarse stage (0 = none)");
  v("gicp.max_iterations", g.max_iterations, "Gauss-Newton iterations per stage");
  v("gicp.translation_tolerance", g.translation_tolerance,
    "m; converged when an update is below both tolerances");
  v("gicp.rotation_tolerance", g.rotation_tolerance, "rad");
  v("gicp.kernel", g.kernel, "robust kernel on correspondences: none, huber, cauchy");
  v("gicp.kernel_width", g.kernel_width, "of that kernel, in Mahalanobis units");
  v("gicp.min_points", g.min_points, "fewer points in either scan: the registration fails");
  v("gicp.min_inlier_ratio", g.min_inlier_ratio,
    "fewer source points with a correspondence: the registration fails");
  auto& w = c.window;
  v("window.size", w.size, "keyframes each new scan is registered against");
  v("window.keyframe_distance", w.keyframe_distance,
    "m moved since the last keyframe to make a new one (0 with keyframe_angle 0: every scan)");
  v("window.keyframe_angle", w.keyframe_angle,
    "rad turned since the last keyframe to make a new one");
  v("window.still_distance", w.still_distance,
    "m; a scan registered this close to the newest keyframe (and within still_angle_deg) stands "
    "still: it keeps its pose, but is no keyframe and its factors are not kept (0 and 0: off)");
  v("window.still_angle_deg", w.still_angle_deg, "deg, the same for rotation");
  auto& f = c.factors;
  v("factors.information", f.information,
    "fixed (the sigmas below) or gicp (registration information x gicp_scale)");
  v("factors.sigma_x", f.sigma_x, "m, fixed sigma along x");
  v("factors.sigma_y", f.sigma_y, "m, fixed sigma along y");
  v("factors.sigma_theta_deg", f.sigma_theta_deg, "deg, fixed sigma of the rotation");
  v("factors.gicp_scale", f.gicp_scale,
    "scale from GICP information (its cost's Hessian) to 1/m^2 (information: gicp)");
  v("factors.min_degeneracy", f.min_degeneracy,
    "registrations less constrained than this add no factor (0..1)");
  v("factors.weak_degeneracy", f.weak_degeneracy,
    "with odometry, a registration less constrained than this (0..1) weighs along its least "
    "constrained direction only degeneracy/this of its information, so odometry holds what the "
    "scans barely do (0: off)");
  v("factors.max_fitness", f.max_fitness,
    "m, mean distance of the source points to their target lines above which a registration adds "
    "no factor");
  v("factors.kernel", f.kernel, "robust kernel on skip and odometry factors: none, huber, cauchy");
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
  v("motion.odometry_sigma_theta_deg", m.odometry_sigma_theta_deg,
    "deg per rad turned (plus 0.5 deg), odometry factors");
  v("motion.odometry_max_speed", m.odometry_max_speed,
    "m/s; an odometry step faster (plus 0.5 m) is a jump, not used for prediction or factors");
  v("motion.odometry_max_turn_rate_deg", m.odometry_max_turn_rate_deg,
    "deg/s; an odometry step turning faster (plus 30 deg) is a jump");
  v("motion.odometry_search_xy", m.odometry_search_xy,
    "m; with odometry, the pose is searched within ±(this + odometry_search_share × distance) "
    "of its step");
  v("motion.odometry_search_deg", m.odometry_search_deg,
    "deg; ... and within ±(this + odometry_search_share × turn)");
  v("motion.odometry_search_share", m.odometry_search_share,
    "share of odometry's step it may be wrong by, beyond those");
  v("motion.use_imu", m.use_imu, "predict the rotation from gyro yaw rates");
  v("motion.max_gap", m.max_gap, "s; after a longer gap between scans, predict no motion ...");
  v("motion.max_gap_periods", m.max_gap_periods,
    "... unless it is also no longer than this many recent scan intervals (median of ten): "
    "keyframe logs seconds apart keep their motion");
  v("motion.velocity_agreement", m.velocity_agreement,
    "share of the faster (plus 0.05 m/s) the last two steps' velocities may differ by for the "
    "velocity to count as measured (frontend.velocity_registrations)");
  v("motion.velocity_span", m.velocity_span,
    "s of past poses the constant-velocity model (and deskewing) averages over");
  v("motion.redeskew_threshold", m.redeskew_threshold,
    "m and rad: deskew and register again when the registered motion moves the end of the sweep "
    "this much from the prediction");
  v("motion.measure_sweep", m.measure_sweep,
    "correct each scan's deskewing by the motion during its sweep that its window "
    "registrations measure, and move them with it (not with use_imu)");
  v("motion.sweep_damping", m.sweep_damping,
    "that correction is damped by this share of its information's mean eigenvalue, so what the "
    "registrations barely measure stays as extrapolated");
  v("motion.sweep_max_speed_change", m.sweep_max_speed_change,
    "m/s; the most that correction changes the velocity ...");
  v("motion.sweep_max_turn_change", m.sweep_max_turn_change,
    "rad/s; ... and the turn rate (beyond either: the turn-rate hypotheses are tried first)");
  v("motion.recovery_yaw_step_deg", m.recovery_yaw_step_deg,
    "deg, yaw offsets tried when registration against the newest keyframe fails");
  v("motion.recovery_yaw_steps", m.recovery_yaw_steps,
    "offsets tried on each side (0 = no recovery search)");
  v("motion.turn_rate_step", m.turn_rate_step,
    "rad/s; when most of the window fails to register (a turn burst bent the sweep), the scan is "
    "tried again as if the robot had turned this much faster or slower since the last scan, "
    "deskewed and predicted so");
  v("motion.turn_rate_steps", m.turn_rate_steps,
    "such hypotheses on each side (0: none); the one most of the window agrees with is kept");
  v("motion.fallback_sigma_xy", m.fallback_sigma_xy,
    "m, motion-model factor when no registration succeeded");
  v("motion.fallback_sigma_theta_deg", m.fallback_sigma_theta_deg, "deg, of that factor");
  auto& s = c.solver;
  auto& fe = c.frontend;
  v("frontend.correlative", fe.correlative,
    "use the correlative matcher where GICP alone does not hold (failed, or moved further than "
    "trusted)");
  v("frontend.trusted_correction", fe.trusted_correction,
    "m; an anchor registration moving the prediction further is checked by the correlative "
    "matcher");
  v("frontend.trusted_correction_deg", fe.trusted_correction_deg,
    "deg, the same for rotation (and a scan turned further from a velocity extrapolated is not "
    "held to it along a corridor: frontend.velocity_registrations)");
  v("frontend.max_ambiguity", fe.max_ambiguity,
    "a correlative match whose clearly different rival scores above this share of its score is not "
    "used (0..1)");
  v("frontend.submap_keyframes", fe.submap_keyframes,
    "newest window keyframes rasterised into the correlative matcher's target");
  v("frontend.target_gap_fill", fe.target_gap_fill,
    "m; gaps up to this long along a wall between a keyframe's points are filled in that target (a "
    "wall seen at a grazing angle; 0: off)");
  v("frontend.normal_balance_weight", fe.normal_balance_weight,
    "where one surface direction holds normal_balance_share of a scan's points (a corridor), the "
    "correlative matcher counts points facing rarer directions (its far end) up to this many "
    "times (1: off)");
  v("frontend.normal_balance_share", fe.normal_balance_share,
    "share of a scan's points (0..1) one surface direction must hold to be balanced so");
  v("frontend.turn_cost", fe.turn_cost,
    "correlative score (0..1) taken off per squared radian turned from the prediction: of "
    "near-equal matches the least turned wins");
  v("frontend.translation_cost", fe.translation_cost,
    "the same per squared metre moved from the predicted position");
  v("frontend.velocity_registrations", fe.velocity_registrations,
    "a scan making at least this many skip factors measures the velocity: where every "
    "registration of a later one is degenerate (a corridor), its pose follows that velocity along "
    "the direction they leave free (0: never)");
  v("frontend.max_registration_turn_deg", fe.max_registration_turn_deg,
    "deg; a registration turning further from its initial guess slid into another minimum and is "
    "not used (180: no bound)");
  v("frontend.agreement_distance", fe.agreement_distance,
    "m; choosing between registrations of the window, what counts is how many skip factors put "
    "the scan within this ...");
  v("frontend.agreement_angle_deg", fe.agreement_angle_deg, "... and these deg of one another");
  auto& cm = c.correlative;
  v("correlative.resolution", cm.resolution,
    "m, finest cell of the correlative matcher's likelihood grid");
  v("correlative.sigma", cm.sigma, "m, spread of the likelihood around each target point");
  v("correlative.linear_window", cm.linear_window,
    "m, searched +-this in x and y around the prediction");
  v("correlative.angular_window_deg", cm.angular_window_deg,
    "deg, searched +-this around the prediction (180: every turn); a registration turning the "
    "prediction further is refused as implausible");
  v("correlative.min_angular_step_deg", cm.min_angular_step_deg,
    "deg; the angular step moves the scan's far points (90th percentile range) by one cell, within "
    "these bounds");
  v("correlative.max_angular_step_deg", cm.max_angular_step_deg, "deg");
  v("correlative.depth", cm.depth,
    "max-pooled grids for branch and bound: the coarsest cell is 2^(depth-1) fine cells");
  v("correlative.min_score", cm.min_score,
    "0..1, mean likelihood of the scan's points below which nothing matches");
  v("correlative.distinct_distance", cm.distinct_distance,
    "m; a pose this far from the best (or distinct_angle_deg turned) is a rival for the ambiguity "
    "test");
  v("correlative.distinct_angle_deg", cm.distinct_angle_deg, "deg");
  auto& l = c.loop;
  v("loop.enabled", l.enabled,
    "search for loop closures (keyframes are kept for the map and closures either way)");
  v("loop.keyframe_distance", l.keyframe_distance,
    "m moved since the last kept keyframe to keep a new one (for closures and the map)");
  v("loop.keyframe_angle_deg", l.keyframe_angle_deg, "deg turned, the same");
  v("loop.min_travel", l.min_travel,
    "m travelled between two keyframes before they may close a loop");
  v("loop.search_radius", l.search_radius,
    "m around the new keyframe's estimate searched for a kept keyframe linked to it, when "
    "odometry measured the motion");
  v("loop.scan_only_search_radius", l.scan_only_search_radius,
    "m, the same when the motion comes from the scans alone (one wrong wide-search step bends "
    "what follows by metres)");
  v("loop.radius_growth", l.radius_growth,
    "m of search radius per m between the two keyframes along the graph (kept keyframes in "
    "order and accepted closures): drift");
  v("loop.max_search_radius", l.max_search_radius, "m, the most the radius grows to");
  v("loop.angular_window_deg", l.angular_window_deg,
    "deg searched either side of the estimated relative rotation");
  v("loop.attempt_distance", l.attempt_distance,
    "m travelled between two searches for closures (bounds the work)");
  v("loop.settled_attempt_distance", l.settled_attempt_distance,
    "m to the next search after one whose every closure the estimate already agreed with "
    "(within the two below: a place mapped consistently); at most attempt_distance: off");
  v("loop.settled_translation", l.settled_translation,
    "m, a closure this close to the estimate agrees with it ...");
  v("loop.settled_rotation_deg", l.settled_rotation_deg, "... deg, and this close in rotation");
  v("loop.max_candidates", l.max_candidates, "candidates verified per search, nearest first");
  v("loop.submap_keyframes", l.submap_keyframes,
    "kept keyframes either side of a candidate rasterised into its submap");
  v("loop.min_score", l.min_score,
    "0..1, correlative score a closure needs (and a place closure's confirming keyframe)");
  v("loop.max_ambiguity", l.max_ambiguity,
    "a clearly different pose scoring above this share of the best: the closure is rejected");
  v("loop.min_inlier_ratio", l.min_inlier_ratio,
    "share of the scan's points GICP must match in the submap");
  v("loop.max_fitness", l.max_fitness, "m, GICP mean point-to-line distance a closure may have");
  v("loop.min_degeneracy", l.min_degeneracy,
    "0..1; a closure less constrained in some direction (a corridor) is rejected (a place "
    "closure: see loop.place_min_degeneracy)");
  v("loop.sigma_xy", l.sigma_xy, "m, sigma of a loop factor");
  v("loop.sigma_theta_deg", l.sigma_theta_deg, "deg, sigma of a loop factor");
  v("loop.place_search_every", l.place_search_every,
    "m travelled between place searches, when no kept keyframe is in reach: the newest is "
    "tried at kept places anywhere, those that look alike first (drift beyond any radius; 0: "
    "never)");
  v("loop.max_place_candidates", l.max_place_candidates,
    "places tried per place search (each a correlative search on a grid of its own)");
  v("loop.place_keyframes", l.place_keyframes,
    "kept keyframes before one whose points its place descriptor holds too");
  v("loop.place_rings", l.place_descriptor.rings,
    "rings of range in a kept keyframe's place descriptor (its points and those of the "
    "loop.place_keyframes kept before it, by range and bearing)");
  v("loop.place_sectors", l.place_descriptor.sectors,
    "sectors of bearing in it (the rotation a comparison tells is one sector)");
  v("loop.place_range", l.place_descriptor.range, "m, its outer ring; further points are left out");
  v("loop.alike_places", l.alike_places,
    "of those, the kept keyframes whose places look most like the newest's, tried first "
    "(loop.angular_window_deg around the rotation the descriptors tell)");
  v("loop.place_spacing", l.place_spacing,
    "m travelled between two places tried after those alike (in every rotation; when there "
    "are more, a different share each search)");
  v("loop.place_linear_window", l.place_linear_window, "m searched around each place");
  v("loop.place_resolution", l.place_resolution,
    "m, finest cell of a place's likelihood grid (coarser than correlative.resolution: the "
    "grids span the places' scans)");
  v("loop.place_min_score", l.place_min_score, "0..1, correlative score a place closure needs");
  v("loop.place_max_ambiguity", l.place_max_ambiguity,
    "the same as loop.max_ambiguity, for a place closure");
  v("loop.place_confirm_travel", l.place_confirm_travel,
    "m travelled before the newest to the kept keyframe whose own search at the place must "
    "confirm a place closure (one that matches the place nowhere: the next kept one back, up to "
    "twice this travel) ...");
  v("loop.place_confirm_distance", l.place_confirm_distance,
    "... m from where the closure and the path put it ...");
  v("loop.place_confirm_angle_deg", l.place_confirm_angle_deg, "... and deg");
  v("loop.place_min_degeneracy", l.place_min_degeneracy,
    "0..1; a place closure less constrained than loop.min_degeneracy but not than this keeps "
    "the directions it constrains (a corridor: its heading and side)");
  v("loop.place_max_turn_per_m", l.place_max_turn_per_m,
    "deg a place closure may turn the estimate per m between the two along the graph (at "
    "least loop.angular_window_deg) ...");
  v("loop.place_max_shift_share", l.place_max_shift_share,
    "... nor move it further than its turn's lever over that distance plus this share of it (a "
    "corridor's axis left out)");
  auto& gl = c.global;
  v("global.loop_kernel_width", gl.loop_kernel_width,
    "sigmas of a loop factor's error at which Dynamic Covariance Scaling starts to weigh it down");
  v("global.gnc_step", gl.gnc_step,
    "graduated non-convexity: the kernel narrows by this factor per stage, from one that "
    "admits every closure");
  v("global.stage_iterations", gl.stage_iterations, "Gauss-Newton iterations per stage");
  v("global.outlier_weight", gl.outlier_weight,
    "a closure weighed below this after the solve is counted as rejected by the back end");
  v("global.chain_sigma_xy", gl.chain_sigma_xy,
    "m; solves after closures run on the kept keyframes, linked in order by their relative "
    "estimates with this sigma ...");
  v("global.chain_sigma_xy_per_m", gl.chain_sigma_xy_per_m, "... plus this per m apart");
  v("global.chain_sigma_theta_deg", gl.chain_sigma_theta_deg, "deg, the same for rotation ...");
  v("global.chain_sigma_theta_per_rad", gl.chain_sigma_theta_per_rad,
    "... plus this per rad turned");
  v("global.weak_link_registrations", gl.weak_link_registrations,
    "a link over a keyframe registered against at most this many window keyframes, with no "
    "odometry, is weak ...");
  v("global.weak_link_scale", gl.weak_link_scale,
    "... and its sigmas are this many times larger: closures bend the path where the front "
    "end was unsure");
  v("global.background", gl.background,
    "verify loop closure candidates and solve after closures on threads of their own, so the "
    "per-scan pose does not wait for them: closures join the graph, and the poses move, "
    "global.background_lag later; false: at once");
  v("global.background_lag", gl.background_lag,
    "s of the scans' time: a background search or solve is taken in by the first scan this "
    "long after the one that started it, waited for there if still running, never before: the "
    "same result on any machine; 0: as soon as it ends, never waited for");
  v("solver.window_iterations", s.window_iterations,
    "Gauss-Newton iterations per scan in the fixed-lag window");
  v("solver.batch_iterations", s.batch_iterations,
    "Gauss-Newton iterations of the final whole-graph solve");
  v("solver.tolerance", s.tolerance, "m and rad; stop when every update is below this");
  auto& g2 = c.map;
  v("map.resolution", g2.resolution, "m per cell of the occupancy grid");
  v("map.hit_probability", g2.hit_probability, "P(occupied) a beam's end adds to its cell");
  v("map.miss_probability", g2.miss_probability, "P(occupied) a beam adds to the cells it passes");
  v("map.clamp", g2.clamp, "largest |log odds| of a cell, so the map can change its mind");
  v("map.no_return_range", g2.no_return_range,
    "m of free space traced along beams with no return (0 = none)");
  v("map.max_range", g2.max_range,
    "m; longer returns are traced as free up to here, without a hit");
  v("map.occupied_threshold", g2.occupied_threshold,
    "P above which a cell is occupied (map_server)");
  v("map.free_threshold", g2.free_threshold, "P below which a cell is free (map_server)");
  v("map.max_memory_mib", g2.max_memory_mib,
    "MiB the grid may take (4 bytes a cell); a scan that would grow it beyond is left out");
  auto& lo = c.localization;
  v("localization.submap_radius", lo.submap_radius,
    "m; saved keyframes within this of a scan's predicted pose ...");
  v("localization.submap_keyframes", lo.submap_keyframes,
    "... the nearest this many of them are its registration target");
  v("localization.max_fitness", lo.max_fitness,
    "m, GICP mean point-to-line distance beyond which a scan is not localized (a miss)");
  v("localization.min_inlier_ratio", lo.min_inlier_ratio,
    "share of the scan's points the registration must match (0..1)");
  v("localization.lost_after", lo.lost_after,
    "misses in a row after which tracking is lost and the whole map is searched");
  v("localization.search_resolution", lo.search_resolution,
    "m, finest cell of the whole map's likelihood grid (global localization)");
  v("localization.search_min_score", lo.search_min_score, "0..1, score a whole-map match needs");
  v("localization.search_max_ambiguity", lo.search_max_ambiguity,
    "a clearly different pose scoring above this share of the best: ambiguous, searched again "
    "(0..1)");
  v("localization.search_interval", lo.search_interval,
    "while lost, the whole map is searched with the first scan and then every this many scans "
    "(bounds the per-scan cost)");
  v("localization.search_hypotheses", lo.search_hypotheses,
    "an ambiguous search's best pose and rivals, at most this many, are followed ...");
  v("localization.hypothesis_scans", lo.hypothesis_scans,
    "... this many scans, each registered near it; one that fails is dropped");
  v("localization.hypothesis_margin", lo.hypothesis_margin,
    "of those that survive, the best is chosen when its share of the last scan unmatched is at "
    "most this share of the next one's (0..1)");
  v("localization.hypothesis_min_inliers", lo.hypothesis_min_inliers,
    "and it must match at least this share of its last scan ...");
  v("localization.hypothesis_max_fitness", lo.hypothesis_max_fitness,
    "... within this fitness (m)");
}

}  // namespace a1slam
