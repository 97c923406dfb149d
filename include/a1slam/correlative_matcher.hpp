// correlative_matcher.hpp — wide-basin scan matching: real-time correlative scan matching
// (Olson, ICRA 2009) over a likelihood grid of the target, searched exactly by branch and
// bound over precomputed max-pooled grids (Hess et al., ICRA 2016, as Cartographer's fast
// correlative scan matcher). Finds a pose metres and tens of degrees from the prior, where
// GICP's basin ends; GICP then refines it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "a1slam/se2.hpp"

namespace a1slam {

struct CorrelativeSettings {
  double resolution = 0.05;          ///< m, finest cell of the likelihood grid
  double sigma = 0.1;                ///< m, spread of the likelihood around each target point
  double linear_window = 2.0;        ///< m, searched ±this in x and y around the prior
  double angular_window_deg = 90.0;  ///< deg, searched ±this around the prior; 180 = all turns
  /// deg, bounds of the angular step; between them the step moves the scan's far points
  /// (90th percentile of range) by one cell
  double min_angular_step_deg = 0.2;
  double max_angular_step_deg = 1.0;
  int depth = 7;            ///< max-pooled grids: the coarsest cell is 2^(depth-1) fine cells
  double min_score = 0.25;  ///< 0..1; no pose scoring below this is a match
  /// A pose at least this far from the best (m), or turned at least distinct_angle_deg from
  /// it, is "clearly different": its best score measures ambiguity.
  double distinct_distance = 0.5;
  double distinct_angle_deg = 10.0;
  /// Score (0..1) taken off per squared radian a pose turns from the prior: a prior on the
  /// turn, so that of near-equal matches the one turned least wins (0: every turn alike).
  /// Scores, rivals and the covariance are of the penalised score.
  double turn_cost = 0.0;
  /// The same per squared metre the pose moves from the prior's position.
  double translation_cost = 0.0;
};

/// A target prepared for matching: points rasterised into a likelihood grid (each cell
/// exp(−d²/2σ²) of its distance d to the nearest point, in 0..255) and its max-pooled stack.
/// Immutable once built; matching never changes it, so many matches can share one.
class CorrelativeTarget {
 public:
  /// `points` in the target frame (m). Throws std::invalid_argument for invalid settings
  /// (see validate()); an empty target matches nothing.
  CorrelativeTarget(const std::vector<Eigen::Vector2d>& points,
                    const CorrelativeSettings& settings);

  const CorrelativeSettings& settings() const { return settings_; }
  int levels() const { return levels_; }
  std::size_t width() const { return width_; }    ///< cells, padding included
  std::size_t height() const { return height_; }  ///< cells, padding included
  /// Cell of a target-frame point, in padded grid coordinates (may lie outside the grid).
  /// Inline: called per source point per rotation of every search.
  Eigen::Vector2i cell(const Eigen::Vector2d& point) const {
    const Eigen::Vector2d c = ((point - origin_) / settings_.resolution).array().floor();
    // Far outside any grid (or not finite): a cell that reads as empty.
    if (!(c.cwiseAbs().maxCoeff() < 1e9)) return {-(1 << 30), -(1 << 30)};
    return c.cast<int>();
  }
  /// Value at a cell of a level (0 = finest): the maximum of the finest grid over the
  /// 2^level × 2^level cells starting there; 0 outside the grid.
  std::uint8_t value(int level, int x, int y) const;
  /// The cells of a level, row by row, stride() apart; null for an empty target. Around
  /// each level lie margin() cells of zeros on every side, readable through the same
  /// pointer (x and y from −margin() to width() or height() + margin()): a search reads a
  /// point's cell at every shift of its window without testing where it lies.
  const std::uint8_t* level(int level) const;
  std::size_t stride() const { return stride_; }
  int margin() const { return margin_; }

 private:
  CorrelativeSettings settings_;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();  // target-frame position of cell (0, 0)
  std::size_t width_ = 0, height_ = 0;
  int levels_ = 0;
  // A row's right margin is the next row's left one; margin_ rows above and below.
  int margin_ = 0;
  std::size_t stride_ = 0, level_size_ = 0;
  std::unique_ptr<std::uint8_t[]> cells_;     // the levels one after another, row by row
  std::size_t origin_index(int level) const;  // of cell (0, 0) of a level in cells_
};

/// A clearly different pose that also matched, and its score.
struct CorrelativeRival {
  SE2 T_target_source;
  double score = 0.0;
};

struct CorrelativeMatch {
  bool found = false;   ///< the best pose scores at least min_score
  SE2 T_target_source;  ///< the best pose (the prior when nothing was found)
  double score = 0.0;   ///< 0..1: mean likelihood of the source points at the best pose
  /// Best score of a clearly different pose (see CorrelativeSettings::distinct_distance), or
  /// 0 when none reaches min_score or RivalSearch::min_share of the best score (half): near
  /// `score` means an ambiguous match (a corridor).
  double distinct_score = 0.0;
  /// The best clearly different poses, best first, each clearly different from the best and
  /// from those before it (as many as RivalSearch asks for, at its share of the best score);
  /// the first scored distinct_score.
  std::vector<CorrelativeRival> rivals;
  /// Spread of the score surface around the best pose over (x, y, θ), target frame.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  std::size_t angles = 0;     ///< angles searched
  std::size_t evaluated = 0;  ///< candidates scored (all levels)
};

/// Which rivals a match looks for: up to `count`, each scoring at least `min_share` of the best
/// (fewer candidates to score the higher it is: a caller that needs only near-equal rivals
/// says so).
struct RivalSearch {
  std::size_t count = 1;
  double min_share = 0.5;
};

/// Checks the settings; throws std::invalid_argument naming the bad field.
void validate(const CorrelativeSettings& settings);

/// Searches the window around `prior` = T_target_source for the pose that best lays
/// `source` (source frame, m) onto the target, by branch and bound: the same best score as
/// match_exhaustive; and for the clearly different poses after it that `rivals` asks for.
/// `min_score`, when given, instead of the target's settings': one grid, several bars.
/// `weights`, when given (one per source point, e.g. matching_weights), is how many times each
/// point counts in the score's mean. Throws std::invalid_argument when their sizes differ.
CorrelativeMatch match(const CorrelativeTarget& target, const std::vector<Eigen::Vector2d>& source,
                       const SE2& prior, const RivalSearch& rivals = {},
                       std::optional<double> min_score = std::nullopt,
                       const std::vector<std::uint8_t>& weights = {});

/// The same search scoring every pose of the window at the finest level (for tests and
/// benchmarks: the reference the branch and bound must equal).
CorrelativeMatch match_exhaustive(const CorrelativeTarget& target,
                                  const std::vector<Eigen::Vector2d>& source, const SE2& prior,
                                  const RivalSearch& rivals = {},
                                  const std::vector<std::uint8_t>& weights = {});

}  // namespace a1slam
