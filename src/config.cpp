#include "a1slam/config.hpp"

#include <cmath>
#include <stdexcept>

#include "settings_check.hpp"

namespace a1slam {

using settings_check::non_negative;
using settings_check::positive;
using settings_check::require;

void SlamConfig::validate() const {
  require(threads >= 1 && threads <= 256, "threads", "must be between 1 and 256");
  require(non_negative(preprocess.range_min), "preprocess.range_min", "must be >= 0");
  require(preprocess.range_max > preprocess.range_min, "preprocess.range_max",
          "must be above range_min");
  require(non_negative(preprocess.voxel_size), "preprocess.voxel_size", "must be >= 0");
  require(preprocess.covariance_neighbors >= 3 && preprocess.covariance_neighbors <= 127,
          "preprocess.covariance_neighbors", "must be between 3 and 127");
  require(positive(preprocess.neighbor_radius), "preprocess.neighbor_radius", "must be > 0");
  require(non_negative(preprocess.neighbor_spacings), "preprocess.neighbor_spacings",
          "must be >= 0");
  require(positive(preprocess.covariance_epsilon) && preprocess.covariance_epsilon < 1.0,
          "preprocess.covariance_epsilon", "must be in (0, 1)");
  require(positive(gicp.max_correspondence_distance), "gicp.max_correspondence_distance",
          "must be > 0");
  require(non_negative(gicp.coarse_correspondence_distance), "gicp.coarse_correspondence_distance",
          "must be >= 0");
  require(gicp.max_iterations >= 1, "gicp.max_iterations", "must be >= 1");
  require(positive(gicp.translation_tolerance), "gicp.translation_tolerance", "must be > 0");
  require(positive(gicp.rotation_tolerance), "gicp.rotation_tolerance", "must be > 0");
  require(positive(gicp.kernel_width), "gicp.kernel_width", "must be > 0");
  require(gicp.min_points >= 3, "gicp.min_points", "must be >= 3");
  require(gicp.min_inlier_ratio >= 0.0 && gicp.min_inlier_ratio <= 1.0, "gicp.min_inlier_ratio",
          "must be in [0, 1]");
  require(window.size >= 1 && window.size <= 1000, "window.size", "must be between 1 and 1000");
  require(non_negative(window.keyframe_distance), "window.keyframe_distance", "must be >= 0");
  require(non_negative(window.keyframe_angle), "window.keyframe_angle", "must be >= 0");
  require(non_negative(window.still_distance), "window.still_distance", "must be >= 0");
  require(non_negative(window.still_angle_deg), "window.still_angle_deg", "must be >= 0");
  require(positive(factors.sigma_x), "factors.sigma_x", "must be > 0");
  require(positive(factors.sigma_y), "factors.sigma_y", "must be > 0");
  require(positive(factors.sigma_theta_deg), "factors.sigma_theta_deg", "must be > 0");
  require(positive(factors.gicp_scale), "factors.gicp_scale", "must be > 0");
  require(factors.min_degeneracy >= 0.0 && factors.min_degeneracy < 1.0, "factors.min_degeneracy",
          "must be in [0, 1)");
  require(factors.weak_degeneracy >= 0.0 && factors.weak_degeneracy <= 1.0,
          "factors.weak_degeneracy", "must be in [0, 1]");
  require(positive(factors.max_fitness), "factors.max_fitness", "must be > 0");
  require(positive(factors.kernel_width), "factors.kernel_width", "must be > 0");
  // 1e7 m holds any map coordinates (UTM northings included); beyond is a typo or garbage.
  require(std::abs(prior.x) <= 1e7 && std::abs(prior.y) <= 1e7, "prior.x and prior.y",
          "(--initial-pose) must be finite and within 1e7 m");
  require(std::abs(prior.theta_deg) <= 360.0, "prior.theta_deg",
          "(--initial-pose) must be within +-360 deg");
  require(positive(prior.sigma_xy), "prior.sigma_xy", "must be > 0");
  require(positive(prior.sigma_theta_deg), "prior.sigma_theta_deg", "must be > 0");
  require(positive(motion.odometry_sigma_xy), "motion.odometry_sigma_xy", "must be > 0");
  require(positive(motion.odometry_sigma_theta_deg), "motion.odometry_sigma_theta_deg",
          "must be > 0");
  require(positive(motion.odometry_search_xy), "motion.odometry_search_xy", "must be > 0");
  require(positive(motion.odometry_search_deg), "motion.odometry_search_deg", "must be > 0");
  require(non_negative(motion.odometry_search_share), "motion.odometry_search_share",
          "must be >= 0");
  require(positive(motion.odometry_max_speed), "motion.odometry_max_speed", "must be > 0");
  require(positive(motion.odometry_max_turn_rate_deg), "motion.odometry_max_turn_rate_deg",
          "must be > 0");
  require(positive(motion.max_gap), "motion.max_gap", "must be > 0");
  require(positive(motion.max_gap_periods), "motion.max_gap_periods", "must be > 0");
  require(positive(motion.velocity_span), "motion.velocity_span", "must be > 0");
  require(motion.velocity_agreement >= 0.0, "motion.velocity_agreement", "must be >= 0");
  require(positive(motion.redeskew_threshold), "motion.redeskew_threshold", "must be > 0");
  require(positive(motion.recovery_yaw_step_deg), "motion.recovery_yaw_step_deg", "must be > 0");
  require(motion.recovery_yaw_steps >= 0 && motion.recovery_yaw_steps <= 30,
          "motion.recovery_yaw_steps", "must be between 0 and 30");
  require(positive(motion.turn_rate_step), "motion.turn_rate_step", "must be > 0");
  require(motion.turn_rate_steps >= 0 && motion.turn_rate_steps <= 10, "motion.turn_rate_steps",
          "must be between 0 and 10");
  require(positive(motion.fallback_sigma_xy), "motion.fallback_sigma_xy", "must be > 0");
  require(positive(motion.fallback_sigma_theta_deg), "motion.fallback_sigma_theta_deg",
          "must be > 0");
  require(positive(frontend.trusted_correction), "frontend.trusted_correction", "must be > 0");
  require(positive(frontend.trusted_correction_deg), "frontend.trusted_correction_deg",
          "must be > 0");
  require(frontend.max_ambiguity > 0.0 && frontend.max_ambiguity <= 1.0, "frontend.max_ambiguity",
          "must be in (0, 1]");
  require(frontend.submap_keyframes >= 1, "frontend.submap_keyframes", "must be >= 1");
  require(frontend.target_gap_fill >= 0.0 && frontend.target_gap_fill <= 10.0,
          "frontend.target_gap_fill", "must be between 0 and 10");
  require(frontend.normal_balance_weight >= 1 && frontend.normal_balance_weight <= 16,
          "frontend.normal_balance_weight", "must be between 1 and 16");
  require(frontend.normal_balance_share >= 0.0 && frontend.normal_balance_share <= 1.0,
          "frontend.normal_balance_share", "must be in [0, 1]");
  require(frontend.velocity_registrations >= 0, "frontend.velocity_registrations", "must be >= 0");
  require(positive(frontend.max_registration_turn_deg), "frontend.max_registration_turn_deg",
          "must be > 0");
  require(positive(frontend.agreement_distance), "frontend.agreement_distance", "must be > 0");
  require(positive(frontend.agreement_angle_deg), "frontend.agreement_angle_deg", "must be > 0");
  // The front end's searches: the correlative settings with its costs (checked there).
  a1slam::validate(frontend.search_settings(correlative));
  a1slam::validate(loop);
  a1slam::validate(global);
  a1slam::validate(localization);
  require(solver.window_iterations >= 1, "solver.window_iterations", "must be >= 1");
  require(solver.batch_iterations >= 0, "solver.batch_iterations", "must be >= 0");
  require(positive(solver.tolerance), "solver.tolerance", "must be > 0");
  const auto probability = [](double p) { return std::isfinite(p) && p > 0.0 && p < 1.0; };
  require(positive(map.resolution) && map.resolution >= 0.001, "map.resolution",
          "must be at least 0.001");
  require(probability(map.hit_probability) && map.hit_probability > 0.5, "map.hit_probability",
          "must be in (0.5, 1)");
  require(probability(map.miss_probability) && map.miss_probability < 0.5, "map.miss_probability",
          "must be in (0, 0.5)");
  require(positive(map.clamp), "map.clamp", "must be > 0");
  require(non_negative(map.no_return_range), "map.no_return_range", "must be >= 0");
  require(positive(map.max_range), "map.max_range", "must be > 0");
  require(probability(map.occupied_threshold), "map.occupied_threshold", "must be in (0, 1)");
  require(probability(map.free_threshold) && map.free_threshold < map.occupied_threshold,
          "map.free_threshold", "must be in (0, occupied_threshold)");
  require(positive(map.max_memory_mib), "map.max_memory_mib", "must be > 0");
}

std::string to_string(SkipInformation information) {
  return information == SkipInformation::gicp ? "gicp" : "fixed";
}

void parse_setting(const std::string& name, SkipInformation* value) {
  if (name == "fixed")
    *value = SkipInformation::fixed;
  else if (name == "gicp")
    *value = SkipInformation::gicp;
  else
    throw std::invalid_argument("'" + name + "' is not one of fixed, gicp");
}

void parse_setting(const std::string& name, RobustKernel* value) {
  *value = robust_kernel_from_string(name);
}

}  // namespace a1slam
