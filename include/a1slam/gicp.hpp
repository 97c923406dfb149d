// gicp.hpp — 2D Generalized-ICP (Segal et al. 2009, line-to-line in the plane) between two
// prepared scans. Pure: (target, source, initial guess, settings) → result, no state, so
// many registrations can run at once.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "a1slam/parallel.hpp"
#include "a1slam/preprocess.hpp"
#include "a1slam/robust_kernel.hpp"
#include "a1slam/se2.hpp"

namespace a1slam {

struct GicpSettings {
  double max_correspondence_distance = 0.2;     ///< m, final search radius for correspondences
  double coarse_correspondence_distance = 0.6;  ///< m, radius of a first coarse stage; 0 = none
  int max_iterations = 30;                      ///< per stage
  double translation_tolerance = 1e-3;          ///< m; converged when an update is below both ...
  double rotation_tolerance = 1e-3;  ///< rad; ... tolerances (or the pose cycles within them)
  RobustKernel kernel = RobustKernel::cauchy;
  double kernel_width = 1.0;  ///< in Mahalanobis units (√(rᵀ W r)) of the regularised covariances
  std::size_t min_points = 20;    ///< fewer points in either scan: too_few_points
  double min_inlier_ratio = 0.3;  ///< fewer source points with a correspondence: failure
};

enum class RegistrationStatus {
  ok,
  too_few_points,
  too_few_correspondences,
  not_converged,
  non_finite,
  /// Registered, but further from the prediction than odometry errs or the wide search looks,
  /// or turned further from its guess than GICP's basin reaches (the front end's verdicts:
  /// motion.odometry_search_*, correlative.angular_window_deg,
  /// frontend.max_registration_turn_deg): not used.
  implausible
};
std::string to_string(RegistrationStatus status);

struct RegistrationResult {
  SE2 T_target_source;  ///< the source scan's pose in the target scan's frame
  RegistrationStatus status = RegistrationStatus::too_few_points;
  bool converged = false;
  int iterations = 0;
  std::size_t inliers = 0;    ///< source points with a correspondence at the solution
  double inlier_ratio = 0.0;  ///< inliers / source points
  double fitness = 0.0;  ///< m, mean distance of inlier source points to their target point's line
  /// Information (GICP Hessian at the solution) over (x, y, θ) of T_target_source, with x, y
  /// perturbed additively in the target frame; in the regularised covariances' units.
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  /// Smallest / largest eigenvalue of the information with θ scaled by the points' RMS
  /// radius: near 0 when a direction is unconstrained (corridor), up to 1.
  double degeneracy = 0.0;
  double min_eigenvalue = 0.0;  ///< smallest eigenvalue of that scaled information
  /// Unit direction over (x, y, θ) of that smallest eigenvalue, unscaled: what the scans
  /// leave unconstrained (a corridor's axis) when the registration is degenerate.
  Eigen::Vector3d least_constrained = Eigen::Vector3d::Zero();
  /// The source's sweep twist (body velocity and turn rate during the sweep, the motion it
  /// was deskewed with) as three more unknowns at the solution: their Hessian block with
  /// (x, y, θ) (pose rows), their own block and their gradient, in the information's units.
  /// A point seen τ into the sweep moves τ·(δv + δω × p) when the twist is off by (δv, δω).
  Eigen::Matrix3d sweep_coupling = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d sweep_information = Eigen::Matrix3d::Zero();
  Eigen::Vector3d sweep_gradient = Eigen::Vector3d::Zero();

  bool ok() const { return status == RegistrationStatus::ok; }
};

/// Registers `source` onto `target` starting from `guess` = T_target_source, splitting the
/// points over `parallel`'s threads when given (same result as serial). Throws
/// std::invalid_argument only on misuse (non-positive distances or iteration counts); bad
/// data comes back as a status.
RegistrationResult register_scans(const PreparedScan& target, const PreparedScan& source,
                                  const SE2& guess, const GicpSettings& settings,
                                  const Parallel* parallel = nullptr);

/// How far (m/s, m/s, rad/s) the twist a source was deskewed with is off, as its registrations
/// `results` (of one source onto several targets, each at its solution) agree to first order,
/// each pose free to follow, damped (Levenberg-Marquardt) by `damping` times the mean
/// eigenvalue of their information on it; nullopt when they cannot tell (no beam times).
std::optional<Eigen::Vector3d> sweep_twist_correction(
    const std::vector<const RegistrationResult*>& results, double damping = 0.0);
/// The first-order step of a registration's pose (x, y additive in the target frame, θ) when
/// its source is deskewed with its twist moved by `correction`.
Eigen::Vector3d pose_step_for_sweep(const RegistrationResult& result,
                                    const Eigen::Vector3d& correction);

/// Registers one source against many targets (guess i for target i) on `parallel`'s threads;
/// results are in target order and do not depend on the thread count.
std::vector<RegistrationResult> register_many(const std::vector<const PreparedScan*>& targets,
                                              const PreparedScan& source,
                                              const std::vector<SE2>& guesses,
                                              const GicpSettings& settings,
                                              const Parallel& parallel);

}  // namespace a1slam
