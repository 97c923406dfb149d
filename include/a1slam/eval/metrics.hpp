// eval/metrics.hpp — trajectory error metrics as evo and the SLAM benchmark define them:
// timestamp association, SE(2) or Sim(2) alignment, absolute and relative pose error, and the
// relative-relation metric of Kümmerle et al. (2009).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "a1slam/trajectory.hpp"

namespace a1slam::eval {

/// Summary statistics of a set of errors (units of the errors).
struct ErrorStats {
  std::size_t count = 0;
  double rmse = 0.0, mean = 0.0, median = 0.0, std = 0.0, min = 0.0, max = 0.0;
};
ErrorStats summarize(std::vector<double> errors);

/// Index of the pose of `trajectory` nearest in time to t, if within max_dt (s).
std::optional<std::size_t> nearest_pose(const Trajectory& trajectory, double t, double max_dt);

/// Index pairs (reference, estimate) whose timestamps differ by at most max_dt (s): each
/// estimate pose takes the nearest reference pose in time, each used at most once.
std::vector<std::pair<std::size_t, std::size_t>> associate(const Trajectory& reference,
                                                           const Trajectory& estimate,
                                                           double max_dt);

/// A rigid motion after a scaling about the origin: p ↦ motion · (scale p).
struct PointAlignment {
  SE2 motion;
  double scale = 1.0;
  /// A pose moved by it: its position scaled, then moved; its heading turned by the motion.
  SE2 apply(const SE2& pose) const;
};

/// The alignment that best maps `from` onto `to` in the least-squares sense (Umeyama 1991):
/// minimises Σ |T·(s from_i) − to_i|², with s = 1 unless `with_scale`. Throws
/// std::invalid_argument when sizes differ, there are no points, or a scale is asked of
/// points that all coincide.
PointAlignment align_points(const std::vector<Eigen::Vector2d>& from,
                            const std::vector<Eigen::Vector2d>& to, bool with_scale = false);

/// se2: rotation and translation (evo's --align); sim2: with a scale too (evo's --align
/// --correct_scale), for an estimate whose map is uniformly larger or smaller.
enum class Alignment { none, se2, sim2 };
/// "none", "se2" or "sim2"; anything else: std::invalid_argument saying which are known.
Alignment alignment_named(const std::string& name);

struct ApeResult {
  ErrorStats translation;     ///< m
  ErrorStats rotation;        ///< deg
  SE2 alignment;              ///< T_reference_estimate applied to the estimate
  double scale = 1.0;         ///< the estimate's positions are scaled by this first (sim2 only)
  std::vector<double> times;  ///< of the associated estimate poses
  std::vector<double> translation_errors;  ///< m, per associated pose
  /// An estimate pose in the reference's frame.
  SE2 aligned(const SE2& estimate_pose) const {
    return PointAlignment{alignment, scale}.apply(estimate_pose);
  }
};

/// Absolute pose error after alignment (position errors in the reference's units). Throws
/// std::invalid_argument when nothing associates.
ApeResult ape(const Trajectory& reference, const Trajectory& estimate, double max_dt = 0.01,
              Alignment alignment = Alignment::se2);

enum class DeltaUnit { frames, meters };

struct RpeResult {
  ErrorStats translation;  ///< m
  ErrorStats rotation;     ///< deg
};

/// Relative pose error over pose pairs `delta` apart (frames, or metres of reference path),
/// evo's definition: E = (ref_i⁻¹ ref_j)⁻¹ (est_i⁻¹ est_j).
RpeResult rpe(const Trajectory& reference, const Trajectory& estimate, double delta, DeltaUnit unit,
              double max_dt = 0.01);

/// What a bad pair got wrong: its turn (beyond the rotation bound), or else its step, along
/// the reference's step (too short, too long) or across it. A step shorter than the
/// translation bound has no direction to be short along: an error there is too long.
enum class TrackingFault : std::uint8_t { none, turn, short_step, long_step, sideways };
const char* to_string(TrackingFault fault);  ///< "none", "turn", "short", "long", "sideways"

/// One pair of consecutive estimate poses, scored against the reference's motion between them.
struct TrackingPair {
  double t1 = 0.0, t2 = 0.0;       ///< s, of the two estimate poses
  double translation_error = 0.0;  ///< m, |translation of (ref motion)⁻¹ (est motion)|
  double rotation_error = 0.0;     ///< deg, |rotation of that error|
  bool bad = false;                ///< beyond either bound
  TrackingFault fault = TrackingFault::none;  ///< of a bad pair
};

/// Bad pairs counted by their fault.
struct TrackingFaults {
  std::size_t turn = 0, short_step = 0, long_step = 0, sideways = 0;

  /// Each fault and its count, in the order above.
  std::array<std::pair<TrackingFault, std::size_t>, 4> counted() const;
  /// "turn 11, short 36, long 18, sideways 2".
  std::string describe() const;
};

struct TrackingResult {
  std::size_t pairs = 0;           ///< consecutive pose pairs with reference poses for both
  std::size_t bad = 0;             ///< of them beyond either bound
  double bad_share = 0.0;          ///< bad / pairs
  TrackingFaults faults;           ///< the bad ones by fault
  TrackingPair worst;              ///< the pair furthest beyond its bounds (largest error / bound)
  std::vector<TrackingPair> list;  ///< every pair, in time order
};

/// Whether tracking held from one pose to the next: for each pair of consecutive estimate
/// poses (both associated with reference poses within max_dt), the error of the estimate's
/// relative motion against the reference's; a pair is bad when the translation error exceeds
/// max_translation (m) or the rotation error max_rotation_deg. Throws std::invalid_argument
/// when no pair associates or a bound is not positive.
TrackingResult tracking(const Trajectory& reference, const Trajectory& estimate,
                        double max_translation = 0.1, double max_rotation_deg = 2.0,
                        double max_dt = 0.01);

/// A reference relation: the motion from time t1 to time t2.
struct Relation {
  double t1 = 0.0, t2 = 0.0;
  SE2 motion;
};

struct RelationResult {
  std::size_t used = 0, missing = 0;  ///< relations evaluated / without estimate poses
  double translation_mean = 0.0, translation_std = 0.0;        ///< m
  double translation_sq_mean = 0.0, translation_sq_std = 0.0;  ///< m²
  double rotation_mean = 0.0, rotation_std = 0.0;              ///< deg
  double rotation_sq_mean = 0.0, rotation_sq_std = 0.0;        ///< deg²
};

/// Kümmerle et al.'s metric: for each relation, the estimate's motion between the poses at
/// t1 and t2 (nearest within max_dt) against the relation.
RelationResult relations(const std::vector<Relation>& relations, const Trajectory& estimate,
                         double max_dt = 0.01);

}  // namespace a1slam::eval
