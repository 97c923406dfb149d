// localizer.hpp — localization in a saved map: the map stays fixed and nothing is added to it.
// Each scan is registered by GICP against the saved keyframes near its predicted pose (a
// scan-to-map match); when the start is unknown or tracking is lost (the robot was carried
// off: a kidnapping), the correlative matcher searches the whole map, every turn, for the
// scan, and GICP refines what it finds.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "a1slam/correlative_matcher.hpp"
#include "a1slam/gicp.hpp"
#include "a1slam/motion_model.hpp"
#include "a1slam/occupancy_grid.hpp"
#include "a1slam/parallel.hpp"
#include "a1slam/trajectory.hpp"

namespace a1slam {

struct SlamConfig;

/// An occupancy grid as cells: row 0 at the origin's y, x to the right.
struct OccupancyImage {
  int width = 0, height = 0;
  double resolution = 0.05;                          ///< m per cell
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  ///< m, corner of cell (0, 0)
  std::vector<OccupancyGrid::Cell> cells;            ///< row by row
  OccupancyGrid::Cell at(int x, int y) const {
    return cells[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                 static_cast<std::size_t>(x)];
  }
};

/// How scans are localized (the other settings used: preprocess, gicp, motion, correlative).
struct LocalizationSettings {
  double submap_radius = 8.0;     ///< m; saved keyframes within this of the prediction ...
  int submap_keyframes = 20;      ///< ... the nearest this many of them are the scan's target
  double max_fitness = 0.05;      ///< m; a registration further off is a miss
  double min_inlier_ratio = 0.5;  ///< share of the scan's points a registration must match
  int lost_after = 3;  ///< misses in a row after which tracking is lost: the whole map is searched
  double search_resolution = 0.05;  ///< m, finest cell of the whole map's likelihood grid
  double search_min_score = 0.4;    ///< 0..1, score a whole-map match needs
  /// A clearly different pose scoring above this share of the best: the match is ambiguous
  /// (a symmetric room, a corridor) and not used; the next scan is searched again.
  double search_max_ambiguity = 0.9;
  /// While lost, the whole map is searched with the first scan and then with every this many
  /// (a search of a building costs tens of scans' time: the per-scan cost stays bounded).
  int search_interval = 5;
  /// An ambiguous search's best pose and its rivals scoring above search_max_ambiguity of it
  /// (at most search_hypotheses poses in all) are followed, each registered against the map
  /// near it, over hypothesis_scans scans (the search's own included); one that fails to
  /// register is dropped. A sole survivor is found; of several, the one whose share of the
  /// last scan left unmatched is at most hypothesis_margin of the next one's (else none: the
  /// place is taken as truly ambiguous, and the search goes on).
  int search_hypotheses = 6;
  int hypothesis_scans = 3;
  double hypothesis_margin = 0.5;
  /// The one decided for must also match its last scan closely: at least this share of its
  /// points, within hypothesis_max_fitness (m). Outside the map a scan's partial matches at
  /// wrong places register too (freiburg-079's second half: 0.5-0.8 of the points at
  /// 0.03-0.045 m), and one of several is not right for being the best of them.
  double hypothesis_min_inliers = 0.8;
  double hypothesis_max_fitness = 0.025;
};
void validate(const LocalizationSettings& settings);

/// A saved map to localize in: keyframes, each a pose in the map frame and its points (sensor
/// frame, in sweep order, as the run deskewed them).
struct LocalizationMap {
  std::vector<SE2> poses;
  std::vector<std::vector<Eigen::Vector2d>> scans;

  std::size_t size() const { return poses.size(); }
  /// From a run's map keyframes (a session's, or Pipeline::map_keyframes()).
  static LocalizationMap from_keyframes(const std::vector<MapKeyframe>& keyframes);
  /// From an occupancy grid (a map_server map of any SLAM system): views rendered from free
  /// cells every `spacing` m, each the occupied cells a 360° scan of `beams` beams there would
  /// hit within `range_max`, as keyframes.
  static LocalizationMap from_grid(const OccupancyImage& grid, double spacing = 1.0,
                                   double range_max = 20.0, int beams = 720);
};

enum class LocalizationStatus : std::uint8_t {
  /// registered against the saved keyframes near the prediction (while lost, with odometry:
  /// near the pose dead-reckoned from the last one placed)
  tracked,
  found,      ///< placed by a search of the whole map (the start, or after tracking was lost)
  predicted,  ///< registration failed: the motion model's pose
  lost,       ///< no pose: the whole-map search found nothing certain (or did not run)
  skipped,    ///< not after the previous scan in time: not localized
};
const char* to_string(LocalizationStatus status);

struct LocalizationResult {
  double time = 0.0;
  LocalizationStatus status = LocalizationStatus::lost;
  SE2 pose;                         ///< T_map_scan (not meaningful when lost)
  RegistrationResult registration;  ///< against the nearby keyframes (tracked, found)
  CorrelativeMatch search;          ///< the whole-map search, when one ran
  bool searched = false;            ///< a whole-map search ran for this scan
  double seconds = 0.0;             ///< wall time of add_scan
};

/// Counts over a localization run.
struct LocalizationStats {
  std::size_t scans = 0, tracked = 0, found = 0, predicted = 0, lost = 0, skipped = 0;
  std::size_t searches = 0;  ///< whole-map searches run
  /// placed again after tracking had been lost (kidnappings): by a search, or with odometry
  /// registered where it dead-reckoned to
  std::size_t relocalized = 0;
};

class Localizer {
 public:
  /// `initial`: the first scan's pose in the map when known; otherwise the first scan is
  /// searched for in the whole map. Throws std::invalid_argument for an empty map or invalid
  /// settings.
  Localizer(LocalizationMap map, const SlamConfig& config,
            std::optional<SE2> initial = std::nullopt);
  ~Localizer();

  /// Localizes one scan; `odometry` as for Pipeline::add_scan (used with motion.use_odometry,
  /// ignored without).
  LocalizationResult add_scan(const Scan& scan, const std::optional<SE2>& odometry = std::nullopt);
  /// A gyro sample, as for Pipeline::add_imu.
  void add_imu(double time, double yaw_rate);
  /// The next scan's pose, known from outside (RViz's /initialpose): tracking goes on from it.
  void set_pose(const SE2& pose);

  /// Every scan's pose that was not lost, in order.
  const Trajectory& trajectory() const { return trajectory_; }
  const LocalizationStats& stats() const { return stats_; }
  const LocalizationMap& map() const { return map_; }

 private:
  struct Submap;
  std::optional<RegistrationResult> register_near(const PreparedScan& scan, const SE2& guess);
  RegistrationResult register_in(const Submap& submap, const PreparedScan& scan,
                                 const SE2& guess) const;
  /// `scan` deskewed with the twist its registration `r` measures during the sweep
  /// (motion.measure_sweep) and registered again from there; nullopt when it measures none,
  /// or the new registration is not good.
  std::optional<RegistrationResult> registered_as_measured(const PreparedScan& scan,
                                                           const RegistrationResult& r);
  std::optional<SE2> search_whole_map(const PreparedScan& scan, LocalizationResult* result);
  /// Registers the scan from every followed hypothesis, drops those that fail, and returns the
  /// pose and registration of the one decided for, if one is.
  /// `searched`: the scan as the search saw it (not deskewed), for the hypotheses it made.
  std::optional<RegistrationResult> follow_hypotheses(const Scan& scan,
                                                      const PreparedScan& searched);
  /// The scan deskewed by `prediction`'s twist and registered near its pose (again as
  /// measured, when good); `result`'s registration set when there is one.
  std::optional<RegistrationResult> register_predicted(const Scan& scan,
                                                       const Prediction& prediction,
                                                       LocalizationResult* result);
  /// Placed again after a loss (a search's match, or a dead-reckoned registration).
  void regained();
  bool good(const std::optional<RegistrationResult>& registration) const;
  void remember(double time, const SE2& pose, const std::optional<SE2>& odometry, bool registered);
  void count(LocalizationStatus status);

  LocalizationMap map_;
  LocalizationSettings settings_;
  PreprocessSettings preprocess_;
  GicpSettings gicp_;
  Parallel parallel_;
  MotionModel motion_;
  double max_gap_;     // s, motion.max_gap: beyond it a hypothesis's velocity is not carried on
  bool use_odometry_;  // motion.use_odometry: the odometry given to add_scan is used
  PoseGraph recent_;   // the last poses, for the motion model's prediction
  std::unique_ptr<CorrelativeTarget> whole_map_;
  Eigen::Vector2d map_centre_ = Eigen::Vector2d::Zero();
  std::unique_ptr<Submap> submap_;   // the target of the last registration, reused while it fits
  std::optional<SE2> pending_pose_;  // given by set_pose, for the next scan
  bool known_ = false;               // a pose to predict from
  int misses_ = 0;                   // registrations failed in a row
  bool tracking_lost_ = false;       // since the last whole-map match
  int scans_since_search_ = 0;       // while lost
  struct Hypothesis {
    SE2 pose;
    double time = 0.0;                                // s, of the pose
    Eigen::Vector3d twist = Eigen::Vector3d::Zero();  // from its last two poses: the deskew
    double unmatched = 1.0;                           // 1 - inlier ratio at the last scan followed
    int scans = 0;
  };
  std::vector<Hypothesis> hypotheses_;  // an ambiguous search's poses, followed
  Trajectory trajectory_;
  LocalizationStats stats_;
};

}  // namespace a1slam
