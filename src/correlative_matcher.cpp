#include "a1slam/correlative_matcher.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <unordered_set>

#include "settings_check.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace a1slam {

namespace {

// Grids above this many cells per level are refused: a caller must crop far points first.
constexpr std::size_t kMaxCells = std::size_t{1} << 26;
// The most cells of zeros around a level: a window's shift up to this needs no bounds test
// (the largest loop search, 3.5 m at 5 cm, is 71 cells).
constexpr int kMaxMargin = 128;
// A row of a target point's kernel is written in blocks of this many cells.
constexpr std::size_t kKernelBlock = 8;

// The source scan rotated by one candidate angle and placed at the prior's translation, as
// finest-grid cells; a translation candidate (dx, dy) shifts every cell by that much. The
// cells that stay within the grid's margin of zeros at every translation of the window are
// kept as offsets into a level, read without a bounds test (a third of the instructions per
// point), the others (far outside, or a window wider than the margin) as cells, tested at
// every read.
struct RotatedScan {
  double angle = 0.0;         // rad, relative to the prior's
  std::uint32_t penalty = 0;  // taken off every score at this angle (turn_cost)
  std::vector<std::int32_t> inside;
  std::vector<Eigen::Vector2i> edge;
};

struct Candidate {
  int angle = 0;     // index into the rotated scans
  int x = 0, y = 0;  // cells of translation from the prior; a node covers [x, x + 2^level)
  std::uint32_t score = 0;
};

bool by_score(const Candidate& a, const Candidate& b) { return a.score > b.score; }

class Search {
 public:
  Search(const CorrelativeTarget& target, const std::vector<Eigen::Vector2d>& source,
         const SE2& prior)
      : target_(target), settings_(target.settings()), prior_(prior), points_(source.size()) {
    const double res = settings_.resolution;
    window_ = static_cast<int>(std::ceil(settings_.linear_window / res));
    translation_unit_ =
        settings_.translation_cost * res * res * 255.0 * static_cast<double>(source.size());
    std::vector<double> ranges;
    ranges.reserve(source.size());
    for (const auto& p : source) ranges.push_back(p.norm());
    double far = res;
    if (!ranges.empty()) {
      const auto at = ranges.begin() +
                      static_cast<std::ptrdiff_t>(0.9 * static_cast<double>(ranges.size() - 1));
      std::nth_element(ranges.begin(), at, ranges.end());
      far = std::max(*at, res);
    }
    // The step that moves a point at range `far` by one cell (Hess et al. 2016, eq. 7).
    double step = std::acos(std::clamp(1.0 - res * res / (2.0 * far * far), -1.0, 1.0));
    step = std::clamp(step, settings_.min_angular_step_deg * kRadPerDeg,
                      settings_.max_angular_step_deg * kRadPerDeg);
    int first = 0, last = 0;
    if (settings_.angular_window_deg >= 180.0) {
      const int n = static_cast<int>(std::ceil(std::numbers::pi / step));
      step_ = std::numbers::pi / n;
      first = -n + 1, last = n;
    } else {
      const double window = settings_.angular_window_deg * kRadPerDeg;
      const int n = static_cast<int>(std::ceil(window / step));
      step_ = n > 0 ? window / n : step;
      first = -n, last = n;
    }
    const Eigen::Vector2d t = prior.translation();
    const auto width = static_cast<int>(target.width()), height = static_cast<int>(target.height());
    const auto stride = static_cast<int>(target.stride());
    // Cells read safely at every shift of the window: within the margin of zeros.
    const int low = window_ - target.margin(), high_x = width + target.margin() - window_,
              high_y = height + target.margin() - window_;
    for (int k = first; k <= last; ++k) {
      RotatedScan scan;
      scan.angle = k * step_;
      scan.penalty =
          static_cast<std::uint32_t>(std::lround(settings_.turn_cost * scan.angle * scan.angle *
                                                 255.0 * static_cast<double>(source.size())));
      const Eigen::Matrix2d r = SE2(0.0, 0.0, prior.theta() + scan.angle).rotation();
      scan.inside.reserve(source.size());
      scan.edge.reserve(source.size());
      for (const auto& p : source) {
        const Eigen::Vector2i c = target.cell(r * p + t);
        if (c.x() >= low && c.y() >= low && c.x() < high_x && c.y() < high_y)
          scan.inside.push_back(c.y() * stride + c.x());
        else
          scan.edge.push_back(c);
      }
      scans_.push_back(std::move(scan));
    }
  }

  std::size_t angles() const { return scans_.size(); }
  std::size_t evaluated() const { return evaluated_; }
  std::size_t points() const { return points_; }

  std::uint32_t score(int level, int angle, int x, int y) {
    ++evaluated_;
    const std::uint8_t* grid = target_.level(level);
    const auto width = static_cast<unsigned>(target_.width());
    const auto height = static_cast<unsigned>(target_.height());
    const RotatedScan& scan = scans_[static_cast<std::size_t>(angle)];
    std::uint32_t sum = 0;
    const auto stride = static_cast<std::int32_t>(target_.stride());
    const std::int32_t shift = y * stride + x;
    for (const std::int32_t cell : scan.inside) sum += grid[cell + shift];
    for (const auto& c : scan.edge) {
      const auto cx = static_cast<unsigned>(c.x() + x), cy = static_cast<unsigned>(c.y() + y);
      if (cx < width && cy < height) sum += grid[cy * stride + cx];  // negative wraps: outside
    }
    // The same turn penalty at every level of one angle, and the translation penalty of the
    // node's pose nearest the prior: a node's bound stays a bound.
    const std::uint32_t penalty = scan.penalty + translation_penalty(level, x, y);
    return sum > penalty ? sum - penalty : 0;
  }

  // The highest-scoring pose whose score exceeds `floor` and that `allowed` admits, by branch
  // and bound from the coarsest level: a node's score bounds every pose it covers, so nodes
  // not above the best so far are cut.
  template <class Allowed>
  std::optional<Candidate> branch_and_bound(std::uint32_t floor, const Allowed& allowed) {
    const int top = target_.levels() - 1;
    const int span = 1 << top;
    std::vector<Candidate> roots;
    for (int a = 0; a < static_cast<int>(scans_.size()); ++a) {
      for (int x = -window_; x <= window_; x += span) {
        for (int y = -window_; y <= window_; y += span) {
          if (allowed.covers_none(a, x, y, span)) continue;
          roots.push_back({a, x, y, score(top, a, x, y)});
        }
      }
    }
    std::sort(roots.begin(), roots.end(), by_score);
    std::optional<Candidate> best;
    descend(roots, top, floor, allowed, &best);
    return best;
  }

  // Scores every allowed pose at the finest level.
  template <class Allowed>
  std::optional<Candidate> exhaustive(std::uint32_t floor, const Allowed& allowed) {
    std::optional<Candidate> best;
    for (int a = 0; a < static_cast<int>(scans_.size()); ++a) {
      for (int x = -window_; x <= window_; ++x) {
        for (int y = -window_; y <= window_; ++y) {
          if (!allowed.admits(a, x, y)) continue;
          const std::uint32_t s = score(0, a, x, y);
          if (s > floor) floor = s, best = Candidate{a, x, y, s};
        }
      }
    }
    return best;
  }

  SE2 pose(const Candidate& c) const {
    const double res = settings_.resolution;
    return {prior_.x() + c.x * res, prior_.y() + c.y * res,
            prior_.theta() + scans_[static_cast<std::size_t>(c.angle)].angle};
  }

  double to_unit(std::uint32_t score) const {
    return points() == 0 ? 0.0 : score / (255.0 * static_cast<double>(points()));
  }

  // The spread of the finest score surface near the best pose (±3 cells, ±3 angle steps),
  // each pose weighted by exp(N·(s − s_best)), the score summed over the N points taken as a
  // log-likelihood (Olson 2009, §IV-C); plus the discretisation's own variance.
  Eigen::Matrix3d covariance(const Candidate& best) {
    const int reach = 3;
    std::vector<std::pair<Eigen::Vector3d, double>> samples;
    for (int a = best.angle - reach; a <= best.angle + reach; ++a) {
      if (a < 0 || a >= static_cast<int>(scans_.size())) continue;
      for (int x = std::max(best.x - reach, -window_); x <= std::min(best.x + reach, window_);
           ++x) {
        for (int y = std::max(best.y - reach, -window_); y <= std::min(best.y + reach, window_);
             ++y) {
          const double s = to_unit(score(0, a, x, y));
          const double res = settings_.resolution;
          samples.emplace_back(
              Eigen::Vector3d((x - best.x) * res, (y - best.y) * res, (a - best.angle) * step_), s);
        }
      }
    }
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
    double total = 0.0;
    for (const auto& [d, s] : samples) {
      const double w = std::exp(static_cast<double>(points()) * (s - to_unit(best.score)));
      mean += w * d;
      second += w * d * d.transpose();
      total += w;
    }
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    if (total > 0.0) {
      mean /= total;
      cov = second / total - mean * mean.transpose();
    }
    const double res = settings_.resolution;
    cov.diagonal() += Eigen::Vector3d(res * res / 12.0, res * res / 12.0, step_ * step_ / 12.0);
    return cov;
  }

  double step() const { return step_; }
  int window() const { return window_; }

 private:
  // translation_cost at the pose of the node [x, x + 2^level)² nearest the prior (cell 0, 0).
  std::uint32_t translation_penalty(int level, int x, int y) const {
    if (translation_unit_ == 0.0) return 0;
    const int last = (1 << level) - 1;
    const auto nearest = [last](int from) {
      return from > 0 ? from : (from + last < 0 ? -(from + last) : 0);
    };
    const double dx = nearest(x), dy = nearest(y);
    return static_cast<std::uint32_t>(std::lround(translation_unit_ * (dx * dx + dy * dy)));
  }

  template <class Allowed>
  void descend(std::span<const Candidate> nodes, int level, std::uint32_t floor,
               const Allowed& allowed, std::optional<Candidate>* best) {
    for (const Candidate& node : nodes) {
      const std::uint32_t bar = *best ? (*best)->score : floor;
      if (node.score <= bar) break;  // sorted: no later node can do better
      if (level == 0) {
        if (allowed.admits(node.angle, node.x, node.y)) *best = node;
        continue;
      }
      const int half = 1 << (level - 1);
      std::array<Candidate, 4> children;
      std::size_t count = 0;
      for (const int dx : {0, half}) {
        for (const int dy : {0, half}) {
          const int x = node.x + dx, y = node.y + dy;
          if (x > window_ || y > window_ || allowed.covers_none(node.angle, x, y, half)) continue;
          children[count++] = {node.angle, x, y, score(level - 1, node.angle, x, y)};
        }
      }
      for (std::size_t k = 1; k < count; ++k) {  // insertion sort: at most four
        for (std::size_t m = k; m > 0 && by_score(children[m], children[m - 1]); --m) {
          std::swap(children[m], children[m - 1]);
        }
      }
      descend(std::span<const Candidate>(children.data(), count), level - 1, floor, allowed, best);
    }
  }

  const CorrelativeTarget& target_;
  const CorrelativeSettings& settings_;
  SE2 prior_;
  double translation_unit_ = 0.0;  // penalty per squared cell of translation
  int window_ = 0;
  double step_ = 0.0;
  std::vector<RotatedScan> scans_;
  std::size_t points_ = 0;
  std::size_t evaluated_ = 0;
};

struct AnyPose {
  bool admits(int, int, int) const { return true; }
  bool covers_none(int, int, int, int) const { return false; }
};

// Poses clearly different from every pose found so far (`found`): at least `distance` cells
// away or `angle_steps` angle steps turned from each (angles wrap when the search covers the
// whole circle).
struct DistinctFrom {
  std::vector<Candidate> found;
  double distance = 0.0;  // cells
  double angle_steps = 0.0;
  int angles = 0;
  bool full_circle = false;

  double turn(int a, const Candidate& from) const {
    int d = std::abs(a - from.angle);
    if (full_circle) d = std::min(d, angles - d);
    return d;
  }
  bool admits(int a, int x, int y) const {
    return std::all_of(found.begin(), found.end(), [&](const Candidate& from) {
      return turn(a, from) >= angle_steps || std::hypot(x - from.x, y - from.y) >= distance;
    });
  }
  // Whether no pose of the node [x, x + size)² at angle a is admitted: the node lies within
  // one found pose's neighbourhood.
  bool covers_none(int a, int x, int y, int size) const {
    return std::any_of(found.begin(), found.end(), [&](const Candidate& from) {
      if (turn(a, from) >= angle_steps) return false;
      const double far_x = std::max(std::abs(x - from.x), std::abs(x + size - 1 - from.x));
      const double far_y = std::max(std::abs(y - from.y), std::abs(y + size - 1 - from.y));
      return std::hypot(far_x, far_y) < distance;
    });
  }
};

// One row of a point's kernel: each cell keeps the least table index, that of the squared
// distance dx2[k] + dy2 (clamped to max_d2, times to_table); dx2 holds whole blocks of
// kKernelBlock columns. GCC vectorised eight columns of the loop and ran the rest of a row
// (six of fourteen at the default 10 cm spread and 5 cm cells) as scalar code, so with SSE2
// (every x86-64) the blocks are done by hand: the same operations in the same order, so the same
// indices (the grids byte for byte), and a loop closure's submap grid 12 % sooner.
void nearer_row(std::int16_t* row, const std::vector<double>& dx2, double dy2, double max_d2,
                double to_table) {
  static_assert(kKernelBlock == 8, "the SSE2 loop packs eight indices");
  std::size_t k = 0;
#if defined(__SSE2__)
  const __m128d dy = _mm_set1_pd(dy2), top = _mm_set1_pd(max_d2), scale = _mm_set1_pd(to_table);
  const auto indices = [&](std::size_t at) {  // two, as 32-bit integers in the low half
    const __m128d d2 = _mm_add_pd(_mm_loadu_pd(dx2.data() + at), dy);
    return _mm_cvttpd_epi32(_mm_mul_pd(_mm_min_pd(d2, top), scale));
  };
  for (; k + kKernelBlock <= dx2.size(); k += kKernelBlock) {
    const __m128i low = _mm_unpacklo_epi64(indices(k), indices(k + 2));
    const __m128i high = _mm_unpacklo_epi64(indices(k + 4), indices(k + 6));
    auto* cells = reinterpret_cast<__m128i*>(row + k);
    _mm_storeu_si128(cells, _mm_min_epi16(_mm_loadu_si128(cells), _mm_packs_epi32(low, high)));
  }
#endif
  for (; k < dx2.size(); ++k) {
    const double d2 = dx2[k] + dy2;
    row[k] = std::min(row[k], static_cast<std::int16_t>(std::min(d2, max_d2) * to_table));
  }
}

// One point per square of two cells (the first seen): finer points only repeat what the
// grid can tell apart, and each costs a lookup per candidate. A point that counts several
// times (`weights`) is repeated: the score stays a mean over the points searched.
std::vector<Eigen::Vector2d> thinned(const std::vector<Eigen::Vector2d>& points,
                                     const std::vector<std::uint8_t>& weights, double cell) {
  if (!weights.empty() && weights.size() != points.size())
    throw std::invalid_argument("correlative match: " + std::to_string(weights.size()) +
                                " weights for " + std::to_string(points.size()) + " points");
  std::unordered_set<std::uint64_t> seen;
  seen.reserve(points.size());
  std::vector<Eigen::Vector2d> out;
  out.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d& p = points[i];
    if (!p.allFinite() || !(p.cwiseAbs().maxCoeff() < 1e6)) continue;
    const auto ix = static_cast<std::int64_t>(std::floor(p.x() / cell));
    const auto iy = static_cast<std::int64_t>(std::floor(p.y() / cell));
    const std::uint64_t key =
        (static_cast<std::uint64_t>(ix) << 32) ^ static_cast<std::uint32_t>(iy);
    if (seen.insert(key).second) out.insert(out.end(), weights.empty() ? 1 : weights[i], p);
  }
  return out;
}

template <class Find>
CorrelativeMatch run(const CorrelativeTarget& target, const std::vector<Eigen::Vector2d>& source,
                     const std::vector<std::uint8_t>& weights, const SE2& prior,
                     const RivalSearch& rivals, double min_score, const Find& find) {
  const CorrelativeSettings& s = target.settings();
  CorrelativeMatch result;
  result.T_target_source = prior;
  const std::vector<Eigen::Vector2d> points = thinned(source, weights, 2.0 * s.resolution);
  if (points.empty()) return result;
  Search search(target, points, prior);
  result.angles = search.angles();
  const auto floor = static_cast<std::uint32_t>(
      std::max(0.0, std::ceil(min_score * 255.0 * static_cast<double>(points.size())) - 1.0));
  const std::optional<Candidate> best = find(search, floor, AnyPose{});
  if (best) {
    result.found = true;
    result.T_target_source = search.pose(*best);
    result.score = search.to_unit(best->score);
    // Rivals below the share asked for cannot make the match ambiguous: not searched for.
    DistinctFrom distinct{{*best},
                          s.distinct_distance / s.resolution,
                          s.distinct_angle_deg * kRadPerDeg / search.step(),
                          static_cast<int>(search.angles()),
                          s.angular_window_deg >= 180.0};
    const auto rival_floor =
        std::max(floor, static_cast<std::uint32_t>(std::floor(rivals.min_share * best->score)));
    while (result.rivals.size() < rivals.count) {
      const auto other = find(search, rival_floor, distinct);
      if (!other) break;
      result.rivals.push_back({search.pose(*other), search.to_unit(other->score)});
      distinct.found.push_back(*other);
    }
    if (!result.rivals.empty()) result.distinct_score = result.rivals.front().score;
    result.covariance = search.covariance(*best);
  }
  result.evaluated = search.evaluated();
  return result;
}

}  // namespace

void validate(const CorrelativeSettings& s) {
  using settings_check::positive;
  using settings_check::require;
  require(positive(s.resolution) && s.resolution >= 0.005, "correlative.resolution",
          "must be at least 0.005 m");
  require(positive(s.sigma), "correlative.sigma", "must be > 0");
  require(std::isfinite(s.linear_window) && s.linear_window >= 0.0 && s.linear_window <= 50.0,
          "correlative.linear_window", "must be between 0 and 50 m");
  require(std::isfinite(s.angular_window_deg) && s.angular_window_deg >= 0.0 &&
              s.angular_window_deg <= 180.0,
          "correlative.angular_window_deg", "must be between 0 and 180");
  require(positive(s.min_angular_step_deg), "correlative.min_angular_step_deg", "must be > 0");
  require(positive(s.max_angular_step_deg) && s.max_angular_step_deg >= s.min_angular_step_deg,
          "correlative.max_angular_step_deg", "must be >= min_angular_step_deg");
  require(s.depth >= 1 && s.depth <= 12, "correlative.depth", "must be between 1 and 12");
  require(s.min_score >= 0.0 && s.min_score <= 1.0, "correlative.min_score", "must be in [0, 1]");
  require(std::isfinite(s.distinct_distance) && s.distinct_distance >= 0.0,
          "correlative.distinct_distance", "must be >= 0");
  require(std::isfinite(s.distinct_angle_deg) && s.distinct_angle_deg >= 0.0,
          "correlative.distinct_angle_deg", "must be >= 0");
  require(std::isfinite(s.turn_cost) && s.turn_cost >= 0.0 && s.turn_cost <= 10.0,
          "frontend.turn_cost", "must be between 0 and 10");
  require(
      std::isfinite(s.translation_cost) && s.translation_cost >= 0.0 && s.translation_cost <= 10.0,
      "frontend.translation_cost", "must be between 0 and 10");
}

CorrelativeTarget::CorrelativeTarget(const std::vector<Eigen::Vector2d>& points,
                                     const CorrelativeSettings& settings)
    : settings_(settings) {
  validate(settings);
  const double res = settings.resolution;
  const int reach =
      static_cast<int>(std::ceil(3.0 * settings.sigma / res));  // kernel radius, cells
  const int pad = 1 << (settings.depth - 1);  // coarse nodes may start this far below the data
  Eigen::Vector2d lo = Eigen::Vector2d::Zero(), hi = Eigen::Vector2d::Zero();
  bool any = false;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    lo = any ? lo.cwiseMin(p) : p;
    hi = any ? hi.cwiseMax(p) : p;
    any = true;
  }
  levels_ = settings.depth;
  if (!any) return;
  origin_ = lo - Eigen::Vector2d::Constant((reach + 1 + pad) * res);
  const Eigen::Vector2d extent = (hi - lo) / res;
  width_ = static_cast<std::size_t>(extent.x()) + 2 * static_cast<std::size_t>(reach + 1) +
           static_cast<std::size_t>(pad) + 1;
  height_ = static_cast<std::size_t>(extent.y()) + 2 * static_cast<std::size_t>(reach + 1) +
            static_cast<std::size_t>(pad) + 1;
  if (!(extent.maxCoeff() < 1e6) || width_ * height_ > kMaxCells) {
    throw std::invalid_argument("correlative target too large: " + std::to_string(width_) + " x " +
                                std::to_string(height_) + " cells (crop the points)");
  }
  // The finest grid: each cell the likelihood of its centre under the nearest point, from a
  // table over the squared distance (no exp per cell). The table falls as its index grows (to 0
  // at its end: the kernel reaches 3σ), so each cell first keeps the least index of any point's
  // kernel over it, distances beyond the kernel clamped to its end (a branch-free min of small
  // integers, which vectorises), and reads the table once: the same grid as the largest table
  // value per point, but a loop closure's 11-keyframe submap built in 0.87 ms instead of 1.47
  // (bench_correlative).
  constexpr int kTable = 1024;
  const double max_d2 = (reach + 0.5) * (reach + 0.5) * res * res * 2.0;
  std::array<std::uint8_t, kTable + 1> table{};
  for (int i = 0; i <= kTable; ++i) {
    const double d2 = max_d2 * i / kTable;
    table[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(
        std::lround(255.0 * std::exp(-d2 / (2.0 * settings.sigma * settings.sigma))));
  }
  const std::size_t cells = width_ * height_;
  margin_ = static_cast<int>(std::min(std::ceil(settings.linear_window / res), double{kMaxMargin}));
  const auto margin = static_cast<std::size_t>(margin_);
  stride_ = width_ + margin;
  level_size_ = (height_ + 2 * margin) * stride_ + margin;
  cells_.reset(new std::uint8_t[level_size_ * levels_]());  // the margins stay 0
  // Each point's kernel row by row, its columns' squared offsets computed once, the table
  // index by one multiplication (nearer_row). The rows are whole blocks of columns; those
  // beyond the kernel write the table's end (no change), up to a block past the grid's last
  // cell.
  std::vector<std::int16_t> nearest(cells + kKernelBlock, kTable);
  const auto columns = static_cast<std::size_t>(2 * reach + 1);
  std::vector<double> dx2((columns + kKernelBlock - 1) / kKernelBlock * kKernelBlock, 2.0 * max_d2);
  const double to_table = kTable / max_d2;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    const Eigen::Vector2i c = cell(p);
    for (int k = 0; k <= 2 * reach; ++k) {
      const double dx = (origin_.x() + (c.x() - reach + k + 0.5) * res) - p.x();
      dx2[static_cast<std::size_t>(k)] = dx * dx;
    }
    for (int y = c.y() - reach; y <= c.y() + reach; ++y) {
      const double dy = (origin_.y() + (y + 0.5) * res) - p.y();
      const double dy2 = dy * dy;
      std::int16_t* row = nearest.data() + static_cast<std::size_t>(y) * width_ +
                          static_cast<std::size_t>(c.x() - reach);
      nearer_row(row, dx2, dy2, max_d2, to_table);
    }
  }
  const std::size_t width = width_, height = height_, stride = stride_;
  for (std::size_t y = 0; y < height; ++y) {
    std::uint8_t* row = cells_.get() + origin_index(0) + y * stride;
    const std::int16_t* from = nearest.data() + y * width;
    for (std::size_t x = 0; x < width; ++x) row[x] = table[static_cast<std::size_t>(from[x])];
  }
  // Level h holds the maximum of level h−1 over 2×2 of its own cells 2^(h−1) apart, so over
  // 2^h × 2^h finest cells: along rows into level h, then along its columns in place (row y
  // takes row y + s, which is not yet changed). The sizes are local: a byte store may alias a
  // member, which would reload it per cell and keep the loops from vectorising (they were
  // half of building a place's grid).
  for (int h = 1; h < levels_; ++h) {
    const std::size_t s = std::size_t{1} << (h - 1);
    const std::uint8_t* prev = cells_.get() + origin_index(h - 1);
    std::uint8_t* level = cells_.get() + origin_index(h);
    for (std::size_t y = 0; y < height; ++y) {
      const std::uint8_t* in = prev + y * stride;
      std::uint8_t* out = level + y * stride;
      for (std::size_t x = 0; x + s < width; ++x) out[x] = std::max(in[x], in[x + s]);
      for (std::size_t x = width > s ? width - s : 0; x < width; ++x) out[x] = in[x];
    }
    for (std::size_t y = 0; y + s < height; ++y) {
      std::uint8_t* out = level + y * stride;
      const std::uint8_t* below = level + (y + s) * stride;
      for (std::size_t x = 0; x < width; ++x) out[x] = std::max(out[x], below[x]);
    }
  }
}

std::size_t CorrelativeTarget::origin_index(int level) const {
  return static_cast<std::size_t>(level) * level_size_ +
         static_cast<std::size_t>(margin_) * (stride_ + 1);
}

const std::uint8_t* CorrelativeTarget::level(int level) const {
  return cells_ ? cells_.get() + origin_index(level) : nullptr;
}

std::uint8_t CorrelativeTarget::value(int level, int x, int y) const {
  if (x < 0 || y < 0 || static_cast<std::size_t>(x) >= width_ ||
      static_cast<std::size_t>(y) >= height_)
    return 0;
  return this->level(level)[static_cast<std::size_t>(y) * stride_ + static_cast<std::size_t>(x)];
}

CorrelativeMatch match(const CorrelativeTarget& target, const std::vector<Eigen::Vector2d>& source,
                       const SE2& prior, const RivalSearch& rivals, std::optional<double> min_score,
                       const std::vector<std::uint8_t>& weights) {
  return run(target, source, weights, prior, rivals,
             min_score.value_or(target.settings().min_score),
             [](Search& search, std::uint32_t floor, const auto& allowed) {
               return search.branch_and_bound(floor, allowed);
             });
}

CorrelativeMatch match_exhaustive(const CorrelativeTarget& target,
                                  const std::vector<Eigen::Vector2d>& source, const SE2& prior,
                                  const RivalSearch& rivals,
                                  const std::vector<std::uint8_t>& weights) {
  return run(target, source, weights, prior, rivals, target.settings().min_score,
             [](Search& search, std::uint32_t floor, const auto& allowed) {
               return search.exhaustive(floor, allowed);
             });
}

}  // namespace a1slam
