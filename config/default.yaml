# a1slam configuration: every setting with its value; a file needs only the ones it changes.
threads: 2  # registrations run in parallel on this many threads

preprocess:
  range_min: 0.1  # m; shorter beams are dropped
  range_max: 30  # m; longer beams are dropped
  voxel_size: 0.04  # m; points sharing a voxel are merged (0 = off)
  covariance_neighbors: 15  # points around each point, in sweep order, for its covariance
  neighbor_radius: 0.5  # m; farther neighbours are not used, unless within neighbor_spacings
  neighbor_spacings: 3  # beam spacings at a point's range its neighbours may be apart (0 = the radius alone)
  covariance_epsilon: 0.001  # GICP regularisation: eigenvalues become (1, epsilon)
  deskew: true  # undo motion during the sweep with the predicted velocity
  infer_sweep_time: true  # 360-degree scans without beam timing: spread their beams over the median scan period (a rotating scanner)

gicp:
  max_correspondence_distance: 0.2  # m, search radius for correspondences
  coarse_correspondence_distance: 0.6  # m, radius of a first coarse stage (0 = none)
  max_iterations: 30  # Gauss-Newton iterations per stage
  translation_tolerance: 0.001  # m; converged when an update is below both tolerances
  rotation_tolerance: 0.001  # rad
  kernel: cauchy  # robust kernel on correspondences: none, huber, cauchy
  kernel_width: 1  # of that kernel, in Mahalanobis units
  min_points: 20  # fewer points in either scan: the registration fails
  min_inlier_ratio: 0.3  # fewer source points with a correspondence: the registration fails

window:
  size: 12  # keyframes each new scan is registered against
  keyframe_distance: 0  # m moved since the last keyframe to make a new one (0 with keyframe_angle 0: every scan)
  keyframe_angle: 0  # rad turned since the last keyframe to make a new one
  still_distance: 0.003  # m; a scan registered this close to the newest keyframe (and within still_angle_deg) stands still: it keeps its pose, but is no keyframe and its factors are not kept (0 and 0: off)
  still_angle_deg: 0.2  # deg, the same for rotation

factors:
  information: gicp  # fixed (the sigmas below) or gicp (registration information x gicp_scale)
  sigma_x: 0.01  # m, fixed sigma along x
  sigma_y: 0.01  # m, fixed sigma along y
  sigma_theta_deg: 1  # deg, fixed sigma of the rotation
  gicp_scale: 1  # scale from GICP information (its cost's Hessian) to 1/m^2 (information: gicp)
  min_degeneracy: 0.01  # registrations less constrained than this add no factor (0..1)
  weak_degeneracy: 0.2  # with odometry, a registration less constrained than this (0..1) weighs along its least constrained direction only degeneracy/this of its information, so odometry holds what the scans barely do (0: off)
  max_fitness: 0.05  # m, mean distance of the source points to their target lines above which a registration adds no factor
  kernel: cauchy  # robust kernel on skip and odometry factors: none, huber, cauchy
  kernel_width: 3  # of that kernel, in sigmas

prior:
  x: 0  # m, first pose
  y: 0  # m
  theta_deg: 0  # deg
  sigma_xy: 0.001  # m, how firmly the first pose is held
  sigma_theta_deg: 0.01  # deg

motion:
  use_odometry: false  # predict from odometry and add odometry factors
  odometry_sigma_xy: 0.05  # m per m travelled, odometry factors
  odometry_sigma_theta_deg: 2  # deg per rad turned (plus 0.5 deg), odometry factors
  odometry_max_speed: 5  # m/s; an odometry step faster (plus 0.5 m) is a jump, not used for prediction or factors
  odometry_max_turn_rate_deg: 360  # deg/s; an odometry step turning faster (plus 30 deg) is a jump
  odometry_search_xy: 0.3  # m; with odometry, the pose is searched within ±(this + odometry_search_share × distance) of its step
  odometry_search_deg: 10  # deg; ... and within ±(this + odometry_search_share × turn)
  odometry_search_share: 0.5  # share of odometry's step it may be wrong by, beyond those
  use_imu: false  # predict the rotation from gyro yaw rates
  max_gap: 1  # s; after a longer gap between scans, predict no motion ...
  max_gap_periods: 3  # ... unless it is also no longer than this many recent scan intervals (median of ten): keyframe logs seconds apart keep their motion
  velocity_agreement: 0.25  # share of the faster (plus 0.05 m/s) the last two steps' velocities may differ by for the velocity to count as measured (frontend.velocity_registrations)
  velocity_span: 0.3  # s of past poses the constant-velocity model (and deskewing) averages over
  redeskew_threshold: 0.005  # m and rad: deskew and register again when the registered motion moves the end of the sweep this much from the prediction
  measure_sweep: true  # correct each scan's deskewing by the motion during its sweep that its window registrations measure, and move them with it (not with use_imu)
  sweep_damping: 0.1  # that correction is damped by this share of its information's mean eigenvalue, so what the registrations barely measure stays as extrapolated
  sweep_max_speed_change: 0.5  # m/s; the most that correction changes the velocity ...
  sweep_max_turn_change: 1  # rad/s; ... and the turn rate (beyond either: the turn-rate hypotheses are tried first)
  recovery_yaw_step_deg: 12  # deg, yaw offsets tried when registration against the newest keyframe fails
  recovery_yaw_steps: 3  # offsets tried on each side (0 = no recovery search)
  turn_rate_step: 1  # rad/s; when most of the window fails to register (a turn burst bent the sweep), the scan is tried again as if the robot had turned this much faster or slower since the last scan, deskewed and predicted so
  turn_rate_steps: 3  # such hypotheses on each side (0: none); the one most of the window agrees with is kept
  fallback_sigma_xy: 0.2  # m, motion-model factor when no registration succeeded
  fallback_sigma_theta_deg: 15  # deg, of that factor

frontend:
  correlative: true  # use the correlative matcher where GICP alone does not hold (failed, or moved further than trusted)
  trusted_correction: 0.3  # m; an anchor registration moving the prediction further is checked by the correlative matcher
  trusted_correction_deg: 10  # deg, the same for rotation (and a scan turned further from a velocity extrapolated is not held to it along a corridor: frontend.velocity_registrations)
  max_ambiguity: 1  # a correlative match whose clearly different rival scores above this share of its score is not used (0..1)
  submap_keyframes: 12  # newest window keyframes rasterised into the correlative matcher's target
  target_gap_fill: 1.5  # m; gaps up to this long along a wall between a keyframe's points are filled in that target (a wall seen at a grazing angle; 0: off)
  normal_balance_weight: 4  # where one surface direction holds normal_balance_share of a scan's points (a corridor), the correlative matcher counts points facing rarer directions (its far end) up to this many times (1: off)
  normal_balance_share: 0.5  # share of a scan's points (0..1) one surface direction must hold to be balanced so
  turn_cost: 0.05  # correlative score (0..1) taken off per squared radian turned from the prediction: of near-equal matches the least turned wins
  translation_cost: 0.02  # the same per squared metre moved from the predicted position
  velocity_registrations: 3  # a scan making at least this many skip factors measures the velocity: where every registration of a later one is degenerate (a corridor), its pose follows that velocity along the direction they leave free (0: never)
  max_registration_turn_deg: 45  # deg; a registration turning further from its initial guess slid into another minimum and is not used (180: no bound)
  agreement_distance: 0.1  # m; choosing between registrations of the window, what counts is how many skip factors put the scan within this ...
  agreement_angle_deg: 3  # ... and these deg of one another

correlative:
  resolution: 0.05  # m, finest cell of the correlative matcher's likelihood grid
  sigma: 0.1  # m, spread of the likelihood around each target point
  linear_window: 2  # m, searched +-this in x and y around the prediction
  angular_window_deg: 90  # deg, searched +-this around the prediction (180: every turn); a registration turning the prediction further is refused as implausible
  min_angular_step_deg: 0.2  # deg; the angular step moves the scan's far points (90th percentile range) by one cell, within these bounds
  max_angular_step_deg: 1  # deg
  depth: 7  # max-pooled grids for branch and bound: the coarsest cell is 2^(depth-1) fine cells
  min_score: 0.25  # 0..1, mean likelihood of the scan's points below which nothing matches
  distinct_distance: 0.5  # m; a pose this far from the best (or distinct_angle_deg turned) is a rival for the ambiguity test
  distinct_angle_deg: 10  # deg

loop:
  enabled: true  # search for loop closures (keyframes are kept for the map and closures either way)
  keyframe_distance: 0.3  # m moved since the last kept keyframe to keep a new one (for closures and the map)
  keyframe_angle_deg: 15  # deg turned, the same
  min_travel: 10  # m travelled between two keyframes before they may close a loop
  search_radius: 1.5  # m around the new keyframe's estimate searched for a kept keyframe linked to it, when odometry measured the motion
  scan_only_search_radius: 3  # m, the same when the motion comes from the scans alone (one wrong wide-search step bends what follows by metres)
  radius_growth: 0.05  # m of search radius per m between the two keyframes along the graph (kept keyframes in order and accepted closures): drift
  max_search_radius: 5  # m, the most the radius grows to
  angular_window_deg: 30  # deg searched either side of the estimated relative rotation
  attempt_distance: 1  # m travelled between two searches for closures (bounds the work)
  settled_attempt_distance: 3  # m to the next search after one whose every closure the estimate already agreed with (within the two below: a place mapped consistently); at most attempt_distance: off
  settled_translation: 0.01  # m, a closure this close to the estimate agrees with it ...
  settled_rotation_deg: 0.25  # ... deg, and this close in rotation
  max_candidates: 2  # candidates verified per search, nearest first
  submap_keyframes: 5  # kept keyframes either side of a candidate rasterised into its submap
  min_score: 0.5  # 0..1, correlative score a closure needs (and a place closure's confirming keyframe)
  max_ambiguity: 0.9  # a clearly different pose scoring above this share of the best: the closure is rejected
  min_inlier_ratio: 0.5  # share of the scan's points GICP must match in the submap
  max_fitness: 0.04  # m, GICP mean point-to-line distance a closure may have
  min_degeneracy: 0.05  # 0..1; a closure less constrained in some direction (a corridor) is rejected (a place closure: see loop.place_min_degeneracy)
  sigma_xy: 0.05  # m, sigma of a loop factor
  sigma_theta_deg: 1  # deg, sigma of a loop factor
  place_search_every: 5  # m travelled between place searches, when no kept keyframe is in reach: the newest is tried at kept places anywhere, those that look alike first (drift beyond any radius; 0: never)
  max_place_candidates: 64  # places tried per place search (each a correlative search on a grid of its own)
  place_keyframes: 10  # kept keyframes before one whose points its place descriptor holds too
  place_rings: 20  # rings of range in a kept keyframe's place descriptor (its points and those of the loop.place_keyframes kept before it, by range and bearing)
  place_sectors: 60  # sectors of bearing in it (the rotation a comparison tells is one sector)
  place_range: 20  # m, its outer ring; further points are left out
  alike_places: 4  # of those, the kept keyframes whose places look most like the newest's, tried first (loop.angular_window_deg around the rotation the descriptors tell)
  place_spacing: 3  # m travelled between two places tried after those alike (in every rotation; when there are more, a different share each search)
  place_linear_window: 1.5  # m searched around each place
  place_resolution: 0.1  # m, finest cell of a place's likelihood grid (coarser than correlative.resolution: the grids span the places' scans)
  place_min_score: 0.75  # 0..1, correlative score a place closure needs
  place_max_ambiguity: 0.8  # the same as loop.max_ambiguity, for a place closure
  place_confirm_travel: 3  # m travelled before the newest to the kept keyframe whose own search at the place must confirm a place closure (one that matches the place nowhere: the next kept one back, up to twice this travel) ...
  place_confirm_distance: 0.3  # ... m from where the closure and the path put it ...
  place_confirm_angle_deg: 3  # ... and deg
  place_min_degeneracy: 0.01  # 0..1; a place closure less constrained than loop.min_degeneracy but not than this keeps the directions it constrains (a corridor: its heading and side)
  place_max_turn_per_m: 2  # deg a place closure may turn the estimate per m between the two along the graph (at least loop.angular_window_deg) ...
  place_max_shift_share: 0.1  # ... nor move it further than its turn's lever over that distance plus this share of it (a corridor's axis left out)

global:
  loop_kernel_width: 3  # sigmas of a loop factor's error at which Dynamic Covariance Scaling starts to weigh it down
  gnc_step: 4  # graduated non-convexity: the kernel narrows by this factor per stage, from one that admits every closure
  stage_iterations: 3  # Gauss-Newton iterations per stage
  outlier_weight: 0.5  # a closure weighed below this after the solve is counted as rejected by the back end
  chain_sigma_xy: 0.005  # m; solves after closures run on the kept keyframes, linked in order by their relative estimates with this sigma ...
  chain_sigma_xy_per_m: 0.02  # ... plus this per m apart
  chain_sigma_theta_deg: 0.05  # deg, the same for rotation ...
  chain_sigma_theta_per_rad: 0.01  # ... plus this per rad turned
  weak_link_registrations: 1  # a link over a keyframe registered against at most this many window keyframes, with no odometry, is weak ...
  weak_link_scale: 20  # ... and its sigmas are this many times larger: closures bend the path where the front end was unsure
  background: true  # verify loop closure candidates and solve after closures on threads of their own, so the per-scan pose does not wait for them: closures join the graph, and the poses move, global.background_lag later; false: at once
  background_lag: 2  # s of the scans' time: a background search or solve is taken in by the first scan this long after the one that started it, waited for there if still running, never before: the same result on any machine; 0: as soon as it ends, never waited for

solver:
  window_iterations: 5  # Gauss-Newton iterations per scan in the fixed-lag window
  batch_iterations: 30  # Gauss-Newton iterations of the final whole-graph solve
  tolerance: 1e-06  # m and rad; stop when every update is below this

map:
  resolution: 0.05  # m per cell of the occupancy grid
  hit_probability: 0.7  # P(occupied) a beam's end adds to its cell
  miss_probability: 0.4  # P(occupied) a beam adds to the cells it passes
  clamp: 5  # largest |log odds| of a cell, so the map can change its mind
  no_return_range: 4  # m of free space traced along beams with no return (0 = none)
  max_range: 30  # m; longer returns are traced as free up to here, without a hit
  occupied_threshold: 0.65  # P above which a cell is occupied (map_server)
  free_threshold: 0.196  # P below which a cell is free (map_server)
  max_memory_mib: 512  # MiB the grid may take (4 bytes a cell); a scan that would grow it beyond is left out

localization:
  submap_radius: 8  # m; saved keyframes within this of a scan's predicted pose ...
  submap_keyframes: 20  # ... the nearest this many of them are its registration target
  max_fitness: 0.05  # m, GICP mean point-to-line distance beyond which a scan is not localized (a miss)
  min_inlier_ratio: 0.5  # share of the scan's points the registration must match (0..1)
  lost_after: 3  # misses in a row after which tracking is lost and the whole map is searched
  search_resolution: 0.05  # m, finest cell of the whole map's likelihood grid (global localization)
  search_min_score: 0.4  # 0..1, score a whole-map match needs
  search_max_ambiguity: 0.9  # a clearly different pose scoring above this share of the best: ambiguous, searched again (0..1)
  search_interval: 5  # while lost, the whole map is searched with the first scan and then every this many scans (bounds the per-scan cost)
  search_hypotheses: 6  # an ambiguous search's best pose and rivals, at most this many, are followed ...
  hypothesis_scans: 3  # ... this many scans, each registered near it; one that fails is dropped
  hypothesis_margin: 0.5  # of those that survive, the best is chosen when its share of the last scan unmatched is at most this share of the next one's (0..1)
  hypothesis_min_inliers: 0.8  # and it must match at least this share of its last scan ...
  hypothesis_max_fitness: 0.025  # ... within this fitness (m)
