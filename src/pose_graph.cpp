#include "a1slam/pose_graph.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace a1slam {

const char* to_string(FactorKind kind) {
  switch (kind) {
    case FactorKind::prior:
      return "prior";
    case FactorKind::skip:
      return "skip";
    case FactorKind::odometry:
      return "odometry";
    case FactorKind::motion:
      return "motion";
    case FactorKind::loop:
      return "loop";
  }
  return "unknown";
}

Eigen::Vector3d Factor::error(const SE2& pose_i, const SE2& pose_j, Eigen::Matrix3d* d_i,
                              Eigen::Matrix3d* d_j) const {
  if (is_prior()) {
    if (d_i != nullptr) d_i->setIdentity();
    return {pose_i.x() - measurement.x(), pose_i.y() - measurement.y(),
            normalize_angle(pose_i.theta() - measurement.theta())};
  }
  SE2::between_jacobians(pose_i, pose_j, d_i, d_j);
  const SE2 relative = pose_i.between(pose_j);
  return {relative.x() - measurement.x(), relative.y() - measurement.y(),
          normalize_angle(relative.theta() - measurement.theta())};
}

Eigen::Matrix3d information_from_sigmas(double sigma_x, double sigma_y, double sigma_theta) {
  if (!(sigma_x > 0.0) || !(sigma_y > 0.0) || !(sigma_theta > 0.0)) {
    throw std::invalid_argument("information_from_sigmas: sigmas must be positive");
  }
  return Eigen::Vector3d(1.0 / (sigma_x * sigma_x), 1.0 / (sigma_y * sigma_y),
                         1.0 / (sigma_theta * sigma_theta))
      .asDiagonal();
}

Eigen::Matrix3d weakened_along(const Eigen::Matrix3d& information, const Eigen::Vector3d& free,
                               double kept) {
  const Eigen::Matrix3d projection = Eigen::Matrix3d::Identity() - free * free.transpose();
  return projection * information * projection +
         kept * free.dot(information * free) * free * free.transpose();
}

std::size_t PoseGraph::add_pose(double time, const SE2& initial, bool keyframe) {
  if (!initial.is_finite()) throw std::invalid_argument("PoseGraph::add_pose: non-finite pose");
  poses_.push_back(initial);
  times_.push_back(time);
  keyframe_.push_back(keyframe ? 1 : 0);
  adjacency_.emplace_back();
  return poses_.size() - 1;
}

std::size_t PoseGraph::add_factor(const Factor& factor) {
  if (factor.from >= poses_.size() || factor.to >= poses_.size()) {
    throw std::invalid_argument("PoseGraph::add_factor: unknown pose " +
                                std::to_string(std::max(factor.from, factor.to)));
  }
  if (!factor.measurement.is_finite() || !factor.information.allFinite()) {
    throw std::invalid_argument("PoseGraph::add_factor: non-finite measurement or information");
  }
  factors_.push_back(factor);
  const std::size_t id = factors_.size() - 1;
  adjacency_[factor.from].push_back(id);
  if (factor.to != factor.from) adjacency_[factor.to].push_back(id);
  return id;
}

void PoseGraph::remove_factors_from(std::size_t first) {
  while (factors_.size() > first) {
    const Factor& f = factors_.back();
    // The newest factor is the newest entry of each of its poses' lists.
    adjacency_[f.from].pop_back();
    if (f.to != f.from) adjacency_[f.to].pop_back();
    factors_.pop_back();
  }
}

void PoseGraph::set_kernel(std::size_t factor, RobustKernel kernel, double width) {
  factors_.at(factor).kernel = kernel;
  factors_[factor].kernel_width = width;
}

double PoseGraph::cost() const {
  double total = 0.0;
  for (const auto& f : factors_) {
    const Eigen::Vector3d e = f.error(poses_[f.from], poses_[f.to]);
    total += 0.5 * robust_cost(f.kernel, f.kernel_width, e.dot(f.information * e));
  }
  return total;
}

Eigen::Matrix3d PoseGraph::conditional_information(std::size_t i) const {
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (std::size_t id : adjacency_[i]) {
    const Factor& f = factors_[id];
    Eigen::Matrix3d d_i, d_j;
    const Eigen::Vector3d e = f.error(poses_[f.from], poses_[f.to], &d_i, &d_j);
    const Eigen::Matrix3d omega =
        robust_weight(f.kernel, f.kernel_width, e.dot(f.information * e)) * f.information;
    const Eigen::Matrix3d& d = f.from == i ? d_i : d_j;
    h += d.transpose() * omega * d;
  }
  return h;
}

}  // namespace a1slam
