// preprocess.hpp — turning a raw scan into what registration needs, once per scan: gated,
// deskewed, downsampled points with GICP covariances and a nearest-neighbour index. A
// prepared scan is then reused by every registration it takes part in.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "a1slam/scan.hpp"
#include "a1slam/se2.hpp"

namespace a1slam {

struct PreprocessSettings {
  double range_min = 0.1;         ///< m; shorter beams are dropped (robot body, dust)
  double range_max = 30.0;        ///< m; longer beams are dropped (on top of the scan's own limit)
  double voxel_size = 0.04;       ///< m; points in one voxel are merged into their mean; 0 = off
  int covariance_neighbors = 15;  ///< k points around each point in sweep order give its covariance
  double neighbor_radius = 0.5;   ///< m; neighbours farther than this are not used ...
  /// ... unless within this many beam spacings at the point's range (the median angle between
  /// a sweep's neighbouring points more than two voxels apart): a 1° scanner's beams are 0.35 m
  /// apart at 20 m, so a far wall would have one neighbour either side within 0.5 m. 0: the
  /// radius alone.
  double neighbor_spacings = 3.0;
  double covariance_epsilon = 1e-3;  ///< GICP regularisation: eigenvalues become (1, ε)
  bool deskew = true;                ///< undo motion during the sweep with the predicted velocity
  /// 360° scans without beam timing (Scan::needs_sweep_time) come from a rotating scanner
  /// whose sweep lasts one scan period: spread their beams over the median scan period
  bool infer_sweep_time = true;
};

/// How the sensor moved during a sweep, for deskewing: a constant body-frame velocity, and
/// optionally the yaw measured by a gyro, which then replaces the velocity's rotation.
struct SweepMotion {
  Eigen::Vector3d twist = Eigen::Vector3d::Zero();  ///< (v_x, v_y, ω) in m/s and rad/s
  std::vector<std::pair<double, double>>
      yaw;  ///< (τ s, yaw rad since the sweep start), τ increasing
  bool moving() const { return twist.squaredNorm() > 0.0 || !yaw.empty(); }
  /// Pose at τ seconds after the sweep start, relative to the start.
  SE2 at(double tau) const;
};

struct NeighborIndex;  // KD-tree over the points, built on first use; defined in preprocess.cpp

/// A scan ready for registration. Points are in the sensor frame at the scan timestamp
/// (the start of the sweep), in sweep order.
struct PreparedScan {
  double timestamp = 0.0;
  std::vector<Eigen::Vector2d> points;       ///< m
  std::vector<Eigen::Matrix2d> covariances;  ///< regularised, unitless (tangent 1, normal ε)
  std::vector<double>
      times;  ///< s after the sweep start at which each point was seen (mean of merged beams)
  /// Points with too few neighbours for a covariance (a door frame down a corridor, a far
  /// pillar): not for GICP, but what fixes a corridor's length for the correlative matcher.
  std::vector<Eigen::Vector2d> isolated;
  std::vector<double> isolated_times;  ///< s after the sweep start, as `times`
  SweepMotion sweep;  ///< the motion its points were deskewed with (none: as measured)
  std::shared_ptr<const NeighborIndex> index;
  /// Bearing (from the sensor) → index of a point seen near that bearing, in 512 bins over
  /// the circle: where a projective correspondence search starts.
  std::vector<std::int32_t> bearing_index;
  std::size_t beams = 0;        ///< beams in the raw scan
  std::size_t valid_beams = 0;  ///< beams that passed gating

  std::size_t size() const { return points.size(); }
  /// Index of the point nearest to `query` within `max_distance` (m), if any (KD-tree).
  std::optional<std::size_t> nearest(const Eigen::Vector2d& query, double max_distance) const;
  /// A point this scan saw in the direction of `query` (sensor frame), if any: a cheap start
  /// for a walk towards the nearest point.
  std::optional<std::size_t> seen_towards(const Eigen::Vector2d& query) const;
};

/// Builds what a prepared scan needs to be a registration target from its points: the
/// nearest-neighbour index and the bearing table (a scan read back from a file needs them).
void index_points(PreparedScan* scan);

/// Prepares a scan, deskewed with `motion` (none: the beams as measured). Points without
/// enough neighbours for a covariance are kept apart (PreparedScan::isolated). Never throws on
/// bad ranges: an empty result is an empty scan.
PreparedScan preprocess(const Scan& scan, const PreprocessSettings& settings,
                        const SweepMotion& motion = {});

/// One sweep of a local submap: its points in sweep order and where they were seen from, both
/// in the submap's frame.
struct SubmapSweep {
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> points;
};

/// A registration target made of several sweeps (a local submap): each sweep's points get
/// covariances from their neighbours in that sweep as preprocess gives them; the sweeps are
/// then indexed as one scan (times 0).
PreparedScan prepare_submap(const std::vector<SubmapSweep>& sweeps,
                            const PreprocessSettings& settings);

/// The same scan as deskewed with `after` instead of the motion it was prepared with
/// (`prepared.sweep`): each point moved by after(τ)·sweep(τ)⁻¹ at its time τ, its covariance
/// turned with it. Much cheaper than preprocessing again: gating, voxels and neighbourhoods
/// are kept. The result has no index (it is usually registered as a source, then deskewed
/// again): index_points() makes it a target.
PreparedScan redeskew(const PreparedScan& prepared, const SweepMotion& after);

/// Every point of a prepared scan that a correlative match scores: those with a covariance, then
/// the isolated ones.
std::vector<Eigen::Vector2d> matching_points(const PreparedScan& scan);

/// How many times each of matching_points(scan) counts in a correlative match: normal-space
/// balancing (as Rusinkiewicz and Levoy's normal-space sampling for ICP). Where one direction
/// of surface holds at least `dominant_share` of the points with a covariance (a corridor's
/// two walls), points whose surfaces face a rarer direction (the corridor's far end, a door
/// jamb) count up to `max_weight` times, so that each direction weighs about alike; every
/// other point, and every point of a scan without such a direction, counts once. Empty when
/// nothing counts more than once. Unbalanced, a corridor's few points that fix its length (a
/// pillar, a door jamb, its far end) are outvoted by its side walls, which fix nothing along it.
std::vector<std::uint8_t> matching_weights(const PreparedScan& scan, int max_weight,
                                           double dominant_share);

/// The points a correlative target is rasterised from: matching_points, and points every
/// `spacing` along each gap of up to `max_gap` between two points neighbouring in bearing
/// (from the sensor) whose surfaces (covariances) both run within 30° of the line between
/// them. A wall seen at a grazing angle has its beams metres apart while the likelihood grid
/// spreads each point by centimetres: unfilled, a scan laid back onto where the keyframes saw
/// that wall closely scores higher than at its true pose (a corridor's length lost). A depth
/// jump (a door jamb) is not bridged: its points' surfaces face along the gap.
std::vector<Eigen::Vector2d> target_points(const PreparedScan& scan, double spacing,
                                           double max_gap);

/// Points of a scan in the sensor frame at its start, each beam moved by the motion the
/// sensor made by the beam's time. Invalid beams are left out.
std::vector<Eigen::Vector2d> deskewed_points(const Scan& scan, const SweepMotion& motion,
                                             double range_min, double range_max);

}  // namespace a1slam
