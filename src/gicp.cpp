#include "a1slam/gicp.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>

namespace a1slam {

namespace {

// Normal equations of one linearisation, summed over fixed chunks of points and then over
// chunks in order, so the sum does not depend on the thread count.
struct Normal {
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double distance_sum = 0.0;
  double radius_sq_sum = 0.0;
  std::size_t inliers = 0;
  void add(const Normal& o) {
    h += o.h;
    b += o.b;
    distance_sum += o.distance_sum;
    radius_sq_sum += o.radius_sq_sum;
    inliers += o.inliers;
  }
};

constexpr std::size_t kChunk = 256;

double robust_weight(RobustKernel kernel, double width, double mahalanobis_sq) {
  switch (kernel) {
    case RobustKernel::huber: {
      const double e = std::sqrt(mahalanobis_sq);
      return e <= width ? 1.0 : width / e;
    }
    case RobustKernel::cauchy:
      return 1.0 / (1.0 + mahalanobis_sq / (width * width));
    case RobustKernel::none:
      break;
  }
  return 1.0;
}

// GICP linearisation (Segal et al. eq. 2 in 2D): residual r = q − (R p + t), weight
// W = (C_q + R C_p Rᵀ)⁻¹, Jacobian J = −[I, (R p)⊥] over (x, y, θ).
Normal linearize_range(const PreparedScan& target, const PreparedScan& source, const SE2& pose,
                       double max_distance, const GicpSettings& s, std::size_t begin, std::size_t end) {
  Normal n;
  const Eigen::Matrix2d rot = pose.rotation();
  for (std::size_t i = begin; i < end; ++i) {
    const Eigen::Vector2d rp = rot * source.points[i];
    const Eigen::Vector2d q = rp + pose.translation();
    const auto j = target.nearest(q, max_distance);
    if (!j) continue;
    const Eigen::Vector2d r = target.points[*j] - q;
    const Eigen::Matrix2d w = (target.covariances[*j] + rot * source.covariances[i] * rot.transpose()).inverse();
    Eigen::Matrix<double, 2, 3> jac;
    jac << -1.0, 0.0, rp.y(), 0.0, -1.0, -rp.x();
    const double weight = robust_weight(s.kernel, s.kernel_width, r.dot(w * r));
    const Eigen::Matrix<double, 3, 2> jtw = weight * jac.transpose() * w;
    n.h += jtw * jac;
    n.b += jtw * r;
    n.distance_sum += r.norm();
    n.radius_sq_sum += rp.squaredNorm();
    ++n.inliers;
  }
  return n;
}

Normal linearize(const PreparedScan& target, const PreparedScan& source, const SE2& pose,
                 double max_distance, const GicpSettings& s, const Parallel* parallel) {
  const std::size_t chunks = (source.size() + kChunk - 1) / kChunk;
  std::vector<Normal> partial(chunks);
  const auto work = [&](std::size_t c) {
    partial[c] = linearize_range(target, source, pose, max_distance, s, c * kChunk,
                                 std::min(source.size(), (c + 1) * kChunk));
  };
  if (parallel != nullptr) {
    parallel->for_each(chunks, work);
  } else {
    for (std::size_t c = 0; c < chunks; ++c) work(c);
  }
  Normal total;
  for (const auto& p : partial) total.add(p);
  return total;
}

void fill_quality(const Normal& n, std::size_t source_points, RegistrationResult* r) {
  r->inliers = n.inliers;
  r->inlier_ratio = source_points > 0 ? static_cast<double>(n.inliers) / static_cast<double>(source_points) : 0.0;
  r->fitness = n.inliers > 0 ? n.distance_sum / static_cast<double>(n.inliers) : 0.0;
  r->information = n.h;
  if (n.inliers == 0) return;
  const double radius = std::sqrt(n.radius_sq_sum / static_cast<double>(n.inliers));
  const Eigen::Vector3d scale(1.0, 1.0, 1.0 / std::max(radius, 1e-3));
  const Eigen::Matrix3d scaled = scale.asDiagonal() * n.h * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scaled, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d ev = eig.eigenvalues();
  r->min_eigenvalue = ev(0);
  r->degeneracy = ev(2) > 0.0 ? std::max(ev(0), 0.0) / ev(2) : 0.0;
}

// One Gauss-Newton stage at a fixed correspondence radius.
bool solve_stage(const PreparedScan& target, const PreparedScan& source, double max_distance,
                 const GicpSettings& s, const Parallel* parallel, SE2* pose, int* iterations) {
  for (int it = 0; it < s.max_iterations; ++it) {
    ++*iterations;
    const Normal n = linearize(target, source, *pose, max_distance, s, parallel);
    if (n.inliers < 3) return false;
    const Eigen::Vector3d delta = n.h.ldlt().solve(-n.b);
    if (!delta.allFinite()) return false;
    *pose = SE2(pose->x() + delta.x(), pose->y() + delta.y(), pose->theta() + delta.z());
    if (delta.head<2>().norm() < s.translation_tolerance && std::abs(delta.z()) < s.rotation_tolerance) {
      return true;
    }
  }
  return false;
}

RegistrationResult register_impl(const PreparedScan& target, const PreparedScan& source, const SE2& guess,
                                 const GicpSettings& s, const Parallel* parallel) {
  if (!(s.max_correspondence_distance > 0.0) || s.coarse_correspondence_distance < 0.0 || s.max_iterations < 1) {
    throw std::invalid_argument("GicpSettings: correspondence distances must be positive and max_iterations >= 1");
  }
  RegistrationResult result;
  result.T_target_source = guess;
  if (!guess.is_finite()) {
    result.status = RegistrationStatus::non_finite;
    return result;
  }
  if (target.size() < s.min_points || source.size() < s.min_points || !target.index) {
    result.status = RegistrationStatus::too_few_points;
    return result;
  }
  SE2 pose = guess;
  if (s.coarse_correspondence_distance > s.max_correspondence_distance) {
    solve_stage(target, source, s.coarse_correspondence_distance, s, parallel, &pose, &result.iterations);
  }
  result.converged = solve_stage(target, source, s.max_correspondence_distance, s, parallel, &pose, &result.iterations);
  result.T_target_source = pose;
  fill_quality(linearize(target, source, pose, s.max_correspondence_distance, s, parallel), source.size(), &result);
  if (!pose.is_finite() || !result.information.allFinite()) {
    result.status = RegistrationStatus::non_finite;
  } else if (result.inlier_ratio < s.min_inlier_ratio) {
    result.status = RegistrationStatus::too_few_correspondences;
  } else if (!result.converged) {
    result.status = RegistrationStatus::not_converged;
  } else {
    result.status = RegistrationStatus::ok;
  }
  return result;
}

}  // namespace

std::string to_string(RegistrationStatus status) {
  switch (status) {
    case RegistrationStatus::ok: return "ok";
    case RegistrationStatus::too_few_points: return "too_few_points";
    case RegistrationStatus::too_few_correspondences: return "too_few_correspondences";
    case RegistrationStatus::not_converged: return "not_converged";
    case RegistrationStatus::non_finite: return "non_finite";
  }
  return "unknown";
}

RegistrationResult register_scans(const PreparedScan& target, const PreparedScan& source, const SE2& guess,
                                  const GicpSettings& settings) {
  if (settings.threads <= 1) return register_impl(target, source, guess, settings, nullptr);
  const Parallel parallel(settings.threads);
  return register_impl(target, source, guess, settings, &parallel);
}

std::vector<RegistrationResult> register_many(const std::vector<const PreparedScan*>& targets,
                                              const PreparedScan& source, const std::vector<SE2>& guesses,
                                              const GicpSettings& settings, const Parallel& parallel) {
  if (targets.size() != guesses.size()) {
    throw std::invalid_argument("register_many: one guess per target needed");
  }
  std::vector<RegistrationResult> results(targets.size());
  parallel.for_each(targets.size(), [&](std::size_t i) {
    results[i] = register_impl(*targets[i], source, guesses[i], settings, nullptr);
  });
  return results;
}

}  // namespace a1slam
