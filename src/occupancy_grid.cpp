#include "a1slam/occupancy_grid.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <stdexcept>

namespace a1slam {

namespace {
double log_odds_of(double p) { return std::log(p / (1.0 - p)); }
}  // namespace

std::vector<Eigen::Vector2d> MapScan::points_in(const SE2& T) const {
  std::vector<Eigen::Vector2d> moved;
  moved.reserve(points.size());
  for (const auto& p : points) moved.push_back(T * p.cast<double>());
  return moved;
}

MapScan make_map_scan(const Scan& raw, const std::vector<Eigen::Vector2d>& points) {
  MapScan out;
  out.points.reserve(points.size());
  for (const auto& p : points) out.points.push_back(p.cast<float>());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const double r = raw.ranges[i];
    if (std::isfinite(r) && raw.metadata.range_max > 0.0 && r >= raw.metadata.range_max &&
        std::isfinite(raw.angles[i])) {
      out.no_return.emplace_back(static_cast<float>(std::cos(raw.angles[i])),
                                 static_cast<float>(std::sin(raw.angles[i])));
    }
  }
  return out;
}

OccupancyGrid::OccupancyGrid(const GridSettings& settings) : settings_(settings) {
  const auto in_unit = [](double p) { return p > 0.0 && p < 1.0; };
  if (!(settings.resolution > 0.0) || !in_unit(settings.hit_probability) ||
      !in_unit(settings.miss_probability) || !in_unit(settings.occupied_threshold) ||
      !in_unit(settings.free_threshold) || !(settings.clamp > 0.0)) {
    throw std::invalid_argument(
        "GridSettings: resolution and clamp must be positive, probabilities in (0, 1)");
  }
  hit_ = log_odds_of(settings.hit_probability);
  miss_ = log_odds_of(settings.miss_probability);
}

double OccupancyGrid::probability(int ix, int iy) const {
  return 1.0 - 1.0 / (1.0 + std::exp(static_cast<double>(cells_[index(ix, iy)])));
}

OccupancyGrid::Cell OccupancyGrid::state(int ix, int iy) const {
  const float l = cells_[index(ix, iy)];
  if (l == 0.0f) return Cell::unknown;
  const double p = probability(ix, iy);
  if (p > settings_.occupied_threshold) return Cell::occupied;
  if (p < settings_.free_threshold) return Cell::free;
  return Cell::unknown;
}

Eigen::Vector2i OccupancyGrid::cell_index(const Eigen::Vector2d& world) const {
  const Eigen::Vector2d rel = (world - origin_) / settings_.resolution;
  return {static_cast<int>(std::floor(rel.x())), static_cast<int>(std::floor(rel.y()))};
}

bool OccupancyGrid::cell_of(const Eigen::Vector2d& world, int* ix, int* iy) const {
  const Eigen::Vector2i c = cell_index(world);
  if (c.x() < 0 || c.y() < 0 || c.x() >= width_ || c.y() >= height_) return false;
  *ix = c.x();
  *iy = c.y();
  return true;
}

Eigen::Vector2d OccupancyGrid::cell_center(int ix, int iy) const {
  return origin_ + settings_.resolution * Eigen::Vector2d(ix + 0.5, iy + 0.5);
}

void OccupancyGrid::ensure_contains(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  const double r = settings_.resolution;
  if (width_ > 0) {
    const Eigen::Vector2d top = origin_ + r * Eigen::Vector2d(width_, height_);
    if ((lo.array() >= origin_.array()).all() && (hi.array() < top.array()).all()) return;
  }
  // Grow with a margin, keeping cell boundaries aligned to the old grid.
  const double margin = 5.0;
  Eigen::Vector2d new_lo = lo.array() - margin, new_hi = hi.array() + margin;
  if (width_ > 0) {
    new_lo = new_lo.cwiseMin(origin_);
    new_hi = new_hi.cwiseMax(origin_ + r * Eigen::Vector2d(width_, height_));
    new_lo = origin_ - r * ((origin_ - new_lo) / r).array().ceil().matrix();
  } else {
    new_lo = r * (new_lo / r).array().floor().matrix();
  }
  // Sized in doubles first: a pose at 1e20 m must be refused, not overflow an int.
  const double cols = std::ceil((new_hi.x() - new_lo.x()) / r),
               rows = std::ceil((new_hi.y() - new_lo.y()) / r);
  const double mib = cols * rows * sizeof(float) / (1024.0 * 1024.0);
  if (!(mib <= settings_.max_memory_mib) || cols > INT_MAX || rows > INT_MAX) {
    throw MapTooLarge(fmt::format(
        "the map would span {:.0f} x {:.0f} m ({:.0f} MiB at {} m per cell), more than "
        "map.max_memory_mib = {:g}: a pose far from the others, or map.resolution too fine",
        new_hi.x() - new_lo.x(), new_hi.y() - new_lo.y(), mib, r, settings_.max_memory_mib));
  }
  const int w = static_cast<int>(cols), h = static_cast<int>(rows);
  std::vector<float> cells(static_cast<std::size_t>(w) * h, 0.0f);
  const int dx = static_cast<int>(std::lround((origin_.x() - new_lo.x()) / r));
  const int dy = static_cast<int>(std::lround((origin_.y() - new_lo.y()) / r));
  for (int y = 0; y < height_; ++y) {
    std::copy_n(
        cells_.begin() + static_cast<std::ptrdiff_t>(index(0, y)), width_,
        cells.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(y + dy) * w + dx));
  }
  cells_ = std::move(cells);
  origin_ = new_lo;
  width_ = w;
  height_ = h;
}

void OccupancyGrid::trace(const Eigen::Vector2i& from, const Eigen::Vector2i& to, bool hit) {
  // Bresenham's line: every cell before the end is passed through (a miss), the end is hit.
  int x = from.x(), y = from.y();
  const int dx = std::abs(to.x() - x), dy = -std::abs(to.y() - y);
  const int sx = x < to.x() ? 1 : -1, sy = y < to.y() ? 1 : -1;
  int err = dx + dy;
  const auto clamp = static_cast<float>(settings_.clamp);
  while (x != to.x() || y != to.y()) {
    float& c = cells_[index(x, y)];
    c = std::max(-clamp, c + static_cast<float>(miss_));
    const int e2 = 2 * err;
    if (e2 >= dy) err += dy, x += sx;
    if (e2 <= dx) err += dx, y += sy;
  }
  float& end = cells_[index(x, y)];
  end = hit ? std::min(clamp, end + static_cast<float>(hit_))
            : std::max(-clamp, end + static_cast<float>(miss_));
}

void OccupancyGrid::insert(const SE2& T_world_scan, const MapScan& scan) {
  if (!T_world_scan.is_finite()) return;
  const Eigen::Vector2d origin = T_world_scan.translation();
  std::vector<std::pair<Eigen::Vector2d, bool>> ends;
  ends.reserve(scan.points.size() + scan.no_return.size());
  for (const auto& p : scan.points) {
    const Eigen::Vector2d local = p.cast<double>();
    if (!local.allFinite()) continue;
    const double range = local.norm();
    if (range > settings_.max_range)
      ends.emplace_back(T_world_scan * (local * (settings_.max_range / range)), false);
    else
      ends.emplace_back(T_world_scan * local, true);
  }
  if (settings_.no_return_range > 0.0) {
    for (const auto& d : scan.no_return) {
      if (d.allFinite())
        ends.emplace_back(T_world_scan * (d.cast<double>() * settings_.no_return_range), false);
    }
  }
  if (ends.empty()) return;
  Eigen::Vector2d lo = origin, hi = origin;
  for (const auto& [end, hit] : ends) {
    lo = lo.cwiseMin(end);
    hi = hi.cwiseMax(end);
  }
  ensure_contains(lo, hi);
  const Eigen::Vector2i start = cell_index(origin);
  for (const auto& [end, hit] : ends) trace(start, cell_index(end), hit);
}

namespace {
void insert_or_leave_out(OccupancyGrid* grid, const MapKeyframe& keyframe, LeftOut* left_out) {
  if (!keyframe.scan) return;
  try {
    grid->insert(keyframe.pose, *keyframe.scan);
  } catch (const std::exception& e) {  // MapTooLarge, or memory the machine does not have
    if (left_out->count++ == 0) left_out->reason = e.what();
  }
}
}  // namespace

OccupancyGrid build_grid(const std::vector<MapKeyframe>& keyframes, const GridSettings& settings,
                         LeftOut* left_out) {
  OccupancyGrid grid(settings);
  LeftOut ignored;
  for (const auto& k : keyframes) insert_or_leave_out(&grid, k, left_out ? left_out : &ignored);
  return grid;
}

MapBuilder::MapBuilder(const GridSettings& settings, double rebuild_shift)
    : settings_((OccupancyGrid(settings), settings)),
      rebuild_shift_(rebuild_shift),
      thread_([this] { work(); }) {}

MapBuilder::~MapBuilder() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void MapBuilder::submit(std::vector<MapKeyframe> keyframes) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_ = std::move(keyframes);  // only the newest snapshot matters
    has_pending_ = true;
  }
  wake_.notify_one();
}

std::shared_ptr<const OccupancyGrid> MapBuilder::latest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

bool MapBuilder::wait_idle_for(double seconds) {
  std::unique_lock<std::mutex> lock(mutex_);
  return idle_.wait_for(lock, std::chrono::duration<double>(seconds),
                        [this] { return !has_pending_ && !busy_; });
}

LeftOut MapBuilder::left_out() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return left_out_;
}

void MapBuilder::wait_idle() {
  std::unique_lock<std::mutex> lock(mutex_);
  idle_.wait(lock, [this] { return !has_pending_ && !busy_; });
}

void MapBuilder::work() {
  OccupancyGrid grid(settings_);
  std::vector<MapKeyframe> inserted;  // keyframes in `grid`, with the poses they were drawn at
  LeftOut left_out;
  while (true) {
    std::vector<MapKeyframe> snapshot;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return has_pending_ || stop_; });
      if (stop_) return;
      snapshot = std::move(pending_);
      has_pending_ = false;
      busy_ = true;
    }
    // Rebuild when keyframes already drawn have moved (a global solve); else add the new ones.
    bool moved = snapshot.size() < inserted.size();
    for (std::size_t i = 0; i < inserted.size() && !moved; ++i) {
      moved = snapshot[i].scan != inserted[i].scan ||
              (snapshot[i].pose.translation() - inserted[i].pose.translation()).norm() >
                  rebuild_shift_ ||
              std::abs(normalize_angle(snapshot[i].pose.theta() - inserted[i].pose.theta())) >
                  rebuild_shift_;
    }
    if (moved) {
      grid = OccupancyGrid(settings_);
      inserted.clear();
      left_out = {};
    }
    for (std::size_t i = inserted.size(); i < snapshot.size(); ++i) {
      insert_or_leave_out(&grid, snapshot[i], &left_out);
      inserted.push_back(snapshot[i]);
    }
    auto finished = std::make_shared<const OccupancyGrid>(grid);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      latest_ = std::move(finished);
      left_out_ = left_out;
      busy_ = false;
    }
    idle_.notify_all();
  }
}

}  // namespace a1slam
