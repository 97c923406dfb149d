#include "a1slam/factor_policy.hpp"

#include <algorithm>
#include <cmath>

#include "a1slam/config.hpp"

namespace a1slam {

FactorPolicy::FactorPolicy(const SlamConfig& config)
    : factors_(config.factors),
      prior_(config.prior),
      motion_(config.motion),
      fixed_skip_information_(
          information_from_sigmas(config.factors.sigma_x, config.factors.sigma_y,
                                  config.factors.sigma_theta_deg * kRadPerDeg)) {}

RegistrationOutcome FactorPolicy::judge(const RegistrationResult& r) const {
  if (!r.ok()) return RegistrationOutcome::failed;
  if (r.degeneracy < factors_.min_degeneracy) return RegistrationOutcome::degenerate;
  if (r.fitness > factors_.max_fitness) return RegistrationOutcome::poor_fit;
  return RegistrationOutcome::factor;
}

std::size_t FactorPolicy::usable(const std::vector<RegistrationResult>& results) const {
  return static_cast<std::size_t>(std::count_if(
      results.begin(), results.end(),
      [this](const RegistrationResult& r) { return judge(r) == RegistrationOutcome::factor; }));
}

bool FactorPolicy::most_usable(const std::vector<RegistrationResult>& results) const {
  return 2 * usable(results) >= results.size();
}

Factor FactorPolicy::prior(std::size_t pose, const SE2& measured) const {
  return {FactorKind::prior, pose, pose, measured,
          information_from_sigmas(prior_.sigma_xy, prior_.sigma_xy,
                                  prior_.sigma_theta_deg * kRadPerDeg)};
}

Factor FactorPolicy::skip(std::size_t from, std::size_t to, const RegistrationResult& r) const {
  const Eigen::Matrix3d information = factors_.information == SkipInformation::gicp
                                          ? Eigen::Matrix3d(r.information * factors_.gicp_scale)
                                          : fixed_skip_information_;
  return {FactorKind::skip,     from, to, r.T_target_source, information, factors_.kernel,
          factors_.kernel_width};
}

Factor FactorPolicy::skip_beside_odometry(std::size_t from, std::size_t to,
                                          const RegistrationResult& r) const {
  Factor factor = skip(from, to, r);
  const bool degenerate = judge(r) == RegistrationOutcome::degenerate;
  if (!degenerate && r.degeneracy >= factors_.weak_degeneracy) return factor;
  const double kept = degenerate ? 0.0 : r.degeneracy / factors_.weak_degeneracy;
  factor.information = weakened_along(factor.information, r.least_constrained, kept);
  return factor;
}

Factor FactorPolicy::odometry(std::size_t from, std::size_t to, const SE2& step) const {
  const double sigma_xy = motion_.odometry_sigma_xy * std::max(step.translation().norm(), 0.01);
  const double sigma_theta =
      motion_.odometry_sigma_theta_deg * kRadPerDeg * std::abs(step.theta()) + 0.5 * kRadPerDeg;
  // Under the skip factors' kernel too: a wheel that slips is as much an outlier among the
  // window's registrations as a wrong registration is beside the odometry.
  return {FactorKind::odometry,
          from,
          to,
          step,
          information_from_sigmas(sigma_xy, sigma_xy, sigma_theta),
          factors_.kernel,
          factors_.kernel_width};
}

Factor FactorPolicy::motion(std::size_t from, std::size_t to, const SE2& predicted_step) const {
  return {FactorKind::motion, from, to, predicted_step,
          information_from_sigmas(motion_.fallback_sigma_xy, motion_.fallback_sigma_xy,
                                  motion_.fallback_sigma_theta_deg * kRadPerDeg)};
}

}  // namespace a1slam
