#include "a1slam/localizer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "a1slam/config.hpp"
#include "settings_check.hpp"

namespace a1slam {

namespace {

// Poses the motion model looks back over; older ones are dropped so memory stays flat.
constexpr std::size_t kRecentPoses = 32;

}  // namespace

void validate(const LocalizationSettings& s) {
  using settings_check::positive;
  const auto share = settings_check::unit_interval;
  const auto require = [](bool ok, const char* field, const char* rule) {
    settings_check::require(ok, (std::string("localization.") + field).c_str(), rule);
  };
  require(positive(s.submap_radius), "submap_radius", "must be > 0");
  require(s.submap_keyframes >= 1, "submap_keyframes", "must be >= 1");
  require(positive(s.max_fitness), "max_fitness", "must be > 0");
  require(share(s.min_inlier_ratio), "min_inlier_ratio", "must be in 0..1");
  require(s.lost_after >= 1, "lost_after", "must be >= 1");
  require(positive(s.search_resolution) && s.search_resolution >= 0.01, "search_resolution",
          "must be at least 0.01");
  require(share(s.search_min_score), "search_min_score", "must be in 0..1");
  require(share(s.search_max_ambiguity), "search_max_ambiguity", "must be in 0..1");
  require(s.search_interval >= 1, "search_interval", "must be >= 1");
  require(s.search_hypotheses >= 2, "search_hypotheses", "must be >= 2");
  require(s.hypothesis_scans >= 1, "hypothesis_scans", "must be >= 1");
  require(share(s.hypothesis_margin), "hypothesis_margin", "must be in 0..1");
  require(share(s.hypothesis_min_inliers), "hypothesis_min_inliers", "must be in 0..1");
  require(positive(s.hypothesis_max_fitness), "hypothesis_max_fitness", "must be > 0");
}

const char* to_string(LocalizationStatus status) {
  switch (status) {
    case LocalizationStatus::tracked:
      return "tracked";
    case LocalizationStatus::found:
      return "found";
    case LocalizationStatus::predicted:
      return "predicted";
    case LocalizationStatus::skipped:
      return "skipped";
    case LocalizationStatus::lost:
      break;
  }
  return "lost";
}

LocalizationMap LocalizationMap::from_keyframes(const std::vector<MapKeyframe>& keyframes) {
  LocalizationMap map;
  for (const auto& k : keyframes) {
    if (!k.scan || k.scan->points.empty()) continue;
    map.poses.push_back(k.pose);
    map.scans.push_back(k.scan->points_in());
  }
  return map;
}

LocalizationMap LocalizationMap::from_grid(const OccupancyImage& grid, double spacing,
                                           double range_max, int beams) {
  if (!(spacing > 0.0) || !(range_max > 0.0) || beams < 8)
    throw std::invalid_argument("from_grid: spacing and range_max must be > 0, beams >= 8");
  if (grid.width <= 0 || grid.height <= 0 ||
      grid.cells.size() != static_cast<std::size_t>(grid.width) * grid.height)
    throw std::invalid_argument("from_grid: the grid's cells do not match its size");
  using Cell = OccupancyGrid::Cell;
  const int step = std::max(1, static_cast<int>(std::lround(spacing / grid.resolution)));
  const int max_steps = static_cast<int>(std::ceil(range_max / grid.resolution));
  LocalizationMap map;
  for (int vy = step / 2; vy < grid.height; vy += step) {
    for (int vx = step / 2; vx < grid.width; vx += step) {
      if (grid.at(vx, vy) != Cell::free) continue;
      const Eigen::Vector2d view =
          grid.origin + grid.resolution * Eigen::Vector2d(vx + 0.5, vy + 0.5);
      std::vector<Eigen::Vector2d> points;
      int last_x = -1, last_y = -1;
      for (int b = 0; b < beams; ++b) {
        const double angle = 2.0 * M_PI * b / beams;
        const double dx = std::cos(angle), dy = std::sin(angle);
        // Cell by cell along the ray (Amanatides and Woo): the first occupied cell is the hit;
        // unknown space ends the ray unseen.
        int x = vx, y = vy;
        const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
        // In cells along the ray: to the next vertical and horizontal border (half a cell
        // from the centre), and between borders.
        const double dt_x = std::abs(dx) > 1e-12 ? 1.0 / std::abs(dx) : 1e300;
        const double dt_y = std::abs(dy) > 1e-12 ? 1.0 / std::abs(dy) : 1e300;
        double t_x = 0.5 * dt_x, t_y = 0.5 * dt_y;
        for (int n = 0; n < 2 * max_steps; ++n) {
          if (t_x < t_y) {
            x += sx;
            if (t_x > max_steps) break;
            t_x += dt_x;
          } else {
            y += sy;
            if (t_y > max_steps) break;
            t_y += dt_y;
          }
          if (x < 0 || y < 0 || x >= grid.width || y >= grid.height) break;
          const Cell c = grid.at(x, y);
          if (c == Cell::unknown) break;
          if (c == Cell::occupied) {
            if (x != last_x || y != last_y) {  // neighbouring beams often hit the same cell
              points.push_back(grid.origin + grid.resolution * Eigen::Vector2d(x + 0.5, y + 0.5) -
                               view);
              last_x = x;
              last_y = y;
            }
            break;
          }
        }
      }
      if (points.size() < 20) continue;  // a view of almost nothing is no target
      map.poses.emplace_back(view.x(), view.y(), 0.0);
      map.scans.push_back(std::move(points));
    }
  }
  return map;
}

// The registration target made of the saved keyframes nearest a pose, in the frame of the
// nearest of them (a frame near the scans, as a registration target's bearing table expects).
struct Localizer::Submap {
  std::vector<std::size_t> keyframes;  // sorted
  SE2 T_map_submap;
  Eigen::Vector2d built_for;  // the guess it was chosen for
  PreparedScan target;
};

namespace {
// m: a submap serves guesses this near the one it was chosen for. Its keyframes, a few tenths
// of a metre apart, cover that; choosing anew for every scan rebuilt it every third or fourth.
constexpr double kSubmapReuse = 0.5;
}  // namespace

Localizer::Localizer(LocalizationMap map, const SlamConfig& config, std::optional<SE2> initial)
    : map_(std::move(map)),
      settings_(config.localization),
      preprocess_(config.preprocess),
      gicp_(config.gicp),
      parallel_(config.threads),
      motion_(config.motion, config.prior),
      max_gap_(config.motion.max_gap),
      use_odometry_(config.motion.use_odometry) {
  config.validate();
  if (map_.size() == 0) throw std::invalid_argument("the map to localize in has no keyframes");
  // The whole map as one correlative target, searched around its centre far enough to
  // cover all of it, at every turn.
  std::vector<Eigen::Vector2d> points;
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  for (std::size_t i = 0; i < map_.size(); ++i) {
    for (const auto& p : map_.scans[i]) {
      const Eigen::Vector2d q = map_.poses[i] * p;
      points.push_back(q);
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  if (points.empty()) throw std::invalid_argument("the map to localize in has no points");
  map_centre_ = 0.5 * (lo + hi);
  CorrelativeSettings search = config.correlative;
  search.resolution = settings_.search_resolution;
  search.linear_window = 0.5 * (hi - lo).maxCoeff() + 1.0;
  search.angular_window_deg = 180.0;
  search.min_score = settings_.search_min_score;
  whole_map_ = std::make_unique<CorrelativeTarget>(points, search);
  if (initial) set_pose(*initial);
}

Localizer::~Localizer() = default;

void Localizer::add_imu(double time, double yaw_rate) {
  motion_.add_imu(time, yaw_rate, recent_.size() > 0 ? recent_.time(recent_.size() - 1) : time);
}

void Localizer::set_pose(const SE2& pose) {
  pending_pose_ = pose;
  known_ = true;
  misses_ = 0;
  recent_ = PoseGraph();
  motion_.set_last_scan(std::nullopt, false, false);  // no velocity across the jump
}

void Localizer::remember(double time, const SE2& pose, const std::optional<SE2>& odometry,
                         bool registered) {
  if (recent_.size() >= kRecentPoses) {
    PoseGraph kept;
    for (std::size_t i = recent_.size() - kRecentPoses / 2; i < recent_.size(); ++i)
      kept.add_pose(recent_.time(i), recent_.pose(i), false);
    recent_ = std::move(kept);
  }
  recent_.add_pose(time, pose, false);
  motion_.set_last_scan(odometry, registered, registered);
}

std::optional<RegistrationResult> Localizer::register_near(const PreparedScan& scan,
                                                           const SE2& guess) {
  if (submap_ && (submap_->built_for - guess.translation()).norm() <= kSubmapReuse)
    return register_in(*submap_, scan, guess);
  // The nearest saved keyframes within the radius.
  std::vector<std::pair<double, std::size_t>> near;
  for (std::size_t i = 0; i < map_.size(); ++i) {
    const double d = (map_.poses[i].translation() - guess.translation()).norm();
    if (d <= settings_.submap_radius) near.emplace_back(d, i);
  }
  if (near.empty()) return std::nullopt;
  const std::size_t n = std::min(near.size(), static_cast<std::size_t>(settings_.submap_keyframes));
  std::partial_sort(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(n), near.end());
  std::vector<std::size_t> chosen;
  for (std::size_t i = 0; i < n; ++i) chosen.push_back(near[i].second);
  const std::size_t nearest = chosen.front();
  std::sort(chosen.begin(), chosen.end());
  if (!submap_ || submap_->keyframes != chosen) {
    auto submap = std::make_unique<Submap>();
    submap->keyframes = chosen;
    submap->T_map_submap = map_.poses[nearest];
    submap->built_for = guess.translation();
    const SE2 T_submap_map = submap->T_map_submap.inverse();
    std::vector<SubmapSweep> sweeps;
    for (const std::size_t k : chosen) {
      const SE2 T_submap_k = T_submap_map * map_.poses[k];
      SubmapSweep& sweep = sweeps.emplace_back(SubmapSweep{T_submap_k.translation(), {}});
      sweep.points.reserve(map_.scans[k].size());
      for (const auto& p : map_.scans[k]) sweep.points.push_back(T_submap_k * p);
    }
    submap->target = prepare_submap(sweeps, preprocess_);
    submap_ = std::move(submap);
  }
  return register_in(*submap_, scan, guess);
}

RegistrationResult Localizer::register_in(const Submap& submap, const PreparedScan& scan,
                                          const SE2& guess) const {
  RegistrationResult r =
      register_scans(submap.target, scan, submap.T_map_submap.inverse() * guess, gicp_, &parallel_);
  r.T_target_source = submap.T_map_submap * r.T_target_source;  // into the map frame
  return r;
}

std::optional<SE2> Localizer::search_whole_map(const PreparedScan& scan,
                                               LocalizationResult* result) {
  ++stats_.searches;
  result->searched = true;
  result->search = match(
      *whole_map_, scan.points, SE2(map_centre_.x(), map_centre_.y(), 0.0),
      {static_cast<std::size_t>(settings_.search_hypotheses - 1), settings_.search_max_ambiguity});
  const CorrelativeMatch& m = result->search;
  if (!m.found) return std::nullopt;
  if (m.distinct_score > settings_.search_max_ambiguity * m.score) {
    hypotheses_ = {{m.T_target_source}};
    for (const CorrelativeRival& rival : m.rivals) {
      if (rival.score > settings_.search_max_ambiguity * m.score)
        hypotheses_.push_back({rival.T_target_source});
    }
    return std::nullopt;
  }
  return m.T_target_source;
}

std::optional<RegistrationResult> Localizer::registered_as_measured(const PreparedScan& scan,
                                                                    const RegistrationResult& r) {
  if (!preprocess_.deskew) return std::nullopt;
  const std::optional<Eigen::Vector3d> correction = motion_.sweep_correction(scan, {&r});
  if (!correction) return std::nullopt;
  const std::optional<Eigen::Vector3d> twist = motion_.measured_sweep_twist(scan, *correction);
  if (!twist) return std::nullopt;
  std::optional<RegistrationResult> again =
      register_near(redeskew(scan, SweepMotion{*twist, {}}), r.T_target_source);
  return good(again) ? again : std::nullopt;
}

std::optional<RegistrationResult> Localizer::register_predicted(const Scan& scan,
                                                                const Prediction& prediction,
                                                                LocalizationResult* result) {
  const PreparedScan prepared =
      preprocess(scan, preprocess_, motion_.sweep_motion(prediction.twist, scan));
  std::optional<RegistrationResult> registered = register_near(prepared, prediction.pose);
  if (good(registered)) {
    if (auto again = registered_as_measured(prepared, *registered)) registered = again;
  }
  if (registered) result->registration = *registered;
  return registered;
}

void Localizer::regained() {
  known_ = true;
  misses_ = 0;
  if (tracking_lost_) ++stats_.relocalized;
  tracking_lost_ = false;
}

bool Localizer::good(const std::optional<RegistrationResult>& r) const {
  return r && r->ok() && r->fitness <= settings_.max_fitness &&
         r->inlier_ratio >= settings_.min_inlier_ratio;
}

std::optional<RegistrationResult> Localizer::follow_hypotheses(const Scan& scan,
                                                               const PreparedScan& searched) {
  std::vector<std::pair<Hypothesis, RegistrationResult>> alive;
  for (Hypothesis h : hypotheses_) {
    // Each hypothesis moves (and deskews the scan) at the velocity of its own last two poses:
    // a turning robot's scan, undeskewed, matches poorly everywhere.
    const double dt = h.scans > 0 ? scan.timestamp - h.time : 0.0;
    const SE2 guess = h.pose * SE2::exp(h.twist * dt);
    const PreparedScan deskewed =
        h.scans == 0 ? searched
                     : preprocess(scan, preprocess_, motion_.sweep_motion(h.twist, scan));
    const auto r = register_near(deskewed, guess);
    if (!good(r)) continue;
    const SE2 pose = r->T_target_source;
    const bool same = std::any_of(alive.begin(), alive.end(), [&](const auto& other) {
      return (other.first.pose.translation() - pose.translation()).norm() <
             whole_map_->settings().distinct_distance;
    });
    if (same) continue;  // both converged to one place
    if (dt > 0.0 && dt <= max_gap_) h.twist = h.pose.between(pose).log() / dt;
    h.pose = pose;
    h.time = scan.timestamp;
    h.unmatched = 1.0 - r->inlier_ratio;
    ++h.scans;
    alive.emplace_back(h, *r);
  }
  hypotheses_.clear();
  if (alive.empty()) return std::nullopt;
  if (alive.front().first.scans < settings_.hypothesis_scans) {  // all were followed as long
    for (const auto& [h, r] : alive) hypotheses_.push_back(h);
    return std::nullopt;
  }
  // Fitness does not tell them apart (a wrong place's few matched points can fit as closely);
  // the share of the scan left unmatched does, at the last scan: the first two are deskewed
  // with no velocity or one from a single step, and a turning robot's match poorly anywhere.
  std::sort(alive.begin(), alive.end(),
            [](const auto& a, const auto& b) { return a.first.unmatched < b.first.unmatched; });
  const RegistrationResult& chosen = alive.front().second;
  const bool clear =
      alive.size() == 1 ||
      alive.front().first.unmatched <= settings_.hypothesis_margin * alive[1].first.unmatched;
  if (clear && chosen.inlier_ratio >= settings_.hypothesis_min_inliers &&
      chosen.fitness <= settings_.hypothesis_max_fitness)
    return chosen;
  return std::nullopt;  // truly ambiguous, or no close match: searched again
}

LocalizationResult Localizer::add_scan(const Scan& scan, const std::optional<SE2>& given) {
  const auto start = std::chrono::steady_clock::now();
  // As in mapping, a log's odometry only when asked for: a corrected CARMEN log's odometry
  // fields are its reference poses.
  const std::optional<SE2> odometry = use_odometry_ ? given : std::nullopt;
  LocalizationResult result;
  result.time = scan.timestamp;
  if (!std::isfinite(scan.timestamp) ||
      (recent_.size() > 0 && !(scan.timestamp > recent_.time(recent_.size() - 1)))) {
    result.status = LocalizationStatus::skipped;
    count(result.status);
    return result;
  }
  if (known_) {
    const Prediction prediction =
        pending_pose_ ? Prediction{*pending_pose_, Eigen::Vector3d::Zero(), std::nullopt, false}
                      : motion_.predict(recent_, scan.timestamp, odometry);
    pending_pose_.reset();
    const std::optional<RegistrationResult> registered =
        register_predicted(scan, prediction, &result);
    if (good(registered)) {
      result.status = LocalizationStatus::tracked;
      result.pose = registered->T_target_source;
      misses_ = 0;
    } else {
      result.status = LocalizationStatus::predicted;
      result.pose = prediction.pose;
      if (++misses_ >= settings_.lost_after) {  // lost: the next scan searches the whole map
        known_ = false;
        tracking_lost_ = true;
        scans_since_search_ = 0;
      }
    }
  } else if (hypotheses_.empty() && scans_since_search_++ % settings_.search_interval != 0) {
    result.status = LocalizationStatus::lost;
    // With odometry the pose is dead-reckoned from the last one placed, and a scan that
    // registers near it takes tracking up again before the next whole-map search (intel's
    // second half in its first: 80 -> 88 % of the scans near the mapped path within 0.1 m,
    // most losses there a few scans that saw mostly unmapped rooms).
    if (odometry && recent_.size() > 0) {
      const std::optional<RegistrationResult> registered =
          register_predicted(scan, motion_.predict(recent_, scan.timestamp, odometry), &result);
      if (good(registered)) {
        result.status = LocalizationStatus::tracked;
        result.pose = registered->T_target_source;
        regained();
      }
    }
  } else {
    const PreparedScan prepared = preprocess(scan, preprocess_);
    std::optional<RegistrationResult> refined;
    if (hypotheses_.empty()) {
      const auto found = search_whole_map(prepared, &result);
      if (found) refined = register_near(prepared, *found);
    }
    if (!hypotheses_.empty()) refined = follow_hypotheses(scan, prepared);
    if (refined) result.registration = *refined;
    if (good(refined)) {
      result.status = LocalizationStatus::found;
      result.pose = refined->T_target_source;
      regained();
      recent_ = PoseGraph();  // no velocity across a search (remember() below sets the rest)
    } else {
      result.status = LocalizationStatus::lost;
    }
  }
  count(result.status);
  if (result.status != LocalizationStatus::lost) {  // (skipped scans returned above)
    remember(scan.timestamp, result.pose, odometry, result.status != LocalizationStatus::predicted);
    trajectory_.push_back(scan.timestamp, result.pose);
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

void Localizer::count(LocalizationStatus status) {
  ++stats_.scans;
  switch (status) {
    case LocalizationStatus::tracked:
      ++stats_.tracked;
      break;
    case LocalizationStatus::found:
      ++stats_.found;
      break;
    case LocalizationStatus::predicted:
      ++stats_.predicted;
      break;
    case LocalizationStatus::lost:
      ++stats_.lost;
      break;
    case LocalizationStatus::skipped:
      ++stats_.skipped;
      break;
  }
}

}  // namespace a1slam
