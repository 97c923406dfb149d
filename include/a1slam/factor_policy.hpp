// factor_policy.hpp — which registrations become factors, and with what information: skip
// factors from good registrations, odometry factors from odometry increments, a loose
// motion-model factor when nothing registered, the prior on the first pose.
#pragma once

#include <cstdint>

#include "a1slam/gicp.hpp"
#include "a1slam/motion_model.hpp"
#include "a1slam/pose_graph.hpp"

namespace a1slam {

/// Which information a skip factor carries.
enum class SkipInformation : std::uint8_t {
  fixed,  ///< factors.sigma_x, sigma_y, sigma_theta_deg
  gicp,   ///< the registration's information × factors.gicp_scale
};

/// How registrations become skip factors.
struct FactorSettings {
  /// What a registration measured, not one sigma for all: how well its far walls hold the
  /// rotation, how little a corridor holds its length. Against fixed sigmas, from the scans
  /// alone, medians over five voxel sizes (tools/carmen_perturbed.sh): edmonton 1.39 -> 0.81 m
  /// APE, intel 0.26 -> 0.22, aces 0.30 -> 0.28, fhw 0.56 -> 0.68; with odometry intel-rawodom
  /// 0.113 -> 0.096, intel-noisyodom 0.097 -> 0.078.
  SkipInformation information = SkipInformation::gicp;
  double sigma_x = 0.01;         ///< m, fixed sigma along x of the target keyframe
  double sigma_y = 0.01;         ///< m, fixed sigma along y
  double sigma_theta_deg = 1.0;  ///< deg, fixed sigma of the rotation
  /// Scale from GICP information (the Hessian of its cost, covariances regularised to
  /// (1, preprocess.covariance_epsilon)) to 1/m²: 1 takes it as it is, on the real 180-beam
  /// logs a median of about the fixed sigmas' weight for translation and a fifth of a degree
  /// for rotation. 1e-4 made every skip factor a hundredth of a loop factor: aces 0.46 m,
  /// fhw 1.04 m APE at the default voxel size.
  double gicp_scale = 1.0;
  double min_degeneracy = 0.01;  ///< registrations less constrained than this add no factor
  /// Beside odometry, a registration constrained less than this in some direction weighs
  /// there only degeneracy / weak_degeneracy of its information: along a corridor whose scans
  /// barely tell, twelve factors each sure of a centimetre (the fixed sigmas) overrule the
  /// odometry that does (0: only degenerate registrations are loosened, to nothing).
  double weak_degeneracy = 0.2;
  /// m, mean distance of the source points to their target lines above which a registration
  /// adds no factor (real 180-beam logs: 0.01-0.04 m when right)
  double max_fitness = 0.05;
  /// On skip and odometry factors: where one of the window's registrations (or the odometry)
  /// is wrong, the others outvote it instead of being bent by it. Without a kernel, a wrong
  /// registration of acapulco's scan 311 turned pose 305 by 17° against its six agreeing
  /// factors. From scans alone, bad pairs on intel 11.2 -> 5.9 %, fhw 22.2 -> 15.6 %,
  /// acapulco 17.6 -> 14.0 %; with odometry aces-noisyodom 0.123 -> 0.107 m APE. Huber (its
  /// pull never fades) let the outliers bend loops closed later: intel 10.9 m.
  RobustKernel kernel = RobustKernel::cauchy;
  double kernel_width = 3.0;  ///< of that kernel, in sigmas
};

/// What became of one registration.
enum class RegistrationOutcome : std::uint8_t {
  factor,      ///< made a skip factor
  failed,      ///< did not register (see its status)
  degenerate,  ///< registered but left a direction unconstrained (factors.min_degeneracy)
  poor_fit,    ///< registered with a mean correspondence distance above factors.max_fitness
};

struct SlamConfig;

class FactorPolicy {
 public:
  explicit FactorPolicy(const SlamConfig& config);

  RegistrationOutcome judge(const RegistrationResult& r) const;
  /// How many of `results` make skip factors.
  std::size_t usable(const std::vector<RegistrationResult>& results) const;
  /// Whether at least half of `results` make skip factors.
  bool most_usable(const std::vector<RegistrationResult>& results) const;

  /// Holds the first pose where the prior says.
  Factor prior(std::size_t pose, const SE2& measured) const;
  /// From a registration of pose `to`'s scan onto keyframe `from` that judge() accepts.
  Factor skip(std::size_t from, std::size_t to, const RegistrationResult& r) const;
  /// Beside an odometry factor: skip()'s factor with its information along the direction
  /// the scans constrain least scaled by how well they do (factors.weak_degeneracy): none for
  /// a degenerate registration, so odometry holds what the scans leave free.
  Factor skip_beside_odometry(std::size_t from, std::size_t to, const RegistrationResult& r) const;
  /// From the odometry increment between consecutive poses; its sigma grows with the step.
  Factor odometry(std::size_t from, std::size_t to, const SE2& step) const;
  /// Loosely holds a pose that nothing registered to the motion model's prediction.
  Factor motion(std::size_t from, std::size_t to, const SE2& predicted_step) const;

 private:
  FactorSettings factors_;
  PriorSettings prior_;
  MotionSettings motion_;
  Eigen::Matrix3d fixed_skip_information_;
};

}  // namespace a1slam
