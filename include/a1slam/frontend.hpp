// frontend.hpp — the registration chain for one scan: preprocess it, anchor it on the newest
// keyframe (GICP from the prediction; the correlative matcher against the window's submap
// when GICP fails or moves further than the prediction is trusted), register it against
// every window keyframe from there, and fall back to other starts when most of the window
// disagrees; then deskew it with the twist those registrations measure during its sweep.
// Returns one result by value; reads the graph, window and motion model it was built with and
// never changes them.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "a1slam/correlative_matcher.hpp"
#include "a1slam/factor_policy.hpp"
#include "a1slam/gicp.hpp"
#include "a1slam/motion_model.hpp"
#include "a1slam/parallel.hpp"
#include "a1slam/pose_graph.hpp"
#include "a1slam/preprocess.hpp"
#include "a1slam/sliding_window.hpp"

namespace a1slam {

struct FrontEndSettings {
  bool correlative = true;  ///< use the correlative matcher where GICP alone does not hold
  /// m: an anchor registration that moves the prediction further than this is checked by the
  /// correlative matcher (GICP can slide into a wrong minimum when the guess is far off). At
  /// 0.1 m the matcher ran on 6 % of a 10 Hz office run, mostly at the end of turns, and its
  /// best of near-equal poses along a corridor doubled the APE (0.069 against 0.031 m);
  /// acapulco 4.7 -> 1.3 m; the other CARMEN logs and the 5 Hz aggressive presets unchanged.
  double trusted_correction = 0.3;
  double trusted_correction_deg = 10.0;  ///< deg, the same for rotation
  /// A correlative match whose clearly different rival scores above this share of its own
  /// score is ambiguous (a corridor) and not used.
  double max_ambiguity = 1.0;
  int submap_keyframes = 12;  ///< newest window keyframes rasterised into the matcher's target
  /// m: gaps up to this long along a wall between a keyframe's points are filled in the
  /// matcher's target (target_points); 0: off. Across the CARMEN logs at five voxel sizes
  /// (tools/carmen_perturbed.sh), with the isolated points: median APE aces 3.55 -> 0.30 m,
  /// intel 0.32 -> 0.26, acapulco 0.42 -> 0.31, fhw 0.31 -> 0.61 (docs/results.md).
  double target_gap_fill = 1.5;
  /// Normal-space balancing of the scan's points in the matcher (matching_weights): where
  /// one surface direction holds at least normal_balance_share of them (a corridor), points
  /// facing rarer directions count up to this many times (1: off). The simulated office at a
  /// scan a second with the A1's gait (seed 1, where the pitch tilts every scan alike and the
  /// floor shows as a wall ~11 m ahead that moves with the robot): its pillars outvote that
  /// line, 4.36 -> 0.18 m APE, 15.0 -> 6.8 % bad pairs (seed 3, whose floor line lies in the
  /// rarer direction itself, still stalls); over five voxel sizes the CARMEN logs' median APE
  /// within 0.03 m of before (acapulco 0.24 -> 0.22, edmonton 0.77 -> 0.80). 8 lost intel at two
  /// sizes (0.36 m); balancing every scan, not only corridors', fhw (0.27 -> 0.38 m).
  int normal_balance_weight = 4;
  double normal_balance_share = 0.5;  ///< 0..1, see normal_balance_weight
  /// Score the correlative matcher takes off per squared radian turned from the prediction:
  /// of near-equal matches (look-alike rooms a quarter turn apart) the least turned wins,
  /// while small turns cost next to nothing (15°: 0.003, 90°: 0.12). Intel from scans alone
  /// 15.8 -> 4.9 m APE; 0.12 broke aces.
  double turn_cost = 0.05;
  /// The same per squared metre moved from the predicted position: along a corridor, where
  /// the scans cannot tell, the motion model's position wins (0.5 m: 0.005, 2 m: 0.08). Aces
  /// from scans alone 4.7 -> 3.9 m APE; 0.1 lost intel, aces and acapulco.
  double translation_cost = 0.02;
  /// A scan that makes at least this many skip factors measures the velocity. Where every
  /// registration of a later scan is degenerate (a corridor), the scans cannot tell its
  /// motion along their least constrained direction, and the matcher's best there is biased
  /// short (a forward-looking scanner overlaps the map more the less it moved): the pose
  /// follows the measured velocity along it instead (FrontEndResult::held), and the velocity
  /// carries on. 0: never. Intel from scans alone 13.8 -> 11.2 % bad pairs (0.96 -> 0.49 m
  /// APE), acapulco 18.8 -> 17.6 %; at 4 intel's gain is gone.
  int velocity_registrations = 3;
  /// deg: a registration turning further than this from its initial guess slid into another
  /// minimum (GICP's basin is narrower) and is not used. On the six CARMEN logs from the
  /// scans alone, every one of the 22 window registrations that turned more than 45° was
  /// wrong against the reference, as were 3 of the 4 that turned 36–45°; 180: no bound.
  double max_registration_turn_deg = 45.0;
  /// m and deg: where the front end chooses between registrations of the window (from the
  /// anchor, from the plain prediction, from a turn-rate hypothesis), what counts is how many
  /// of the skip factors put the scan within these of one another, not how many there are:
  /// scattered ones agree on no pose. On aces from the scans alone at voxel 0.038, the plain
  /// prediction's 4 factors, 36° apart, beat the anchor's 1 at the reference's turn.
  double agreement_distance = 0.1;
  double agreement_angle_deg = 3.0;

  /// The correlative matcher's settings for the front end's searches: `base` with these costs.
  CorrelativeSettings search_settings(const CorrelativeSettings& base) const;
};

/// How the scan was placed before the window registered it.
enum class Anchor : std::uint8_t {
  none,         ///< no keyframe, or nothing registered: the window starts from the prediction
  prediction,   ///< GICP against the newest keyframe from the prediction
  correlative,  ///< the correlative matcher against the window's submap, refined by GICP
  yaw_search,   ///< GICP from yaw offsets of the prediction (motion.recovery_yaw_*)
};
const char* to_string(Anchor anchor);

/// What the correlative matcher made of the scan, when it ran.
enum class CorrelativeOutcome : std::uint8_t {
  not_run,
  matched,    ///< a confident match, used
  weak,       ///< best score below correlative.min_score
  ambiguous,  ///< a clearly different pose scored nearly as well (frontend.max_ambiguity)
  refused,    ///< GICP could not refine the match
};
const char* to_string(CorrelativeOutcome outcome);

struct FrontEndResult {
  Prediction prediction;  ///< the pose (and twist) the window was registered from
  std::shared_ptr<const PreparedScan> scan;       ///< as finally deskewed, indexed as a target
  std::vector<RegistrationResult> registrations;  ///< one per window keyframe, oldest first
  Anchor anchor = Anchor::none;
  CorrelativeOutcome correlative = CorrelativeOutcome::not_run;
  bool redeskewed = false;       ///< deskewed again with the motion the anchor measured
  bool turn_hypothesis = false;  ///< registered under a turn-rate hypothesis (motion.turn_rate_*)
  /// Every registration degenerate: along their least constrained direction the pose follows
  /// the measured motion (FrontEndSettings::velocity_registrations).
  bool held = false;
};

class FrontEnd {
 public:
  /// Keeps references to the pipeline's graph, window, motion model, factor rules and
  /// threads: they must outlive it.
  FrontEnd(const PreprocessSettings& preprocess, const GicpSettings& gicp,
           const MotionSettings& motion, const FrontEndSettings& settings,
           const CorrelativeSettings& correlative, const PoseGraph& graph,
           const SlidingWindow& window, const MotionModel& motion_model, const FactorPolicy& policy,
           const Parallel& parallel);

  /// The scan preprocessed with the motion `predicted` says it made during the sweep.
  std::shared_ptr<const PreparedScan> prepare(const Scan& raw, const Prediction& predicted) const;
  /// Registers `scan` (prepare()'s result for `raw`) against the window.
  FrontEndResult register_scan(const Scan& raw, std::shared_ptr<const PreparedScan> scan,
                               const Prediction& predicted) const;

 private:
  /// When the anchor chain may ask the correlative matcher.
  enum class Correlative : std::uint8_t { never, when_untrusted, always };
  /// The anchor chain from `predicted`, then the window.
  FrontEndResult attempt(const Scan& raw, std::shared_ptr<const PreparedScan> scan,
                         const Prediction& predicted, Correlative correlative) const;
  /// GICP against the newest keyframe from the pose `from`: fine stage, then coarse to fine.
  RegistrationResult register_newest(const PreparedScan& scan, const SE2& from) const;
  /// Moves the anchored result to `registered` and deskews again if the measured motion
  /// bends the sweep differently from `result.prediction`'s.
  void settle(const Scan& raw, const RegistrationResult& registered, FrontEndResult* result) const;
  /// The correlative matcher against the window's submap around `predicted`: the pose of a
  /// confident match, with the outcome.
  std::pair<std::optional<SE2>, CorrelativeOutcome> correlative_pose(
      const PreparedScan& scan, const Prediction& predicted) const;
  std::optional<RegistrationResult> yaw_search(const PreparedScan& scan,
                                               const Prediction& predicted) const;
  /// The correlative search window: the configured one, narrowed to odometry's error bound
  /// when the prediction is odometry's.
  CorrelativeSettings search_window(const Prediction& predicted) const;
  /// Whether a registration onto the keyframe at `keyframe_pose` lands where the prediction
  /// allows: turned from it no further than the wide search looks (search_window()), and
  /// within odometry's error bound of an odometry step.
  bool plausible(const RegistrationResult& registered, const SE2& keyframe_pose,
                 const Prediction& predicted) const;
  /// Marks `registered` implausible when GICP turned it further from its initial guess
  /// `guess` (both T_target_source) than its basin reaches
  /// (FrontEndSettings::max_registration_turn_deg): it slid into another minimum.
  void refuse_slid(const SE2& guess, RegistrationResult* registered) const;
  /// Marks the registrations of `registered` that plausible() refuses as implausible.
  void refuse_implausible(const Prediction& predicted,
                          std::vector<RegistrationResult>* registered) const;
  std::vector<RegistrationResult> register_window(const PreparedScan& scan, const SE2& from,
                                                  bool anchored) const;
  /// Under turn-rate hypotheses about the time since the last scan: the best, if better.
  void try_turn_rates(const Scan& raw, const Prediction& predicted, FrontEndResult* best) const;
  bool trusted(const SE2& registered, const SE2& predicted) const;
  /// How far off the twist the scan was deskewed with is, as its registrations measure
  /// during the sweep (motion.measure_sweep); nullopt when they do not.
  std::optional<Eigen::Vector3d> sweep_correction(const FrontEndResult& result) const;
  /// Deskews the scan with its twist moved by `correction` (capped), and its registrations
  /// with it.
  void deskew_as_measured(const Eigen::Vector3d& correction, FrontEndResult* result) const;
  /// When no registration of `result` makes a factor and the newest keyframe's is degenerate,
  /// moves its pose along that registration's least constrained direction to `predicted`'s
  /// (unless the scan turned further than trusted from a prediction odometry did not measure).
  /// Returns whether it did.
  bool hold_free_direction(const Prediction& predicted, FrontEndResult* result) const;
  /// Where the skip factors `registrations` would make put the scan.
  std::vector<SE2> placed(const std::vector<RegistrationResult>& registrations) const;
  /// The most of the skip factors `registrations` make that put the scan within the agreement
  /// bounds of one of them.
  std::size_t agreeing(const std::vector<RegistrationResult>& registrations) const;
  /// Whether the window's registrations from the plain prediction, `plain`, replace the
  /// anchored ones of `anchored`: more of them agree, and unless the newest keyframe's
  /// confirms a correlative anchor, where it says.
  bool plain_replaces(const FrontEndResult& anchored,
                      const std::vector<RegistrationResult>& plain) const;
  /// Seconds from the graph's last pose to the scan (the graph is not empty).
  double since_last_pose(const Scan& raw) const;

  PreprocessSettings preprocess_;
  GicpSettings gicp_, fine_only_;
  MotionSettings motion_;
  FrontEndSettings settings_;
  CorrelativeSettings correlative_;
  const PoseGraph& graph_;
  const SlidingWindow& window_;
  const MotionModel& motion_model_;
  const FactorPolicy& policy_;
  const Parallel& parallel_;
};

}  // namespace a1slam
