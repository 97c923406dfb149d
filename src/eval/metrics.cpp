#include "a1slam/eval/metrics.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <optional>
#include <stdexcept>

namespace a1slam::eval {

namespace {

void mean_std(const std::vector<double>& v, double* mean, double* std_dev) {
  *mean = *std_dev = 0.0;
  if (v.empty()) return;
  const double n = static_cast<double>(v.size());
  *mean = std::accumulate(v.begin(), v.end(), 0.0) / n;
  double sq = 0.0;
  for (double x : v) sq += (x - *mean) * (x - *mean);
  *std_dev = std::sqrt(sq / n);
}

}  // namespace

std::optional<std::size_t> nearest_pose(const Trajectory& trajectory, double t, double max_dt) {
  const auto& poses = trajectory.poses();
  auto it = std::lower_bound(poses.begin(), poses.end(), t,
                             [](const StampedPose& p, double time) { return p.time < time; });
  std::optional<std::size_t> best;
  double best_dt = max_dt;
  for (auto candidate : {it, it == poses.begin() ? poses.end() : std::prev(it)}) {
    if (candidate == poses.end()) continue;
    const double dt = std::abs(candidate->time - t);
    if (dt <= best_dt) {
      best_dt = dt;
      best = static_cast<std::size_t>(candidate - poses.begin());
    }
  }
  return best;
}

ErrorStats summarize(std::vector<double> errors) {
  ErrorStats s;
  s.count = errors.size();
  if (errors.empty()) return s;
  std::sort(errors.begin(), errors.end());
  mean_std(errors, &s.mean, &s.std);
  double sq = 0.0;
  for (double e : errors) sq += e * e;
  s.rmse = std::sqrt(sq / static_cast<double>(errors.size()));
  const std::size_t n = errors.size();
  s.median = n % 2 == 1 ? errors[n / 2] : 0.5 * (errors[n / 2 - 1] + errors[n / 2]);
  s.min = errors.front();
  s.max = errors.back();
  return s;
}

std::vector<std::pair<std::size_t, std::size_t>> associate(const Trajectory& reference,
                                                           const Trajectory& estimate,
                                                           double max_dt) {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  std::vector<bool> used(reference.size(), false);
  for (std::size_t j = 0; j < estimate.size(); ++j) {
    const auto i = nearest_pose(reference, estimate[j].time, max_dt);
    if (i && !used[*i]) {
      used[*i] = true;
      pairs.emplace_back(*i, j);
    }
  }
  return pairs;
}

Alignment alignment_named(const std::string& name) {
  if (name == "se2") return Alignment::se2;
  if (name == "sim2") return Alignment::sim2;
  if (name == "none") return Alignment::none;
  throw std::invalid_argument("alignment '" + name + "' is none of se2, sim2, none");
}

SE2 PointAlignment::apply(const SE2& pose) const {
  return motion * SE2(scale * pose.x(), scale * pose.y(), pose.theta());
}

PointAlignment align_points(const std::vector<Eigen::Vector2d>& from,
                            const std::vector<Eigen::Vector2d>& to, bool with_scale) {
  if (from.size() != to.size() || from.empty()) {
    throw std::invalid_argument("align_points: need equal, non-zero numbers of points");
  }
  Eigen::Vector2d mean_from = Eigen::Vector2d::Zero(), mean_to = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < from.size(); ++i) {
    mean_from += from[i];
    mean_to += to[i];
  }
  mean_from /= static_cast<double>(from.size());
  mean_to /= static_cast<double>(to.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  double spread = 0.0;  // Σ |from_i − mean|²
  for (std::size_t i = 0; i < from.size(); ++i) {
    cov += (to[i] - mean_to) * (from[i] - mean_from).transpose();
    spread += (from[i] - mean_from).squaredNorm();
  }
  // Umeyama (1991), eq. 39-42: R = U S Vᵀ with S fixing a reflection; c = tr(D S) / spread.
  const Eigen::JacobiSVD<Eigen::Matrix2d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix2d s = Eigen::Matrix2d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s(1, 1) = -1.0;
  const Eigen::Matrix2d r = svd.matrixU() * s * svd.matrixV().transpose();
  double scale = 1.0;
  if (with_scale) {
    if (!(spread > 0.0))
      throw std::invalid_argument("align_points: a scale needs points that do not all coincide");
    scale = (svd.singularValues().asDiagonal() * s).trace() / spread;
  }
  const Eigen::Vector2d t = mean_to - scale * r * mean_from;
  return {SE2(t.x(), t.y(), std::atan2(r(1, 0), r(0, 0))), scale};
}

ApeResult ape(const Trajectory& reference, const Trajectory& estimate, double max_dt,
              Alignment alignment) {
  const auto pairs = associate(reference, estimate, max_dt);
  if (pairs.empty()) {
    throw std::invalid_argument("ape: no poses associate within " + std::to_string(max_dt) +
                                " s (reference " + std::to_string(reference.size()) +
                                " poses, estimate " + std::to_string(estimate.size()) + ")");
  }
  ApeResult result;
  if (alignment != Alignment::none) {
    // One pair fits any rotation: its error would be zero, whatever the estimate.
    if (pairs.size() < 2) {
      throw std::invalid_argument(
          std::string("ape: ") + (alignment == Alignment::se2 ? "an SE(2)" : "a Sim(2)") +
          " alignment needs at least 2 associated poses, not " + std::to_string(pairs.size()) +
          " (--align none scores them as they are)");
    }
    std::vector<Eigen::Vector2d> from, to;
    for (const auto& [i, j] : pairs) {
      from.push_back(estimate[j].pose.translation());
      to.push_back(reference[i].pose.translation());
    }
    const PointAlignment fit = align_points(from, to, alignment == Alignment::sim2);
    result.alignment = fit.motion;
    result.scale = fit.scale;
  }
  std::vector<double> rotation_errors;
  for (const auto& [i, j] : pairs) {
    const SE2 aligned = result.aligned(estimate[j].pose);
    const SE2 error = reference[i].pose.between(aligned);
    result.times.push_back(estimate[j].time);
    result.translation_errors.push_back(error.translation().norm());
    rotation_errors.push_back(std::abs(error.theta()) / kRadPerDeg);
  }
  result.translation = summarize(result.translation_errors);
  result.rotation = summarize(rotation_errors);
  return result;
}

RpeResult rpe(const Trajectory& reference, const Trajectory& estimate, double delta, DeltaUnit unit,
              double max_dt) {
  if (!(delta > 0.0)) throw std::invalid_argument("rpe: delta must be positive");
  const auto pairs = associate(reference, estimate, max_dt);
  std::vector<double> distance(pairs.size(), 0.0);
  for (std::size_t k = 1; k < pairs.size(); ++k) {
    distance[k] = distance[k - 1] + (reference[pairs[k].first].pose.translation() -
                                     reference[pairs[k - 1].first].pose.translation())
                                        .norm();
  }
  std::vector<double> translation, rotation;
  for (std::size_t a = 0; a < pairs.size(); ++a) {
    std::size_t b = a;
    if (unit == DeltaUnit::frames) {
      b = a + static_cast<std::size_t>(std::llround(delta));
    } else {
      // evo: the first pose at least `delta` metres further along the reference path.
      b = static_cast<std::size_t>(
          std::lower_bound(distance.begin() + a, distance.end(), distance[a] + delta) -
          distance.begin());
    }
    if (b >= pairs.size() || b == a) continue;
    const SE2 ref_motion = reference[pairs[a].first].pose.between(reference[pairs[b].first].pose);
    const SE2 est_motion = estimate[pairs[a].second].pose.between(estimate[pairs[b].second].pose);
    const SE2 error = ref_motion.between(est_motion);
    translation.push_back(error.translation().norm());
    rotation.push_back(std::abs(error.theta()) / kRadPerDeg);
  }
  if (translation.empty()) {
    throw std::invalid_argument("rpe: no pose pairs " + std::to_string(delta) + " apart");
  }
  return {summarize(translation), summarize(rotation)};
}

const char* to_string(TrackingFault fault) {
  switch (fault) {
    case TrackingFault::turn:
      return "turn";
    case TrackingFault::short_step:
      return "short";
    case TrackingFault::long_step:
      return "long";
    case TrackingFault::sideways:
      return "sideways";
    case TrackingFault::none:
      break;
  }
  return "none";
}

namespace {

// The fault of a pair beyond its bounds; each motion in its first pose's frame.
TrackingFault fault_of(const SE2& ref_motion, const SE2& est_motion, double rotation_error_deg,
                       double max_translation, double max_rotation_deg) {
  if (rotation_error_deg > max_rotation_deg) return TrackingFault::turn;
  const Eigen::Vector2d step = ref_motion.translation();
  if (step.norm() < max_translation) return TrackingFault::long_step;
  const Eigen::Vector2d along = step.normalized();
  const Eigen::Vector2d error = est_motion.translation() - step;
  const double ahead = error.dot(along);
  const double across = along.x() * error.y() - along.y() * error.x();
  if (std::abs(across) > std::abs(ahead)) return TrackingFault::sideways;
  return ahead < 0.0 ? TrackingFault::short_step : TrackingFault::long_step;
}

// Each fault and the member of TrackingFaults that counts it, in its order.
constexpr std::array<std::pair<TrackingFault, std::size_t TrackingFaults::*>, 4> kFaultCounts{{
    {TrackingFault::turn, &TrackingFaults::turn},
    {TrackingFault::short_step, &TrackingFaults::short_step},
    {TrackingFault::long_step, &TrackingFaults::long_step},
    {TrackingFault::sideways, &TrackingFaults::sideways},
}};

void count(TrackingFault fault, TrackingFaults* faults) {
  for (const auto& [counted, member] : kFaultCounts)
    if (counted == fault) ++(faults->*member);
}

}  // namespace

std::array<std::pair<TrackingFault, std::size_t>, 4> TrackingFaults::counted() const {
  std::array<std::pair<TrackingFault, std::size_t>, 4> out;
  for (std::size_t i = 0; i < kFaultCounts.size(); ++i)
    out[i] = {kFaultCounts[i].first, this->*kFaultCounts[i].second};
  return out;
}

std::string TrackingFaults::describe() const {
  std::string text;
  for (const auto& [fault, count] : counted())
    text +=
        (text.empty() ? "" : ", ") + std::string(to_string(fault)) + " " + std::to_string(count);
  return text;
}

TrackingResult tracking(const Trajectory& reference, const Trajectory& estimate,
                        double max_translation, double max_rotation_deg, double max_dt) {
  if (!(max_translation > 0.0) || !(max_rotation_deg > 0.0)) {
    throw std::invalid_argument("tracking: the translation and rotation bounds must be positive");
  }
  const auto pairs = associate(reference, estimate, max_dt);
  TrackingResult result;
  double worst_excess = -1.0;
  for (std::size_t k = 1; k < pairs.size(); ++k) {
    const auto [ri, ei] = pairs[k - 1];
    const auto [rj, ej] = pairs[k];
    if (ej != ei + 1) continue;  // only consecutive estimate poses
    const SE2 ref_motion = reference[ri].pose.between(reference[rj].pose);
    const SE2 est_motion = estimate[ei].pose.between(estimate[ej].pose);
    const SE2 error = ref_motion.between(est_motion);
    TrackingPair pair{estimate[ei].time, estimate[ej].time, error.translation().norm(),
                      std::abs(error.theta()) / kRadPerDeg};
    const double excess =
        std::max(pair.translation_error / max_translation, pair.rotation_error / max_rotation_deg);
    pair.bad = excess > 1.0;
    if (pair.bad) {
      ++result.bad;
      pair.fault =
          fault_of(ref_motion, est_motion, pair.rotation_error, max_translation, max_rotation_deg);
      count(pair.fault, &result.faults);
    }
    if (excess > worst_excess) {
      worst_excess = excess;
      result.worst = pair;
    }
    result.list.push_back(pair);
  }
  result.pairs = result.list.size();
  if (result.pairs == 0) {
    throw std::invalid_argument(
        "tracking: no consecutive estimate poses associate with the reference within " +
        std::to_string(max_dt) + " s");
  }
  result.bad_share = static_cast<double>(result.bad) / static_cast<double>(result.pairs);
  return result;
}

RelationResult relations(const std::vector<Relation>& relations, const Trajectory& estimate,
                         double max_dt) {
  RelationResult r;
  std::vector<double> t, t2, rot, rot2;
  for (const auto& relation : relations) {
    const auto i = nearest_pose(estimate, relation.t1, max_dt);
    const auto j = nearest_pose(estimate, relation.t2, max_dt);
    if (!i || !j) {
      ++r.missing;
      continue;
    }
    const SE2 error = relation.motion.between(estimate[*i].pose.between(estimate[*j].pose));
    const double et = error.translation().norm();
    const double er = std::abs(error.theta()) / kRadPerDeg;
    t.push_back(et);
    t2.push_back(et * et);
    rot.push_back(er);
    rot2.push_back(er * er);
  }
  r.used = t.size();
  mean_std(t, &r.translation_mean, &r.translation_std);
  mean_std(t2, &r.translation_sq_mean, &r.translation_sq_std);
  mean_std(rot, &r.rotation_mean, &r.rotation_std);
  mean_std(rot2, &r.rotation_sq_mean, &r.rotation_sq_std);
  return r;
}

}  // namespace a1slam::eval
