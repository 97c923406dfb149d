// occupancy_grid.hpp — a log-odds occupancy grid built by ray casting scans from their poses,
// growing as the robot explores, and a builder that keeps one up to date on its own thread.
#pragma once

#include <Eigen/Core>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "a1slam/scan.hpp"
#include "a1slam/se2.hpp"

namespace a1slam {

struct GridSettings {
  double resolution = 0.05;       ///< m per cell
  double hit_probability = 0.7;   ///< P(occupied) added by a beam ending in a cell
  double miss_probability = 0.4;  ///< P(occupied) added by a beam passing through a cell
  double clamp = 5.0;             ///< |log odds| limit, so the map can change its mind
  double no_return_range = 4.0;   ///< m of free space traced along beams with no return (0: none)
  double max_range = 30.0;        ///< m; longer returns are traced as free up to here, no hit
  double occupied_threshold = 0.65;  ///< P above which a cell is occupied (map_server's default)
  double free_threshold = 0.196;     ///< P below which a cell is free (map_server's default)
  double max_memory_mib = 512.0;     ///< largest grid (4 bytes a cell): beyond it, a MapTooLarge
};

/// A scan that would grow the grid beyond `max_memory_mib` (a pose far from the rest, or a
/// resolution too fine for the area): the grid is left as it was.
struct MapTooLarge : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A scan for mapping: its points and the directions of its beams with no return, in the
/// sensor frame.
struct MapScan {
  std::vector<Eigen::Vector2f> points;     ///< m
  std::vector<Eigen::Vector2f> no_return;  ///< unit vectors

  /// The points in double precision, moved by `T` (into the frame it maps the scan's to).
  std::vector<Eigen::Vector2d> points_in(const SE2& T = SE2()) const;
};

/// A map scan from a raw scan: `points` (sensor frame, usually deskewed), and the directions
/// of the raw scan's beams at or beyond its range limit (no return: free space).
MapScan make_map_scan(const Scan& raw, const std::vector<Eigen::Vector2d>& points);

class OccupancyGrid {
 public:
  enum class Cell : std::uint8_t { unknown, free, occupied };

  /// Throws std::invalid_argument for a non-positive resolution or probabilities outside (0, 1).
  explicit OccupancyGrid(const GridSettings& settings = {});

  /// Ray casts a scan taken at `T_world_scan` into the grid. Throws MapTooLarge, leaving the
  /// grid unchanged, when it would have to grow beyond the settings' memory bound.
  void insert(const SE2& T_world_scan, const MapScan& scan);

  const GridSettings& settings() const { return settings_; }
  int width() const { return width_; }    ///< cells along x
  int height() const { return height_; }  ///< cells along y
  /// World position of the lower-left corner of cell (0, 0), m.
  Eigen::Vector2d origin() const { return origin_; }
  double log_odds(int ix, int iy) const { return cells_[index(ix, iy)]; }
  double probability(int ix, int iy) const;
  Cell state(int ix, int iy) const;
  /// Cell containing a world point, if inside the grid.
  bool cell_of(const Eigen::Vector2d& world, int* ix, int* iy) const;
  Eigen::Vector2d cell_center(int ix, int iy) const;
  bool empty() const { return width_ == 0; }

 private:
  std::size_t index(int ix, int iy) const { return static_cast<std::size_t>(iy) * width_ + ix; }
  void ensure_contains(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi);
  void trace(const Eigen::Vector2i& from, const Eigen::Vector2i& to, bool hit);
  Eigen::Vector2i cell_index(const Eigen::Vector2d& world) const;

  GridSettings settings_;
  double hit_ = 0.0, miss_ = 0.0;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  int width_ = 0, height_ = 0;
  std::vector<float> cells_;
};

/// Keyframes a grid could not take (MapTooLarge), and the first one's reason.
struct LeftOut {
  std::size_t count = 0;
  std::string reason;
};

/// One keyframe for the builder: its current pose and its scan (shared, never copied).
struct MapKeyframe {
  SE2 pose;
  std::shared_ptr<const MapScan> scan;
};

/// Keeps an occupancy grid up to date on its own thread. submit() hands over the keyframes
/// with their current poses and returns at once; new keyframes are added incrementally, and
/// when earlier poses moved by more than `rebuild_shift` (after a global solve) the grid is
/// rebuilt from all keyframes. latest() returns the newest finished grid. A keyframe the grid
/// cannot take (MapTooLarge) is left out and counted; the thread never dies of it.
class MapBuilder {
 public:
  explicit MapBuilder(const GridSettings& settings, double rebuild_shift = 0.02);
  ~MapBuilder();
  MapBuilder(const MapBuilder&) = delete;
  MapBuilder& operator=(const MapBuilder&) = delete;

  void submit(std::vector<MapKeyframe> keyframes);
  std::shared_ptr<const OccupancyGrid> latest() const;
  /// Blocks until everything submitted so far is in latest().
  void wait_idle();
  /// As wait_idle, for at most `seconds`; whether it is idle.
  bool wait_idle_for(double seconds);
  /// Keyframes the latest grid could not take.
  LeftOut left_out() const;

 private:
  void work();

  GridSettings settings_;
  double rebuild_shift_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::vector<MapKeyframe> pending_;
  bool has_pending_ = false, busy_ = false, stop_ = false;
  std::shared_ptr<const OccupancyGrid> latest_;
  LeftOut left_out_;
  std::thread thread_;
};

/// Builds a grid from keyframes in one go (the same as MapBuilder, on the calling thread).
/// Keyframes the grid cannot take are left out and counted in `left_out` when given.
OccupancyGrid build_grid(const std::vector<MapKeyframe>& keyframes, const GridSettings& settings,
                         LeftOut* left_out = nullptr);

}  // namespace a1slam
