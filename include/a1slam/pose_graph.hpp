// pose_graph.hpp — SE(2) poses and the factors between them: a prior, skip factors from scan
// registration, odometry, motion-model and loop factors. The graph deletes only its newest
// factors (those of a scan that turned out to stand still), so factor ids never change.
//
// A relative factor i → j measures T_i_j = T_i⁻¹ T_j. Its error is
//   e = [R_iᵀ (t_j − t_i) − t_ij,  wrap(θ_j − θ_i − θ_ij)]
// (translation in frame i, then angle), the parameterisation of the GICP information, so a
// registration's information can be used as it is. A prior on pose i has e = [t_i − t, wrap(θ_i −
// θ)].
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "a1slam/robust_kernel.hpp"
#include "a1slam/se2.hpp"

namespace a1slam {

enum class FactorKind : std::uint8_t { prior, skip, odometry, motion, loop };
const char* to_string(FactorKind kind);

struct Factor {
  FactorKind kind = FactorKind::skip;
  std::size_t from = 0;  ///< pose i (the only pose of a prior)
  std::size_t to = 0;    ///< pose j (equal to `from` for a prior)
  SE2 measurement;       ///< T_i_j, or the prior's pose
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();  ///< over e, order (x, y, θ)
  RobustKernel kernel = RobustKernel::none;
  double kernel_width = 1.0;  ///< in units of √(eᵀ Ω e)

  bool is_prior() const { return kind == FactorKind::prior; }
  /// The error e for the given poses, with its Jacobians with respect to (x, y, θ) of pose i
  /// and pose j (d_j unused for a prior).
  Eigen::Vector3d error(const SE2& pose_i, const SE2& pose_j, Eigen::Matrix3d* d_i = nullptr,
                        Eigen::Matrix3d* d_j = nullptr) const;
};

/// Information of independent sigmas (m, m, rad).
Eigen::Matrix3d information_from_sigmas(double sigma_x, double sigma_y, double sigma_theta);

/// `information` with only `kept` (0..1) of what it holds along the unit direction `free` over
/// (x, y, θ), the rest unchanged: a measurement that barely constrains that direction (a
/// corridor's axis) weighs there as little.
Eigen::Matrix3d weakened_along(const Eigen::Matrix3d& information, const Eigen::Vector3d& free,
                               double kept);

class PoseGraph {
 public:
  /// Adds a pose at `time` (s); `keyframe` poses may anchor later window solves.
  std::size_t add_pose(double time, const SE2& initial, bool keyframe);
  /// Adds a factor; throws std::invalid_argument for unknown poses or non-finite values.
  std::size_t add_factor(const Factor& factor);
  void set_keyframe(std::size_t pose, bool keyframe) { keyframe_[pose] = keyframe; }
  /// Removes the factors from id `first` on (the newest ones).
  void remove_factors_from(std::size_t first);
  /// Changes a factor's robust kernel (graduated non-convexity widens and narrows it).
  void set_kernel(std::size_t factor, RobustKernel kernel, double width);

  std::size_t size() const { return poses_.size(); }
  const SE2& pose(std::size_t i) const { return poses_[i]; }
  void set_pose(std::size_t i, const SE2& pose) { poses_[i] = pose; }
  double time(std::size_t i) const { return times_[i]; }
  bool keyframe(std::size_t i) const { return keyframe_[i] != 0; }
  const std::vector<Factor>& factors() const { return factors_; }
  /// Indices of the factors that touch pose i.
  const std::vector<std::size_t>& factors_of(std::size_t i) const { return adjacency_[i]; }
  /// Total cost ½ Σ ρ(eᵀ Ω e) over all factors.
  double cost() const;
  /// Information of pose i over (x, y, θ) in the world frame with every other pose held
  /// fixed: Σ Jᵢᵀ Ω Jᵢ over its factors. Its inverse is a conditional covariance, a lower bound
  /// on the true (marginal) one.
  Eigen::Matrix3d conditional_information(std::size_t i) const;

 private:
  std::vector<SE2> poses_;
  std::vector<double> times_;
  std::vector<std::uint8_t> keyframe_;
  std::vector<Factor> factors_;
  std::vector<std::vector<std::size_t>> adjacency_;
};

}  // namespace a1slam
