#include "a1slam/gicp.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdint>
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
  // The pose's terms weighed by each point's time in the sweep (τ, τ², τ): the source sweep's
  // twist as three more unknowns, before turning into the source's frame (fill_sweep_terms).
  Eigen::Matrix3d h_tau = Eigen::Matrix3d::Zero(), h_tau_sq = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b_tau = Eigen::Vector3d::Zero();
  void add(const Normal& o) {
    h += o.h;
    b += o.b;
    h_tau += o.h_tau;
    h_tau_sq += o.h_tau_sq;
    b_tau += o.b_tau;
    distance_sum += o.distance_sum;
    radius_sq_sum += o.radius_sq_sum;
    inliers += o.inliers;
  }
};

constexpr std::size_t kChunk = 256;

// How correspondences are found: afresh (from the bearing table, else the KD-tree), or by a
// walk along the target's sweep order from the previous correspondence. Target points are in sweep
// order, so index neighbours are surface neighbours, and once the pose moves by millimetres the
// nearest point is a step or two away: the walk costs a few distance checks where the tree costs a
// full descent.
enum class Search { tree, walk };
constexpr std::int32_t kNoMatch = -1;

std::int32_t walk_to_nearest(const PreparedScan& target, const Eigen::Vector2d& q, std::int32_t j) {
  const auto last = static_cast<std::int32_t>(target.size()) - 1;
  double best = (target.points[j] - q).squaredNorm();
  for (int step = 0; step < 64; ++step) {
    const double before = j > 0 ? (target.points[j - 1] - q).squaredNorm() : best;
    const double after = j < last ? (target.points[j + 1] - q).squaredNorm() : best;
    if (before < best && before <= after) {
      best = before, --j;
    } else if (after < best) {
      best = after, ++j;
    } else {
      break;
    }
  }
  return j;
}

// GICP linearisation (Segal et al. eq. 2 in 2D): residual r = q − (R p + t), weight
// W = (C_q + R C_p Rᵀ)⁻¹, Jacobian J = −[I, (R p)⊥] over (x, y, θ).
Normal linearize_range(const PreparedScan& target, const PreparedScan& source, const SE2& pose,
                       double max_distance, const GicpSettings& s, Search search,
                       std::vector<std::int32_t>& matches, std::size_t begin, std::size_t end) {
  Normal n;
  const Eigen::Matrix2d rot = pose.rotation();
  for (std::size_t i = begin; i < end; ++i) {
    const Eigen::Vector2d rp = rot * source.points[i];
    const Eigen::Vector2d q = rp + pose.translation();
    std::int32_t& match = matches[i];
    if (search == Search::tree) {
      // Start from what the target saw in q's direction and walk to the nearest point; ask
      // the KD-tree only when that ends beyond the gate (q on a surface the target saw from
      // elsewhere). Matches a little beyond the gate are kept, so the walk can follow them in.
      match = kNoMatch;
      if (const auto seed = target.seen_towards(q)) {
        match = walk_to_nearest(target, q, static_cast<std::int32_t>(*seed));
        if ((target.points[match] - q).squaredNorm() > max_distance * max_distance)
          match = kNoMatch;
      }
      if (match == kNoMatch) {
        const auto j = target.nearest(q, 2.0 * max_distance);
        match = j ? static_cast<std::int32_t>(*j) : kNoMatch;
      }
    } else if (match != kNoMatch) {
      match = walk_to_nearest(target, q, match);
    }
    if (match == kNoMatch) continue;
    const Eigen::Vector2d r = target.points[match] - q;
    if (r.squaredNorm() > max_distance * max_distance) continue;
    // W = C⁻¹ = adj(C) / det(C), the division shared with the weight's scale.
    const Eigen::Matrix2d c =
        target.covariances[match] + rot * source.covariances[i] * rot.transpose();
    Eigen::Matrix2d adjugate;
    adjugate << c(1, 1), -c(0, 1), -c(1, 0), c(0, 0);
    const double inverse_det = 1.0 / (c(0, 0) * c(1, 1) - c(0, 1) * c(1, 0));
    const double weight =
        robust_weight(s.kernel, s.kernel_width, r.dot(adjugate * r) * inverse_det);
    // J = [−I | g] with g = ((Rp)_y, −(Rp)_x), so JᵀWJ = [[W, −Wg], [−gᵀW, gᵀWg]] and
    // JᵀWr = [−Wr, gᵀWr]: accumulated directly, without general 3×2 products.
    const Eigen::Matrix2d ww = (weight * inverse_det) * adjugate;
    const Eigen::Vector2d g(rp.y(), -rp.x());
    const Eigen::Vector2d wg = ww * g, wr = ww * r;
    const double gwg = g.dot(wg), gwr = g.dot(wr);
    n.h.topLeftCorner<2, 2>() += ww;
    n.h.topRightCorner<2, 1>() -= wg;
    n.h(2, 2) += gwg;
    n.b.head<2>() -= wr;
    n.b(2) += gwr;
    // A point seen τ into the sweep moves by τ·(δv + δω × p) in the source's frame when the
    // sweep's twist is off by (δv, δω): its Jacobian over δv turned into the target's frame,
    // and δω, is τ·J. Summed here as the pose's terms weighed by τ, τ² and τ.
    if (const double tau = source.times.empty() ? 0.0 : source.times[i]; tau != 0.0) {
      const double tau_sq = tau * tau;
      n.h_tau.topLeftCorner<2, 2>() += tau * ww;
      n.h_tau.topRightCorner<2, 1>() -= tau * wg;
      n.h_tau(2, 2) += tau * gwg;
      n.h_tau_sq.topLeftCorner<2, 2>() += tau_sq * ww;
      n.h_tau_sq.topRightCorner<2, 1>() -= tau_sq * wg;
      n.h_tau_sq(2, 2) += tau_sq * gwg;
      n.b_tau.head<2>() -= tau * wr;
      n.b_tau(2) += tau * gwr;
    }
    // Distance to the target's line through its point: the target covariance is t tᵀ + ε n nᵀ
    // (tangent t, normal n, trace 1 + ε), so t tᵀ = (C − εI) / (1 − ε) and the squared
    // distance along n is |r|² − (r·t)². Unlike the distance between the points it does not
    // grow with the targets' spacing along the wall (sparse far points).
    const Eigen::Matrix2d& ct = target.covariances[match];
    const double epsilon = ct.trace() - 1.0;
    const double along = (r.dot(ct * r) - epsilon * r.squaredNorm()) / (1.0 - epsilon);
    n.distance_sum += std::sqrt(std::max(r.squaredNorm() - along, 0.0));
    n.radius_sq_sum += rp.squaredNorm();
    ++n.inliers;
  }
  return n;
}

struct Problem {
  const PreparedScan& target;
  const PreparedScan& source;
  const GicpSettings& settings;
  const Parallel* parallel;
  std::vector<std::int32_t> matches;  // per source point: its target point, or kNoMatch
};

Normal linearize(Problem& p, const SE2& pose, double max_distance, Search search) {
  const std::size_t chunks = (p.source.size() + kChunk - 1) / kChunk;
  std::vector<Normal> partial(chunks);
  const auto work = [&](std::size_t c) {
    partial[c] =
        linearize_range(p.target, p.source, pose, max_distance, p.settings, search, p.matches,
                        c * kChunk, std::min(p.source.size(), (c + 1) * kChunk));
  };
  const Parallel* parallel = p.parallel;
  if (parallel != nullptr) {
    parallel->for_each(chunks, work);
  } else {
    for (std::size_t c = 0; c < chunks; ++c) work(c);
  }
  Normal total;
  for (const auto& p : partial) total.add(p);
  total.h.bottomLeftCorner<1, 2>() =
      total.h.topRightCorner<2, 1>().transpose();  // only the upper part was summed
  for (Eigen::Matrix3d* m : {&total.h_tau, &total.h_tau_sq})
    m->bottomLeftCorner<1, 2>() = m->topRightCorner<2, 1>().transpose();
  return total;
}

// The sweep's twist in the source's frame: J_s = τ·J·M with M = diag(R, 1), so the coupling is
// (Σ τ JᵀWJ)·M, its own block Mᵀ(Σ τ² JᵀWJ)M and its gradient Mᵀ(Σ τ JᵀWr).
void fill_sweep_terms(const Normal& n, const SE2& pose, RegistrationResult* r) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m.topLeftCorner<2, 2>() = pose.rotation();
  r->sweep_coupling = n.h_tau * m;
  r->sweep_information = m.transpose() * n.h_tau_sq * m;
  r->sweep_gradient = m.transpose() * n.b_tau;
}

void fill_quality(const Normal& n, std::size_t source_points, RegistrationResult* r) {
  r->inliers = n.inliers;
  r->inlier_ratio =
      source_points > 0 ? static_cast<double>(n.inliers) / static_cast<double>(source_points) : 0.0;
  r->fitness = n.inliers > 0 ? n.distance_sum / static_cast<double>(n.inliers) : 0.0;
  r->information = n.h;
  if (n.inliers == 0) return;
  const double radius = std::sqrt(n.radius_sq_sum / static_cast<double>(n.inliers));
  const Eigen::Vector3d scale(1.0, 1.0, 1.0 / std::max(radius, 1e-3));
  const Eigen::Matrix3d scaled = scale.asDiagonal() * n.h * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scaled);
  const Eigen::Vector3d ev = eig.eigenvalues();
  r->min_eigenvalue = ev(0);
  r->least_constrained = (scale.asDiagonal() * eig.eigenvectors().col(0)).normalized();
  r->degeneracy = ev(2) > 0.0 ? std::max(ev(0), 0.0) / ev(2) : 0.0;
}

// Updates larger than this move points far enough that correspondences are searched afresh.
constexpr double kWalkLimit = 0.1;  // m and rad

// The coarse stage only has to bring the pose into the fine stage's basin.
constexpr double kCoarseTolerance = 1e-3;  // m and rad

// One Gauss-Newton stage at a fixed correspondence radius, until the update is below
// `tolerance` (m, rad). `search` is how the first iteration finds correspondences; it returns
// how the next should. `last` gets the normal equations of the last iteration.
bool solve_stage(Problem& p, double max_distance, const Eigen::Vector2d& tolerance, SE2* pose,
                 int* iterations, Search* search, Normal* last) {
  const auto below = [&](const SE2& a, const SE2& b) {
    const SE2 d = a.between(b);
    return d.translation().norm() < tolerance.x() && std::abs(d.theta()) < tolerance.y();
  };
  SE2 two_back = *pose, one_back = *pose;
  for (int it = 0; it < p.settings.max_iterations; ++it) {
    ++*iterations;
    *last = linearize(p, *pose, max_distance, *search);
    if (last->inliers < 3) return false;
    const Eigen::Vector3d delta = last->h.ldlt().solve(-last->b);
    if (!delta.allFinite()) return false;
    two_back = one_back;
    one_back = *pose;
    *pose = SE2(pose->x() + delta.x(), pose->y() + delta.y(), pose->theta() + delta.z());
    const bool small = delta.head<2>().norm() < kWalkLimit && std::abs(delta.z()) < kWalkLimit;
    *search = small ? Search::walk : Search::tree;
    if (delta.head<2>().norm() < tolerance.x() && std::abs(delta.z()) < tolerance.y()) return true;
    // A correspondence flipping between two points makes the pose alternate between two
    // values; the optimum lies between them.
    if (it >= 2 && below(two_back, *pose)) {
      *pose = SE2::interpolate(one_back, *pose, 0.5);
      return true;
    }
  }
  return false;
}

RegistrationResult register_impl(const PreparedScan& target, const PreparedScan& source,
                                 const SE2& guess, const GicpSettings& s,
                                 const Parallel* parallel) {
  if (!(s.max_correspondence_distance > 0.0) || s.coarse_correspondence_distance < 0.0 ||
      s.max_iterations < 1) {
    throw std::invalid_argument(
        "GicpSettings: correspondence distances must be positive and max_iterations >= 1");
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
  Problem problem{target, source, s, parallel, std::vector<std::int32_t>(source.size(), kNoMatch)};
  SE2 pose = guess;
  Search search = Search::tree;
  Normal last;
  if (s.coarse_correspondence_distance > s.max_correspondence_distance) {
    solve_stage(problem, s.coarse_correspondence_distance, {kCoarseTolerance, kCoarseTolerance},
                &pose, &result.iterations, &search, &last);
  }
  result.converged = solve_stage(problem, s.max_correspondence_distance,
                                 {s.translation_tolerance, s.rotation_tolerance}, &pose,
                                 &result.iterations, &search, &last);
  result.T_target_source = pose;
  // The last linearisation was taken before an update below tolerance: it is the Hessian at
  // the solution to within that tolerance.
  fill_quality(last, source.size(), &result);
  fill_sweep_terms(last, pose, &result);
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
    case RegistrationStatus::ok:
      return "ok";
    case RegistrationStatus::too_few_points:
      return "too_few_points";
    case RegistrationStatus::too_few_correspondences:
      return "too_few_correspondences";
    case RegistrationStatus::not_converged:
      return "not_converged";
    case RegistrationStatus::non_finite:
      return "non_finite";
    case RegistrationStatus::implausible:
      return "implausible";
  }
  return "unknown";
}

RegistrationResult register_scans(const PreparedScan& target, const PreparedScan& source,
                                  const SE2& guess, const GicpSettings& settings,
                                  const Parallel* parallel) {
  return register_impl(target, source, guess, settings,
                       parallel != nullptr && parallel->threads() > 1 ? parallel : nullptr);
}

std::optional<Eigen::Vector3d> sweep_twist_correction(
    const std::vector<const RegistrationResult*>& results, double damping) {
  // The twist shared, each pose eliminated (its Schur complement). At each solution the
  // pose's own gradient is zero, so the twist's reduced gradient is its gradient alone.
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
  for (const RegistrationResult* r : results) {
    const Eigen::LDLT<Eigen::Matrix3d> pose(r->information);
    if (pose.info() != Eigen::Success || !pose.isPositive()) continue;
    information +=
        r->sweep_information - r->sweep_coupling.transpose() * pose.solve(r->sweep_coupling);
    gradient += r->sweep_gradient;
  }
  const double mean_eigenvalue = information.trace() / 3.0;
  if (!(mean_eigenvalue > 0.0)) return std::nullopt;
  information += damping * mean_eigenvalue * Eigen::Matrix3d::Identity();
  const Eigen::LDLT<Eigen::Matrix3d> twist(information);
  if (twist.info() != Eigen::Success || !twist.isPositive()) return std::nullopt;
  const Eigen::Vector3d correction = -twist.solve(gradient);
  if (!correction.allFinite()) return std::nullopt;
  return correction;
}

Eigen::Vector3d pose_step_for_sweep(const RegistrationResult& result,
                                    const Eigen::Vector3d& correction) {
  return -result.information.ldlt().solve(result.sweep_coupling * correction);
}

std::vector<RegistrationResult> register_many(const std::vector<const PreparedScan*>& targets,
                                              const PreparedScan& source,
                                              const std::vector<SE2>& guesses,
                                              const GicpSettings& settings,
                                              const Parallel& parallel) {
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
