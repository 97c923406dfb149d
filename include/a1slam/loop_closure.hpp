// loop_closure.hpp — finding where the robot has been before. Keyframes are kept beyond the
// window by distance and rotation (for closures and the map); each new one is compared with
// the kept keyframes near its estimate, each within a radius that grows with the distance
// between the two along the graph (kept keyframes in order and accepted closures): the drift
// a closure between them has to undo. Drift beyond any radius is met by a place search: every
// few metres with no candidate in reach, the newest is tried, in any orientation, at the kept
// keyframes whose places look most like its own (place_descriptor.hpp). A candidate is verified by
// the correlative matcher against a local submap around it (several consecutive keyframes), refined
// by GICP and tested before it becomes a loop factor; every rejection is counted by its reason.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "a1slam/correlative_matcher.hpp"
#include "a1slam/gicp.hpp"
#include "a1slam/occupancy_grid.hpp"
#include "a1slam/parallel.hpp"
#include "a1slam/place_descriptor.hpp"
#include "a1slam/pose_graph.hpp"
#include "a1slam/preprocess.hpp"

namespace a1slam {

struct LoopSettings {
  bool enabled = true;  ///< search for loop closures (keyframes are kept for the map either way)
  double keyframe_distance = 0.3;    ///< m moved since the last kept keyframe to keep a new one
  double keyframe_angle_deg = 15.0;  ///< deg turned, the same
  double min_travel = 10.0;  ///< m travelled between two keyframes before they may close a loop
  /// m around the new keyframe's estimate, for a kept keyframe linked to it, when odometry
  /// measured the motion (an odometry factor on the new keyframe's pose)
  double search_radius = 1.5;
  /// m, the same from the scans alone: a wrong step of the front end's wide search (±2 m,
  /// ±90°) bends what follows by metres at once. Intel from scans alone 4.5 -> 1.1 m APE
  /// (3 m or more: the same); with odometry 3 m accepted false closures on intel.
  double scan_only_search_radius = 3.0;
  double radius_growth = 0.05;       ///< m of radius per m between the two along the graph
  double max_search_radius = 5.0;    ///< m
  double angular_window_deg = 30.0;  ///< deg searched either side of the estimated rotation
  double attempt_distance = 1.0;     ///< m travelled between searches (bounds the work)
  /// After a search whose every closure the estimate already agreed with within
  /// settled_translation and settled_rotation_deg (a place mapped consistently, e.g. a room
  /// walked again and again), the next is this far on instead (no more than attempt_distance:
  /// every search alike). Sparse scans' closures rarely agree that closely, so their searches
  /// stay a metre apart.
  double settled_attempt_distance = 3.0;
  double settled_translation = 0.01;   ///< m
  double settled_rotation_deg = 0.25;  ///< deg
  int max_candidates = 2;              ///< verified per search, nearest first
  int submap_keyframes = 5;            ///< kept keyframes either side of a candidate in its submap
  double min_score = 0.5;              ///< 0..1, correlative score a closure needs
  double max_ambiguity = 0.9;     ///< a rival pose scoring above this share of the best: rejected
  double min_inlier_ratio = 0.5;  ///< GICP inliers a closure needs (share of the scan's points)
  double max_fitness = 0.04;      ///< m, GICP mean point-to-line distance a closure may have
  double min_degeneracy = 0.05;   ///< a closure less constrained in some direction is rejected ...
  double sigma_xy = 0.05;         ///< m, loop factor sigma
  double sigma_theta_deg = 1.0;   ///< deg, loop factor sigma
  /// Place search, for drift no radius covers (a long run from the scans alone): every this
  /// many m travelled with no kept keyframe in reach of the newest, it is tried at kept places
  /// anywhere, as if it stood on each (0: never). With global.weak_link_*: fhw from scans alone
  /// 12.3 -> 0.71 m APE.
  double place_search_every = 5.0;
  /// Places verified per search (each a correlative search on a grid of its own, most of a
  /// place search's cost): first the loop.alike_places kept keyframes whose places look most
  /// like the newest's (with the loop.place_keyframes kept before each, in its frame), searched
  /// loop.angular_window_deg around the rotation their descriptors tell, ...
  int max_place_candidates = 64;
  PlaceDescriptorSettings place_descriptor;
  int place_keyframes = 10;
  int alike_places = 4;
  /// ... then kept places loop.place_spacing m apart along the path in every rotation (when
  /// there are more, a different share each search). The place alike is not always the one
  /// that verifies: on fhw the closure that mends the map is with a keyframe 1.4 m from the
  /// most alike, whose own match GICP finds degenerate; 16 alike instead of 4 found no closure
  /// more on the six CARMEN logs and cost acapulco's run 48 % more.
  double place_spacing = 3.0;
  double place_linear_window = 1.5;  ///< m searched around each place
  /// m, the finest cell of a place's likelihood grid: a quarter of the cells of the 0.05 m
  /// one (the grid spans the place's scans' 30 m range; building it was most of the work),
  /// the same closures on the six CARMEN logs but fhw's (0.67 -> 0.71 m), acapulco's run
  /// 28.6 -> 14.5 s.
  double place_resolution = 0.1;
  /// Correlative score and ambiguity a place closure needs: stricter than near ones, as
  /// nothing but the scans say the robot is there (on a 0.05 m grid 0.65 admitted a false one
  /// on aces; on the 0.1 m grid scores run lower: 0.8 lost the test's confirming match).
  double place_min_score = 0.75;
  double place_max_ambiguity = 0.8;
  /// A place closure is confirmed by the kept keyframe this many m travelled before the newest:
  /// its own search at the place, in every rotation, must put it within place_confirm_distance
  /// and place_confirm_angle_deg of where the newest's match and the path between them do. A
  /// look-alike corridor or room matches one scan, rarely two from different spots (in the
  /// symmetric office all nine accepted unconfirmed were false). A keyframe that matches the
  /// place nowhere (it looked elsewhere: on fhw, 3 m back, turned 109° away) can neither
  /// confirm nor deny: the next kept one back decides, up to twice this travel. Without that,
  /// the closure that mends fhw's spin was found or lost by chance. A confirming keyframe is
  /// searched where the path puts it, as a near candidate is, and matches with loop.min_score:
  /// coming into the place it sees part of it (on fhw, before the spin's mending closure, the
  /// keyframes 3–6 m back scored 0.37–0.73 within 0.14 m and 1° of where the path put them;
  /// held to loop.place_min_score none confirmed, and at two voxel sizes in five the closure
  /// was lost: 9 m APE).
  double place_confirm_travel = 3.0;
  double place_confirm_distance = 0.3;  ///< m
  double place_confirm_angle_deg = 3.0;
  /// deg of heading a place closure may turn the newest's estimate per m between the two along
  /// the graph, and never less than loop.angular_window_deg: a look-alike place in another
  /// orientation is likelier than drift that fast. From the scans alone on aces a false one
  /// turned 159° after 46 m; fhw's true one turns 126° after 105 m (1: rejected too).
  double place_max_turn_per_m = 2.0;
  /// ... nor move it further than its turn's lever over that distance (2 sin(turn / 2) × the
  /// distance: all of the heading's drift at its start) plus this share of the distance, the
  /// corridor's axis left out of a corridor's closure: a look-alike far away is likelier than
  /// drift that far with so little turn. From the scans alone on aces a false one (a corridor
  /// across the building, seen the other way round) moved the estimate 38.5 m after 118 m
  /// turning it 6.4° (bound 25.1 m); the true ones measured on aces and fhw moved it 15–63 m
  /// after 67–174 m turning it 22–106°, within a third of their bound.
  double place_max_shift_share = 0.1;
  /// ... but a place closure down to this degeneracy keeps the directions it constrains (its
  /// factor holds nothing along the least constrained one): a corridor seen again tells the
  /// heading and the side, not where along it. Near candidates are too many to take so (down
  /// to 0.02, aces from the scans alone accepted four false ones, 7.9 m APE). Aces' start,
  /// passed again 170 m later: 3.01 -> 2.74 m.
  double place_min_degeneracy = 0.01;
};

/// Why a candidate did not become a loop closure.
enum class LoopRejection : std::uint8_t {
  weak,         ///< correlative score below loop.min_score
  ambiguous,    ///< a clearly different pose scored nearly as well
  not_refined,  ///< GICP failed from the match
  few_inliers,  ///< below loop.min_inlier_ratio
  poor_fit,     ///< above loop.max_fitness
  degenerate,   ///< below loop.min_degeneracy (a corridor; loop.place_min_degeneracy for a place)
  unconfirmed,  ///< a place closure the keyframe before did not confirm (loop.place_confirm_*)
  implausible,  ///< a place closure turning or moving the estimate further than drift could
};
const char* to_string(LoopRejection rejection);

/// A keyframe kept beyond the window.
struct StoredKeyframe {
  std::size_t pose = 0;
  double travel = 0.0;  ///< m travelled before it (along the kept keyframes' estimates)
  std::shared_ptr<const MapScan> scan;
  PlaceDescriptor place;
};

struct LoopStats {
  std::size_t searches = 0;    ///< times candidates were looked for
  std::size_t candidates = 0;  ///< verified
  std::size_t accepted = 0;
  std::size_t place_searches = 0;  ///< of the searches, those that tried places anywhere
  std::size_t place_accepted = 0;  ///< of the accepted, those found so
  std::map<LoopRejection, std::size_t> rejected;
};

/// An accepted closure: the factor, and how well it matched.
struct LoopClosure {
  Factor factor;  ///< kind loop, from the old keyframe's pose to the new one's
  double score = 0.0;
  double fitness = 0.0;
};

/// Throws std::invalid_argument naming the bad field.
void validate(const LoopSettings& settings);

/// A loop factor from pose `from` to `to` measuring `T_from_to`, with the loop settings'
/// sigmas under DCS of `kernel_width`: a verified closure, or a continued session's start.
Factor loop_factor(std::size_t from, std::size_t to, const SE2& T_from_to,
                   const LoopSettings& settings, double kernel_width);

/// What a loop closer remembers, to be saved and restored.
struct LoopCloserState {
  std::vector<StoredKeyframe> kept;
  double travel_at_search = -1e300;
  LoopStats stats;
};

/// One search for closures of the newest kept keyframe: its candidates, each with what
/// verifying it reads copied out of the graph (the kept keyframes' scans are shared and never
/// change), so that it can be verified on another thread while the pipeline goes on.
struct LoopSearch {
  /// A kept keyframe to verify, and the radius (m) searched around the newest's estimate, or
  /// around the place itself for a place search (`place`: every rotation, no estimate).
  struct Candidate {
    Candidate(std::size_t kept, double radius, double along, bool place,
              std::optional<double> heading = std::nullopt)
        : kept(kept), radius(radius), along(along), place(place), heading(heading) {}
    std::size_t kept = 0;
    double radius = 0.0;
    double along = 0.0;  ///< m between it and the newest along the graph (graph_distances)
    bool place = false;
    /// rad, a place alike: the newest's heading there as the descriptors tell it, searched
    /// loop.angular_window_deg either side (none: every rotation)
    std::optional<double> heading;
    // Copied out when the search is made:
    std::size_t pose = 0;  ///< its graph pose
    /// the kept keyframes of its submap, each with its pose in the candidate's frame
    std::vector<std::pair<SE2, std::shared_ptr<const MapScan>>> submap;
    SE2 estimated;  ///< the newest keyframe's pose in the candidate's frame, as estimated
    /// A place candidate's confirmation (loop.place_confirm_*): the kept keyframes that may
    /// confirm it, latest first, each with its pose in the newest's frame; none when the run is
    /// not that long yet.
    std::vector<std::pair<std::shared_ptr<const MapScan>, SE2>> earlier;
  };
  std::vector<Candidate> candidates;
  std::size_t newest_pose = 0;
  std::shared_ptr<const PreparedScan> scan;  ///< the newest kept keyframe's
};

/// A candidate's closure, or why it is none.
struct LoopVerdict {
  std::optional<LoopClosure> closure;
  LoopRejection rejection = LoopRejection::weak;
};

class LoopCloser {
 public:
  /// Keeps a reference to `parallel` (add() verifies on it): it must outlive the closer.
  LoopCloser(const LoopSettings& loop, const PreprocessSettings& preprocess,
             const GicpSettings& gicp, const CorrelativeSettings& correlative,
             double loop_kernel_width, const Parallel& parallel);

  /// Whether a keyframe estimated at `pose` should be kept.
  bool wants(const SE2& pose, const PoseGraph& graph) const;
  /// Keeps the keyframe at graph pose `pose` (its prepared scan `scan`, its map scan), then,
  /// when a search is due, returns it: candidates among kept keyframes older than
  /// `oldest_window_pose`. `first_of_session`: the first keyframe of a continued session,
  /// which every kept keyframe may close with at once (it is loop.min_travel further on than
  /// the last before it).
  std::optional<LoopSearch> keep(const PoseGraph& graph, std::size_t pose,
                                 std::shared_ptr<const PreparedScan> scan,
                                 std::shared_ptr<const MapScan> map_scan,
                                 std::size_t oldest_window_pose, bool first_of_session = false);
  /// Verifies a search's candidates on `parallel`'s threads. Reads nothing keep() and count()
  /// change: it may run on another thread while they are called.
  std::vector<LoopVerdict> verify(const LoopSearch& search, const Parallel& parallel) const;
  /// Counts a verified search's verdicts (in order: the same on any threads); returns the
  /// closures accepted. Where `graph`'s estimate already agreed with every one of them, the
  /// next search is loop.settled_attempt_distance on.
  std::vector<LoopClosure> count(const PoseGraph& graph, const LoopSearch& search,
                                 const std::vector<LoopVerdict>& verdicts);
  /// keep(), verify() and count() at once.
  std::vector<LoopClosure> add(const PoseGraph& graph, std::size_t pose,
                               std::shared_ptr<const PreparedScan> scan,
                               std::shared_ptr<const MapScan> map_scan,
                               std::size_t oldest_window_pose, bool first_of_session = false);
  /// Counts afresh: the statistics of a continued session are its own.
  void reset_stats() { stats_ = {}; }

  const std::vector<StoredKeyframe>& keyframes() const { return kept_; }
  const LoopStats& stats() const { return stats_; }
  LoopCloserState state() const { return {kept_, travel_at_search_, stats_}; }
  void restore(LoopCloserState state);

 private:
  using Candidate = LoopSearch::Candidate;
  /// Kept keyframes within their search radius of the newest, nearest first, at most
  /// loop.max_candidates, no two within one submap of each other.
  std::vector<Candidate> candidates(const PoseGraph& graph, const std::vector<double>& along,
                                    std::size_t oldest_window_pose) const;
  /// The first `most` of `ranked` (best first) no two of which lie within one submap.
  std::vector<Candidate> apart(const std::vector<Candidate>& ranked, int most) const;
  /// The loop.alike_places kept keyframes whose places look most like the newest's, no two
  /// within one submap of each other, then kept keyframes loop.place_spacing apart along the
  /// path, loop.max_place_candidates in all (every k-th, starting where `turn` says, when there
  /// are more).
  std::vector<Candidate> place_candidates(const std::vector<double>& along,
                                          std::size_t oldest_window_pose, std::size_t turn) const;
  /// Copies into `candidate` what verifying it reads: its submap, the newest's estimate in its
  /// frame, a place's confirming keyframe.
  void copy_out(const PoseGraph& graph, Candidate* candidate) const;
  /// The newest kept keyframe's place, with the loop.place_keyframes kept before it.
  PlaceDescriptor describe_newest(const PoseGraph& graph) const;
  /// Whether kept keyframe `i` may close a loop with the newest (older than the window and
  /// loop.min_travel behind it). Kept keyframes are in order: once one may not, none after may.
  bool may_close(std::size_t i, std::size_t oldest_window_pose) const;
  /// Whether the candidate's confirming keyframe matches `place` where the newest's pose there
  /// (`T_place_newest`) and the path between them put it.
  bool confirmed(const Candidate& candidate, const CorrelativeTarget& place,
                 const SE2& T_place_newest) const;
  /// For each kept keyframe, the metres between it and the newest along the shortest path
  /// through kept keyframes in order (the distance travelled between them) and loop factors
  /// (none): how far the two estimates may have drifted apart.
  std::vector<double> graph_distances(const PoseGraph& graph) const;
  /// Verifies the newest keyframe (graph pose `newest_pose`, its scan `scan`) against the
  /// submap around `candidate`.
  LoopVerdict verify(const Candidate& candidate, std::size_t newest_pose, const PreparedScan& scan,
                     const Parallel& parallel) const;

  LoopSettings settings_;
  PreprocessSettings preprocess_;
  GicpSettings gicp_;
  CorrelativeSettings correlative_;
  double kernel_width_;
  const Parallel& parallel_;
  std::vector<StoredKeyframe> kept_;
  double travel_at_search_ = -1e300;
  LoopStats stats_;
};

}  // namespace a1slam
