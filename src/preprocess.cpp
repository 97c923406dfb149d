#include "a1slam/preprocess.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <nanoflann.hpp>
#include <numbers>
#include <numeric>
#include <optional>

#include "a1slam/se2.hpp"

namespace a1slam {

namespace {

struct CloudAdaptor {
  const std::vector<Eigen::Vector2d>* points;
  std::size_t kdtree_get_point_count() const { return points->size(); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return (*points)[i][static_cast<int>(dim)];
  }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};

using KdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, CloudAdaptor>,
                                        CloudAdaptor, 2, std::size_t>;

// Points in sweep order with the time of each (s after the sweep start).
struct TimedPoints {
  std::vector<Eigen::Vector2d> points;
  std::vector<double> times;
};

// Merges points that share a voxel into their mean (and their times into the mean time),
// keeping the sweep order of each voxel's first point (neighbourhoods below come from that
// order). A small open-addressing table: a scan has at most a few thousand points, and
// std::unordered_map costs more than the rest.
TimedPoints voxel_downsample(TimedPoints timed, double voxel) {
  const std::vector<Eigen::Vector2d>& in = timed.points;
  if (voxel <= 0.0 || in.size() < 2) return timed;
  std::size_t capacity = 16;
  int bits = 4;
  while (capacity < 2 * in.size()) capacity *= 2, ++bits;
  std::vector<std::uint64_t> keys(capacity, ~std::uint64_t{0});
  std::vector<std::uint32_t> slots(capacity, 0);
  std::vector<Eigen::Vector2d> sums;
  std::vector<double> time_sums;
  std::vector<std::uint32_t> counts;
  sums.reserve(in.size());
  time_sums.reserve(in.size());
  counts.reserve(in.size());
  const double inv = 1.0 / voxel;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector2d& p = in[i];
    const auto ix = static_cast<std::int64_t>(std::floor(p.x() * inv));
    const auto iy = static_cast<std::int64_t>(std::floor(p.y() * inv));
    const std::uint64_t key =
        (static_cast<std::uint64_t>(ix) << 32) ^ (static_cast<std::uint64_t>(iy) & 0xffffffffu);
    // Fibonacci hashing: the product's top bits depend on every bit of the key (its low bits
    // would ignore the x cell, and a wall along x would fill one long probe chain).
    std::size_t h = (key * 0x9E3779B97F4A7C15ull) >> (64 - bits);
    while (keys[h] != ~std::uint64_t{0} && keys[h] != key) h = (h + 1) & (capacity - 1);
    if (keys[h] == key) {
      sums[slots[h]] += p;
      time_sums[slots[h]] += timed.times[i];
      ++counts[slots[h]];
    } else {
      keys[h] = key;
      slots[h] = static_cast<std::uint32_t>(sums.size());
      sums.push_back(p);
      time_sums.push_back(timed.times[i]);
      counts.push_back(1);
    }
  }
  for (std::size_t i = 0; i < sums.size(); ++i) {
    sums[i] /= static_cast<double>(counts[i]);
    time_sums[i] /= static_cast<double>(counts[i]);
  }
  return {std::move(sums), std::move(time_sums)};
}

// GICP's plane regularisation in 2D (Segal et al. 2009, sec. III-B): keep the local line's
// direction, set the eigenvalues to 1 along it and ε across it.
// The principal axis of [[a, b], [b, c]] in closed form, without trigonometry.
Eigen::Matrix2d regularized_covariance(const Eigen::Matrix2d& cov, double epsilon) {
  const double a = cov(0, 0), b = cov(0, 1), c = cov(1, 1);
  const double half = 0.5 * (a - c);
  const double largest = 0.5 * (a + c) + std::sqrt(half * half + b * b);
  // Two forms of the eigenvector of `largest`; take the better-conditioned one.
  Eigen::Vector2d tangent =
      a >= c ? Eigen::Vector2d(largest - c, b) : Eigen::Vector2d(b, largest - a);
  const double norm = tangent.norm();
  tangent = norm > 0.0 ? Eigen::Vector2d(tangent / norm) : Eigen::Vector2d(1.0, 0.0);
  const Eigen::Vector2d normal(-tangent.y(), tangent.x());
  return tangent * tangent.transpose() + epsilon * normal * normal.transpose();
}

// Prefix sums of coordinates and their products along the sweep, for the mean and covariance
// of any index window in O(1). Coordinates are taken relative to the first point, so the
// squares stay small and the differences of sums keep their precision.
class WindowMoments {
 public:
  explicit WindowMoments(const std::vector<Eigen::Vector2d>& points) {
    const std::size_t n = points.size();
    sum_.assign(n + 1, Eigen::Vector2d::Zero());
    sum_sq_.assign(n + 1, Eigen::Vector3d::Zero());
    path_.assign(n, 0.0);
    if (n > 0) origin_ = points.front();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d p = points[i] - origin_;
      sum_[i + 1] = sum_[i] + p;
      sum_sq_[i + 1] = sum_sq_[i] + Eigen::Vector3d(p.x() * p.x(), p.x() * p.y(), p.y() * p.y());
      if (i > 0) path_[i] = path_[i - 1] + (points[i] - points[i - 1]).norm();
    }
  }
  /// Whether the path through the points from `center` to either end of [lo, hi] is at most
  /// `radius` long: then every point of the window is within the radius of the centre
  /// (triangle inequality), the same set the point-by-point sum would keep.
  bool span_within(std::ptrdiff_t lo, std::ptrdiff_t center, std::ptrdiff_t hi,
                   double radius) const {
    const double at = path_[static_cast<std::size_t>(center)];
    return at - path_[static_cast<std::size_t>(lo)] <= radius &&
           path_[static_cast<std::size_t>(hi)] - at <= radius;
  }
  void window(std::ptrdiff_t lo, std::ptrdiff_t hi, Eigen::Vector2d* mean,
              Eigen::Matrix2d* cov) const {
    const auto a = static_cast<std::size_t>(lo), b = static_cast<std::size_t>(hi) + 1;
    const double count = static_cast<double>(b - a);
    const Eigen::Vector2d m = (sum_[b] - sum_[a]) / count;
    const Eigen::Vector3d sq = (sum_sq_[b] - sum_sq_[a]) / count;
    *mean = m + origin_;
    *cov << sq(0) - m.x() * m.x(), sq(1) - m.x() * m.y(), sq(1) - m.x() * m.y(),
        sq(2) - m.y() * m.y();
  }

 private:
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> sum_;
  std::vector<Eigen::Vector3d> sum_sq_;
  std::vector<double> path_;  // path length from the first point along the sweep
};

// Unit vectors of the beams in order. Evenly spaced beams (the usual case) are rotated by the
// increment step by step, re-anchored every 64 beams so rounding cannot build up; other
// layouts fall back to cos/sin per beam.
class BeamDirections {
 public:
  explicit BeamDirections(const Scan& scan) : scan_(scan) {
    const auto& a = scan.angles;
    const double inc = scan.metadata.angle_increment;
    uniform_ =
        !a.empty() && std::isfinite(inc) &&
        std::abs(a.back() - (a.front() + inc * static_cast<double>(a.size() - 1))) < 1e-9 &&
        std::abs(a[a.size() / 2] - (a.front() + inc * static_cast<double>(a.size() / 2))) < 1e-9;
    step_ = Eigen::Vector2d(std::cos(inc), std::sin(inc));
  }
  Eigen::Vector2d next() {
    const std::size_t i = i_++;
    if (!uniform_ || i % 64 == 0) {
      current_ = Eigen::Vector2d(std::cos(scan_.angles[i]), std::sin(scan_.angles[i]));
    } else {
      current_ = Eigen::Vector2d(current_.x() * step_.x() - current_.y() * step_.y(),
                                 current_.x() * step_.y() + current_.y() * step_.x());
    }
    return current_;
  }

 private:
  const Scan& scan_;
  bool uniform_ = false;
  Eigen::Vector2d step_, current_;
  std::size_t i_ = 0;
};

}  // namespace

// Owns its copy of the points: a PreparedScan may be moved or copied while the index lives.
// The tree is built on first use (most searches start from the bearing table and never need
// it), once, even when several registration threads ask at the same time.
struct NeighborIndex {
  explicit NeighborIndex(std::vector<Eigen::Vector2d> cloud)
      : points(std::move(cloud)), adaptor{&points} {}
  NeighborIndex(const NeighborIndex&) = delete;
  NeighborIndex& operator=(const NeighborIndex&) = delete;
  const KdTree& tree() const {
    std::call_once(built, [this] {
      kd = std::make_unique<KdTree>(2, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16));
      kd->buildIndex();
    });
    return *kd;
  }
  std::vector<Eigen::Vector2d> points;
  CloudAdaptor adaptor;
  mutable std::once_flag built;
  mutable std::unique_ptr<KdTree> kd;
};

namespace {

constexpr int kBearingBins = 512;  // 0.7°: about a beam each; the walk does the rest

// atan2 to within about 0.005 rad, without a libm call: enough to pick a bearing bin.
double fast_atan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  if (ax == 0.0 && ay == 0.0) return 0.0;
  const double z = std::min(ax, ay) / std::max(ax, ay);
  double a = z * (0.7853981633974483 + 0.273 * (1.0 - z));  // atan(z) on [0, 1]
  if (ay > ax) a = 1.5707963267948966 - a;
  if (x < 0.0) a = 3.141592653589793 - a;
  return y < 0.0 ? -a : a;
}

int bearing_bin(const Eigen::Vector2d& p) {
  const int bin = static_cast<int>((fast_atan2(p.y(), p.x()) + 3.141592653589793) *
                                   (kBearingBins / 6.283185307179586));
  return std::clamp(bin, 0, kBearingBins - 1);
}

// Each bin gets a point whose bearing falls in it; empty bins take the nearest filled bin
// around the circle.
std::vector<std::int32_t> build_bearing_index(const std::vector<Eigen::Vector2d>& points) {
  std::vector<std::int32_t> bins(kBearingBins, -1);
  for (std::size_t i = 0; i < points.size(); ++i)
    bins[static_cast<std::size_t>(bearing_bin(points[i]))] = static_cast<std::int32_t>(i);
  if (points.empty()) return {};
  std::vector<int> distance(kBearingBins, kBearingBins);
  std::vector<std::int32_t> filled = bins;
  for (int dir : {1, -1}) {  // two laps in each direction reach every bin, across the wrap too
    int last = -1, since = kBearingBins;
    for (int k = 0; k < 2 * kBearingBins; ++k) {
      const auto b = static_cast<std::size_t>(dir > 0 ? k % kBearingBins
                                                      : (2 * kBearingBins - 1 - k) % kBearingBins);
      if (bins[b] >= 0)
        last = bins[b], since = 0;
      else if (last >= 0)
        ++since;
      if (last >= 0 && since < distance[b]) {
        distance[b] = since;
        filled[b] = last;
      }
    }
  }
  return filled;
}

}  // namespace

namespace {

// nanoflann's result-set interface for the one nearest point within a radius: the radius
// bounds the search from the start, so a query with nothing near returns after a few nodes
// (the usual case when registration asks the tree: the point's surface is not in the target).
class NearestWithin {
 public:
  explicit NearestWithin(double radius) : best_sq_(radius * radius) {}
  std::size_t size() const { return found_ ? 1 : 0; }
  bool full() const { return true; }
  double worstDist() const { return best_sq_; }
  bool addPoint(double distance_sq, std::size_t index) {
    if (distance_sq < best_sq_) best_sq_ = distance_sq, index_ = index, found_ = true;
    return true;
  }
  std::optional<std::size_t> index() const { return found_ ? std::optional(index_) : std::nullopt; }

 private:
  double best_sq_;
  std::size_t index_ = 0;
  bool found_ = false;
};

}  // namespace

std::optional<std::size_t> PreparedScan::nearest(const Eigen::Vector2d& query,
                                                 double max_distance) const {
  if (!index || points.empty() || !(max_distance > 0.0)) return std::nullopt;
  NearestWithin result(max_distance);
  index->tree().findNeighbors(result, query.data(), nanoflann::SearchParams());
  return result.index();
}

SE2 SweepMotion::at(double tau) const {
  if (yaw.empty()) return SE2::exp(tau * twist);
  // Gyro yaw, interpolated; the translation integrated at the mean heading (midpoint rule).
  const auto it =
      std::lower_bound(yaw.begin(), yaw.end(), tau,
                       [](const std::pair<double, double>& s, double t) { return s.first < t; });
  double heading = 0.0;
  if (it == yaw.end()) {
    heading = yaw.back().second;
  } else if (it == yaw.begin()) {
    heading = it->second;
  } else {
    const auto& [t0, y0] = *std::prev(it);
    heading = y0 + (it->second - y0) * (tau - t0) / (it->first - t0);
  }
  const Eigen::Vector2d v = SE2(0.0, 0.0, 0.5 * heading).rotation() * twist.head<2>() * tau;
  return {v.x(), v.y(), heading};
}

std::optional<std::size_t> PreparedScan::seen_towards(const Eigen::Vector2d& query) const {
  if (bearing_index.empty()) return std::nullopt;
  return static_cast<std::size_t>(bearing_index[static_cast<std::size_t>(bearing_bin(query))]);
}

namespace {

// A motion over a sweep sampled at evenly spaced times; in between, translation and rotation
// are interpolated linearly, the rotation brought back to unit length. Within micrometres of
// the exact motion for any turn a robot makes in one sweep (64 samples: a few milliradians
// apart at 3 rad/s), without trigonometry per beam.
class SampledSweep {
 public:
  template <class PoseAt>
  SampledSweep(double begin, double end, PoseAt pose_at) : begin_(begin) {
    const double span = std::max(end - begin, 0.0);
    step_ = span / kIntervals;
    for (int k = 0; k <= kIntervals; ++k) {
      const SE2 pose = pose_at(begin + span * k / kIntervals);
      const Eigen::Matrix2d r = pose.rotation();
      samples_[k] = {pose.x(), pose.y(), r(0, 0), r(1, 0)};
    }
  }
  /// A rigid motion of the plane, as sampled or interpolated.
  struct Motion {
    double x, y, c, s;
    Eigen::Vector2d apply(const Eigen::Vector2d& p) const {
      return {x + c * p.x() - s * p.y(), y + s * p.x() + c * p.y()};
    }
    Eigen::Matrix2d rotation() const {
      Eigen::Matrix2d r;
      r << c, -s, s, c;
      return r;
    }
  };
  /// The motion at τ, clamped to the sampled span.
  Motion at(double tau) const {
    const double u = step_ > 0.0
                         ? std::clamp((tau - begin_) / step_, 0.0, static_cast<double>(kIntervals))
                         : 0.0;
    const int k = std::min(static_cast<int>(u), kIntervals - 1);
    const double t = u - k;
    const Motion& a = samples_[k];
    const Motion& b = samples_[k + 1];
    Motion m{a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.c + t * (b.c - a.c),
             a.s + t * (b.s - a.s)};
    // One Newton step towards unit length: the chord is short by at most 1e-5 here.
    const double f = 1.5 - 0.5 * (m.c * m.c + m.s * m.s);
    m.c *= f;
    m.s *= f;
    return m;
  }

 private:
  static constexpr int kIntervals = 64;
  double begin_ = 0.0, step_ = 0.0;
  std::array<Motion, kIntervals + 1> samples_{};
};

// The span of a scan's beam times (0, 0 when it has none).
std::pair<double, double> time_span(const std::vector<double>& times) {
  double lo = 0.0, hi = 0.0;
  bool any = false;
  for (const double t : times) {
    if (!std::isfinite(t)) continue;
    lo = any ? std::min(lo, t) : t;
    hi = any ? std::max(hi, t) : t;
    any = true;
  }
  return {lo, hi};
}

// The gated beams as points, deskewed, with their times (0 where the scan has none).
TimedPoints timed_points(const Scan& scan, const SweepMotion& motion, double range_min,
                         double range_max) {
  scan.check_consistent();
  TimedPoints out;
  out.points.reserve(scan.size());
  out.times.reserve(scan.size());
  std::optional<SampledSweep> sweep;
  if (motion.moving()) {
    const auto [begin, end] = time_span(scan.relative_times);
    sweep.emplace(std::min(begin, 0.0), std::max(end, 0.0),
                  [&](double tau) { return motion.at(tau); });
  }
  BeamDirections directions(scan);
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const Eigen::Vector2d direction = directions.next();
    if (!scan.beam_valid(i) || !std::isfinite(scan.angles[i])) continue;
    const double r = scan.ranges[i];
    if (r < range_min || r > range_max) continue;
    const Eigen::Vector2d p = r * direction;
    const double tau = std::isfinite(scan.relative_times[i]) ? scan.relative_times[i] : 0.0;
    out.points.push_back(sweep ? sweep->at(tau).apply(p) : p);
    out.times.push_back(tau);
  }
  return out;
}

// The eigenvector of a point's regularised covariance's least eigenvalue (ε): its surface's
// normal.
Eigen::Vector2d surface_normal(const PreparedScan& scan, std::size_t i) {
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(scan.covariances[i]).eigenvectors().col(0);
}

}  // namespace

std::vector<Eigen::Vector2d> matching_points(const PreparedScan& scan) {
  std::vector<Eigen::Vector2d> points = scan.points;
  points.insert(points.end(), scan.isolated.begin(), scan.isolated.end());
  return points;
}

std::vector<std::uint8_t> matching_weights(const PreparedScan& scan, int max_weight,
                                           double dominant_share) {
  // Surface directions in 30° bins (a normal and its opposite alike); a direction seen by
  // fewer than three points may be clutter, and is not weighted up.
  constexpr std::size_t kBins = 6;
  constexpr std::size_t kFewest = 3;
  const std::size_t n = scan.size();
  if (max_weight <= 1 || n == 0) return {};
  std::vector<std::size_t> bin(n);
  std::array<std::size_t, kBins> count{};
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d normal = surface_normal(scan, i);
    const double angle = std::atan2(normal.y(), normal.x());
    const double folded = angle < 0.0 ? angle + std::numbers::pi : angle;  // [0, π]
    bin[i] = std::min(kBins - 1, static_cast<std::size_t>(folded / std::numbers::pi * kBins));
    ++count[bin[i]];
  }
  const std::size_t dominant = *std::max_element(count.begin(), count.end());
  const auto seen = static_cast<std::size_t>(
      std::count_if(count.begin(), count.end(), [](std::size_t c) { return c >= kFewest; }));
  if (seen < 2 || static_cast<double>(dominant) < dominant_share * static_cast<double>(n))
    return {};
  const double share = static_cast<double>(n) / static_cast<double>(seen);  // each direction's
  std::vector<std::uint8_t> weights(n + scan.isolated.size(), 1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t c = count[bin[i]];
    if (c < kFewest) continue;
    const double w = std::round(share / static_cast<double>(c));
    weights[i] = static_cast<std::uint8_t>(std::clamp(w, 1.0, static_cast<double>(max_weight)));
  }
  return weights;
}

std::vector<Eigen::Vector2d> target_points(const PreparedScan& scan, double spacing,
                                           double max_gap) {
  std::vector<Eigen::Vector2d> points = matching_points(scan);
  if (!(spacing > 0.0) || !(max_gap > spacing)) return points;
  const std::size_t n = scan.size();
  std::vector<double> bearing(n);
  for (std::size_t i = 0; i < n; ++i)
    bearing[i] = std::atan2(scan.points[i].y(), scan.points[i].x());
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&bearing](std::size_t a, std::size_t b) { return bearing[a] < bearing[b]; });
  const double across = std::sin(30.0 * kRadPerDeg);  // the most a surface turns from the gap
  for (std::size_t k = 1; k < n; ++k) {
    const std::size_t a = order[k - 1], b = order[k];
    const Eigen::Vector2d gap = scan.points[b] - scan.points[a];
    const double length = gap.norm();
    if (length <= spacing || length > max_gap) continue;
    const Eigen::Vector2d along = gap / length;
    if (std::abs(surface_normal(scan, a).dot(along)) > across ||
        std::abs(surface_normal(scan, b).dot(along)) > across)
      continue;
    const int steps = static_cast<int>(std::ceil(length / spacing));
    for (int s = 1; s < steps; ++s) points.push_back(scan.points[a] + gap * (double(s) / steps));
  }
  return points;
}

void index_points(PreparedScan* scan) {
  scan->index = scan->points.empty() ? nullptr : std::make_shared<NeighborIndex>(scan->points);
  scan->bearing_index = build_bearing_index(scan->points);
}

std::vector<Eigen::Vector2d> deskewed_points(const Scan& scan, const SweepMotion& motion,
                                             double range_min, double range_max) {
  return timed_points(scan, motion, range_min, range_max).points;
}

PreparedScan redeskew(const PreparedScan& prepared, const SweepMotion& after) {
  PreparedScan out;
  out.timestamp = prepared.timestamp;
  out.beams = prepared.beams;
  out.valid_beams = prepared.valid_beams;
  out.times = prepared.times;
  out.sweep = after;
  out.points.reserve(prepared.size());
  out.covariances.reserve(prepared.size());
  std::vector<double> all_times = prepared.times;
  all_times.insert(all_times.end(), prepared.isolated_times.begin(), prepared.isolated_times.end());
  const auto [begin, end] = time_span(all_times);
  const SweepMotion& before = prepared.sweep;
  const SampledSweep move(begin, end,
                          [&](double tau) { return after.at(tau) * before.at(tau).inverse(); });
  for (std::size_t i = 0; i < prepared.size(); ++i) {
    const SampledSweep::Motion m = move.at(prepared.times[i]);
    const Eigen::Matrix2d rotation = m.rotation();
    out.points.push_back(m.apply(prepared.points[i]));
    out.covariances.push_back(rotation * prepared.covariances[i] * rotation.transpose());
  }
  out.isolated_times = prepared.isolated_times;
  for (std::size_t i = 0; i < prepared.isolated.size(); ++i)
    out.isolated.push_back(move.at(prepared.isolated_times[i]).apply(prepared.isolated[i]));
  return out;
}

namespace {

// The scanner's beam spacing (rad), read off a sweep's points seen from `origin`, where it was
// taken: the median angle between neighbouring points more than two voxels apart. Closer pairs
// may be voxels of several beams merged; pairs that far apart had no beam between them.
double beam_spacing(const std::vector<Eigen::Vector2d>& points, const Eigen::Vector2d& origin,
                    double voxel_size) {
  const double min_gap_sq = 4.0 * voxel_size * voxel_size;
  std::vector<double> angles;
  for (std::size_t i = 1; i < points.size(); ++i) {
    if ((points[i] - points[i - 1]).squaredNorm() <= min_gap_sq) continue;
    const Eigen::Vector2d a = points[i - 1] - origin, b = points[i] - origin;
    angles.push_back(std::abs(std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b))));
  }
  if (angles.empty()) return 0.0;
  const auto middle = angles.begin() + static_cast<std::ptrdiff_t>(angles.size() / 2);
  std::nth_element(angles.begin(), middle, angles.end());
  return *middle;
}

// Appends `timed`'s points, seen from `origin`, to `out` with their GICP covariances. Points
// come in sweep order, so a point's neighbours on the surface are the points either side of it
// in that order: k of them, less those beyond the radius (depth jumps). The radius covers
// preprocess.neighbor_spacings beam spacings at the point's range, so that a far wall seen by a
// sparse scanner keeps its neighbours. Moments of each window come from prefix sums when the
// whole window is within the radius (the usual case); a window across a jump is summed point
// by point.
void add_with_covariances(const TimedPoints& timed, const Eigen::Vector2d& origin,
                          const PreprocessSettings& settings, PreparedScan* out) {
  const std::vector<Eigen::Vector2d>& points = timed.points;
  const auto n = static_cast<std::ptrdiff_t>(points.size());
  const std::ptrdiff_t half = std::max(settings.covariance_neighbors, 3) / 2;
  const double spacing =
      settings.neighbor_spacings * beam_spacing(points, origin, settings.voxel_size);
  out->points.reserve(out->points.size() + points.size());
  out->covariances.reserve(out->covariances.size() + points.size());
  const WindowMoments moments(points);
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const std::ptrdiff_t lo = std::max<std::ptrdiff_t>(0, i - half), hi = std::min(n - 1, i + half);
    const double radius = std::max(settings.neighbor_radius, spacing * (points[i] - origin).norm());
    const double radius_sq = radius * radius;
    Eigen::Vector2d mean;
    Eigen::Matrix2d cov;
    int count = 0;
    if (moments.span_within(lo, i, hi, radius)) {
      count = static_cast<int>(hi - lo + 1);
      moments.window(lo, hi, &mean, &cov);
    } else {
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      Eigen::Matrix2d sum_sq = Eigen::Matrix2d::Zero();
      for (std::ptrdiff_t j = lo; j <= hi; ++j) {
        const Eigen::Vector2d d = points[j] - points[i];  // relative: no cancellation far away
        if (d.squaredNorm() > radius_sq) continue;
        sum += d;
        sum_sq += d * d.transpose();
        ++count;
      }
      if (count < 3) {  // isolated point: no local line to speak of
        out->isolated.push_back(points[i]);
        out->isolated_times.push_back(timed.times[i]);
        continue;
      }
      mean = sum / count;
      cov = sum_sq / count - mean * mean.transpose();
    }
    out->points.push_back(points[i]);
    out->times.push_back(timed.times[i]);
    out->covariances.push_back(regularized_covariance(cov, settings.covariance_epsilon));
  }
}

}  // namespace

PreparedScan preprocess(const Scan& scan, const PreprocessSettings& settings,
                        const SweepMotion& motion) {
  PreparedScan out;
  out.timestamp = scan.timestamp;
  out.beams = scan.size();
  if (settings.deskew) out.sweep = motion;
  TimedPoints gated = timed_points(scan, out.sweep, settings.range_min, settings.range_max);
  out.valid_beams = gated.points.size();
  add_with_covariances(voxel_downsample(std::move(gated), settings.voxel_size),
                       Eigen::Vector2d::Zero(), settings, &out);
  index_points(&out);
  return out;
}

PreparedScan prepare_submap(const std::vector<SubmapSweep>& sweeps,
                            const PreprocessSettings& settings) {
  PreparedScan out;
  for (const SubmapSweep& sweep : sweeps) {
    const TimedPoints timed{sweep.points, std::vector<double>(sweep.points.size(), 0.0)};
    out.beams += sweep.points.size();
    add_with_covariances(timed, sweep.origin, settings, &out);
  }
  out.valid_beams = out.beams;
  index_points(&out);
  return out;
}

}  // namespace a1slam
