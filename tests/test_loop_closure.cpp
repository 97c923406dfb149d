// Loop closure and the robust back end: DCS's kernel, graduated non-convexity closing a drift of
// metres, one false closure that bends the map under a Huber loss but not under DCS, and the
// office world at 800 m with and without closures (and with a tenth of them false).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <thread>

#include "a1slam/eval/metrics.hpp"
#include "a1slam/global_optimizer.hpp"
#include "a1slam/loop_closure.hpp"
#include "a1slam/occupancy_grid.hpp"
#include "a1slam/pipeline.hpp"
#include "a1slam/preprocess.hpp"
#include "a1slam/sim/simulator.hpp"
#include "a1slam/solver.hpp"
#include "scan_factory.hpp"

namespace a1slam {
namespace {

TEST(RobustKernel, DcsIsQuadraticInsideItsWidthAndBoundedOutside) {
  const double width = 3.0, phi = 9.0;
  EXPECT_DOUBLE_EQ(robust_weight(RobustKernel::dcs, width, 4.0), 1.0);
  EXPECT_DOUBLE_EQ(robust_cost(RobustKernel::dcs, width, 4.0), 4.0);
  EXPECT_NEAR(robust_cost(RobustKernel::dcs, width, phi * (1 + 1e-12)), phi, 1e-9);  // continuous
  EXPECT_NEAR(robust_weight(RobustKernel::dcs, width, 3.0 * phi), 0.25, 1e-12);      // (2Φ/4Φ)²
  EXPECT_LT(robust_cost(RobustKernel::dcs, width, 1e12), 3.0 * phi);
  EXPECT_GT(robust_cost(RobustKernel::dcs, width, 1e12), 2.99 * phi);
  // The weight is the cost's derivative: a central difference agrees.
  const double s = 40.0, h = 1e-4;
  EXPECT_NEAR((robust_cost(RobustKernel::dcs, width, s + h) -
               robust_cost(RobustKernel::dcs, width, s - h)) /
                  (2 * h),
              robust_weight(RobustKernel::dcs, width, s), 1e-6);
  EXPECT_EQ(robust_kernel_from_string("dcs"), RobustKernel::dcs);
}

// Twice round a 10 m × 6 m rectangle, 0.5 m steps; the second lap revisits the first.
std::vector<SE2> two_laps() {
  std::vector<SE2> truth;
  SE2 pose;
  for (int lap = 0; lap < 2; ++lap) {
    for (const double side : {10.0, 6.0, 10.0, 6.0}) {
      for (int k = 0; k < static_cast<int>(side / 0.5); ++k) {
        truth.push_back(pose);
        pose = pose * SE2(0.5, 0.0, 0.0);
      }
      pose = pose * SE2(0.0, 0.0, M_PI / 2);
    }
  }
  return truth;
}

constexpr std::size_t kLap = 64;  // poses per lap

SE2 drifted_step(const std::vector<SE2>& truth, std::size_t i, double drift) {
  return truth[i - 1].between(truth[i]) * SE2(0, 0, drift);
}

// A chain of steps that each turn `drift_per_pose` rad too far (as a drifting front end's),
// its poses where those steps put them.
PoseGraph drifted_chain(const std::vector<SE2>& truth, double drift_per_pose) {
  PoseGraph g;
  SE2 estimate = truth[0];
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (i > 0) estimate = estimate * drifted_step(truth, i, drift_per_pose);
    g.add_pose(static_cast<double>(i), estimate, true);
  }
  Factor prior;
  prior.kind = FactorKind::prior;
  prior.measurement = truth[0];
  prior.information = information_from_sigmas(1e-3, 1e-3, 1e-4);
  g.add_factor(prior);
  for (std::size_t i = 1; i < truth.size(); ++i) {
    Factor step;
    step.kind = FactorKind::odometry;
    step.from = i - 1, step.to = i;
    step.measurement = drifted_step(truth, i, drift_per_pose);
    step.information = information_from_sigmas(0.02, 0.02, 0.5 * kRadPerDeg);
    g.add_factor(step);
  }
  return g;
}

Factor loop(std::size_t from, std::size_t to, const SE2& measurement, RobustKernel kernel,
            double width) {
  Factor f;
  f.kind = FactorKind::loop;
  f.from = from, f.to = to;
  f.measurement = measurement;
  f.information = information_from_sigmas(0.05, 0.05, kRadPerDeg);
  f.kernel = kernel;
  f.kernel_width = width;
  return f;
}

double max_error(const PoseGraph& g, const std::vector<SE2>& truth) {
  double worst = 0.0;
  for (std::size_t i = 0; i < truth.size(); ++i)
    worst = std::max(worst, (g.pose(i).translation() - truth[i].translation()).norm());
  return worst;
}

// Two true closures, half a lap apart; one false one (2 m, 45° off) between them.
void add_closures(PoseGraph* g, const std::vector<SE2>& truth, RobustKernel kernel, double width) {
  for (std::size_t i = 0; i < kLap; i += kLap / 2)
    g->add_factor(loop(i, i + kLap, truth[i].between(truth[i + kLap]), kernel, width));
  const std::size_t a = 20, b = 20 + kLap + 8;
  g->add_factor(loop(a, b, truth[a].between(truth[b]) * SE2(2.0, 0.0, M_PI / 4), kernel, width));
}

TEST(GlobalOptimizer, ClosesALoopMetresOffFromItsConvexStart) {
  const std::vector<SE2> truth = two_laps();
  PoseGraph g = drifted_chain(truth, 0.3 * kRadPerDeg);
  const double drifted = max_error(g, truth);
  ASSERT_GT(drifted, 3.0) << "the test needs a drift of metres";
  for (std::size_t i = 0; i < kLap; i += 8)
    g.add_factor(loop(i, i + kLap, truth[i].between(truth[i + kLap]), RobustKernel::dcs, 3.0));
  const GlobalReport r = GlobalOptimizer({}, {}).optimize(g);
  EXPECT_GT(r.stages, 1) << "a closure metres off is graduated";
  EXPECT_EQ(r.outliers, 0u);
  EXPECT_LT(max_error(g, truth), 0.1 * drifted) << drifted << " m before";
}

TEST(GlobalOptimizer, OneFalseClosureBendsTheMapUnderHuberButNotUnderDcs) {
  const std::vector<SE2> truth = two_laps();
  PoseGraph huber = drifted_chain(truth, 0.0);
  PoseGraph dcs = huber;
  add_closures(&huber, truth, RobustKernel::huber, 3.0);  // the same width as DCS
  add_closures(&dcs, truth, RobustKernel::dcs, 3.0);
  SparseSolver().solve(huber, all_poses(huber), 50, 1e-8);
  const GlobalReport r = GlobalOptimizer({}, {}).optimize(dcs);
  EXPECT_GT(max_error(huber, truth), 0.15) << "a Huber loss alone does not hold";
  EXPECT_LT(max_error(dcs, truth), 0.02);
  EXPECT_EQ(r.loops, 3u);
  EXPECT_EQ(r.outliers, 1u) << "the false closure is weighed out, the true ones kept";
}

TEST(GlobalOptimizer, ScansBetweenKeptPosesFollowThem) {
  const std::vector<SE2> truth = two_laps();
  PoseGraph g = drifted_chain(truth, 0.1 * kRadPerDeg);
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < truth.size(); i += 4) kept.push_back(i);
  for (std::size_t i = 0; i < kLap; i += 8)
    g.add_factor(loop(i, i + kLap, truth[i].between(truth[i + kLap]), RobustKernel::dcs, 3.0));
  PoseGraph whole = g;
  GlobalSettings settings;  // the links of 4 steps as uncertain as those steps together
  settings.chain_sigma_xy = 2 * 0.02, settings.chain_sigma_xy_per_m = 0.0;
  settings.chain_sigma_theta_deg = 2 * 0.5, settings.chain_sigma_theta_per_rad = 0.0;
  const GlobalOptimizer optimizer(settings, {});
  optimizer.optimize(whole);
  const double drifted = max_error(g, truth), solved = max_error(whole, truth);
  // The reduced graph corrects as much as the whole one does, the poses between kept ones
  // following them; the solve between then settles them on their own factors.
  optimizer.optimize_kept(g, kept, 0);
  EXPECT_LT(max_error(g, truth), 2.0 * solved) << drifted << " m before, whole graph " << solved;
  optimizer.solve_between(g, kept);
  EXPECT_LT(max_error(g, truth), 2.0 * solved) << drifted << " m before, whole graph " << solved;
  EXPECT_LT(solved, 0.1 * drifted);
  EXPECT_THROW(optimizer.optimize_kept(g, {4, 8}, 0), std::invalid_argument);
}

// A background solve works on a copy while the graph grows on: the poses copied move as a
// synchronous solve moves them, and every pose after the last kept one keeps its pose
// relative to it (the window and the online pose are re-anchored, not re-solved).
TEST(GlobalOptimizer, ACopySolvedWhileTheGraphGrowsCorrectsThePosesAddedSince) {
  const std::vector<SE2> truth = two_laps();
  const PoseGraph whole = drifted_chain(truth, 0.1 * kRadPerDeg);
  const std::size_t copied_poses = 100;
  PoseGraph g;  // the first 100 poses with their factors and the closures among them
  for (std::size_t i = 0; i < copied_poses; ++i) g.add_pose(whole.time(i), whole.pose(i), true);
  for (const Factor& f : whole.factors())
    if (f.to < copied_poses) g.add_factor(f);
  std::vector<std::size_t> kept, loops;
  for (std::size_t i = 0; i < copied_poses; i += 4) kept.push_back(i);
  for (std::size_t i = 0; i + kLap < copied_poses; i += 8)
    loops.push_back(
        g.add_factor(loop(i, i + kLap, truth[i].between(truth[i + kLap]), RobustKernel::dcs, 3.0)));
  PoseGraph at_once = g;
  const GlobalOptimizer optimizer({}, {});
  optimizer.optimize_kept(at_once, kept, 0);

  KeptProblem problem = optimizer.copy_kept(g, kept, loops, 0);
  for (std::size_t i = copied_poses; i < truth.size(); ++i) {  // the run goes on meanwhile
    g.add_pose(whole.time(i), whole.pose(i), true);
    for (const std::size_t id : whole.factors_of(i))
      if (whole.factors()[id].to == i) g.add_factor(whole.factors()[id]);
  }
  const std::size_t last_kept = kept.back();
  g.set_pose(copied_poses - 1, g.pose(copied_poses - 1) * SE2(0.01, 0.0, 0.0));  // the window
  std::vector<SE2> relative;  // of every later pose to the last kept one, before the correction
  for (std::size_t i = last_kept; i < g.size(); ++i)
    relative.push_back(g.pose(last_kept).between(g.pose(i)));
  optimizer.solve(problem);
  GlobalOptimizer::apply(problem, g);

  for (std::size_t i = 0; i + 1 < copied_poses; ++i) {
    EXPECT_NEAR(g.pose(i).x(), at_once.pose(i).x(), 1e-9) << "pose " << i;
    EXPECT_NEAR(g.pose(i).theta(), at_once.pose(i).theta(), 1e-9) << "pose " << i;
  }
  for (std::size_t i = last_kept; i < g.size(); ++i) {
    const SE2 now = g.pose(last_kept).between(g.pose(i));
    EXPECT_NEAR(now.x(), relative[i - last_kept].x(), 1e-9) << "pose " << i;
    EXPECT_NEAR(now.theta(), relative[i - last_kept].theta(), 1e-9) << "pose " << i;
  }
  EXPECT_LT(max_error(g, truth), 0.5 * max_error(whole, truth)) << "the later poses follow";
  for (const std::size_t id : loops) EXPECT_EQ(g.factors()[id].kernel, RobustKernel::dcs);
}

struct OfficeRun {
  double ape = 0.0;
  PoseGraph graph;
  Trajectory online;
  std::vector<std::size_t> kept;
  LoopStats loops;
};

OfficeRun run_office(const sim::SimulatedRun& sim, bool closures) {
  SlamConfig config;
  config.loop.enabled = closures;
  config.global.background = false;  // the run repeats bit for bit
  Pipeline pipeline(config);
  for (const Scan& scan : sim.scans) pipeline.add_scan(scan);
  pipeline.optimize_all();
  OfficeRun run;
  run.ape = eval::ape(sim.ground_truth, pipeline.trajectory()).translation.rmse;
  run.graph = pipeline.graph();
  run.online = pipeline.online_trajectory();
  for (const auto& k : pipeline.kept_keyframes()) run.kept.push_back(k.pose);
  run.loops = pipeline.loop_stats();
  return run;
}

// The graph of a run from its drifted online poses, the closures solved again; every tenth
// loop factor replaced by a false one (1-3 m, 10-90 degrees off) when `falsify`.
double resolve(const OfficeRun& run, const sim::SimulatedRun& sim, bool falsify) {
  PoseGraph g;
  for (std::size_t i = 0; i < run.graph.size(); ++i)
    g.add_pose(run.graph.time(i), run.online.poses()[i].pose, run.graph.keyframe(i));
  std::size_t loops = 0;
  for (Factor f : run.graph.factors()) {
    if (f.kind == FactorKind::loop && falsify && loops++ % 10 == 0) {
      const double k = static_cast<double>(loops % 7) / 6.0;  // 0..1, spread over the range
      f.measurement = f.measurement * SE2(1.0 + 2.0 * k, 0.5, (10.0 + 80.0 * k) * kRadPerDeg);
    }
    g.add_factor(f);
  }
  const GlobalOptimizer optimizer({}, {});
  optimizer.optimize_kept(g, run.kept, 0);
  optimizer.solve_between(g, run.kept);
  Trajectory t;
  for (std::size_t i = 0; i < g.size(); ++i) t.push_back(g.time(i), g.pose(i));
  return eval::ape(sim.ground_truth, t).translation.rmse;
}

TEST(LoopClosure, OfficeAt800MetresThreeTimesBetterAndFalseClosuresDoNotBendIt) {
  // The hard profile (tilt, floor hits, 360 beams, more noise: 0.38 m without closures, 0.019
  // m with): with the sweep measured the default one barely drifts (0.022 m in 800 m against
  // 0.005 m with closures), too little for the ratio to tell closures working from not.
  sim::SimulationSettings s = sim::preset("office_loop", true);
  s.path.duration = 1000.0;  // 800 m, ten laps
  const sim::SimulatedRun sim = sim::simulate(s);
  const OfficeRun with = run_office(sim, true);
  const OfficeRun without = run_office(sim, false);
  EXPECT_GT(with.loops.accepted, 100u);
  EXPECT_EQ(without.loops.accepted, 0u);
  EXPECT_LT(3.0 * with.ape, without.ape) << with.ape << " m with closures, " << without.ape;
  // Memory: what is kept beyond the window is taken by distance, not every scan.
  EXPECT_LT(with.kept.size(), sim.scans.size() / 3);
  const double clean = resolve(with, sim, false);
  const double falsified = resolve(with, sim, true);
  EXPECT_LT(clean, 0.1);
  EXPECT_LT(falsified, 1.5 * clean) << clean << " m clean";
}

// In the background, a solve never runs within add_scan: it starts after the scan that found
// the closure and is carried in at the start of a later one, which says so. A loop search is
// verified while scans go on, and a later scan than the kept one adds its closures; none is
// lost. The run is as accurate as with every search and solve at once.
TEST(LoopClosure, BackgroundSearchesAndSolvesAreCarriedInLaterAndKeepTheAccuracy) {
  sim::SimulationSettings s = sim::preset("office_loop", true);  // noisier: it drifts
  s.path.duration = 250.0;                                       // two laps and a half
  const sim::SimulatedRun sim = sim::simulate(s);
  std::map<bool, double> ape;
  std::map<bool, std::size_t> accepted;
  for (const bool background : {false, true}) {
    SlamConfig config;
    config.global.background = background;
    // Taken in well before the next search starts (a metre on), which would wait for it.
    config.global.background_lag = 0.5;
    Pipeline pipeline(config);
    std::size_t solves = 0, corrected = 0, closures = 0, carried = 0;
    for (const Scan& scan : sim.scans) {
      const ScanResult r = pipeline.add_scan(scan);
      closures += r.loop_closures;
      carried += r.kept ? 0 : r.loop_closures;
      const std::size_t now = pipeline.stats().global_solves;
      EXPECT_EQ(now - solves, r.corrected ? 1u : 0u) << "scan " << r.pose;
      if (!background && now > solves) {
        EXPECT_GT(r.loop_closures, 0u) << "a synchronous solve runs with its closure";
      }
      corrected += r.corrected ? 1 : 0;
      solves = now;
    }
    EXPECT_GT(solves, 0u) << "background " << background;
    EXPECT_EQ(corrected, solves);
    EXPECT_GT(closures, 0u);
    if (background) {
      EXPECT_GT(carried, closures / 2) << closures << " closures: most arrive after their scan";
    } else {
      EXPECT_EQ(carried, 0u) << "a synchronous search's closures come with its kept keyframe";
    }
    pipeline.optimize_all();
    accepted[background] = pipeline.loop_stats().accepted;
    // The last search may end in optimize_all, with no scan to say so.
    EXPECT_LE(closures, accepted[background]);
    EXPECT_LE(accepted[background],
              closures + static_cast<std::size_t>(config.loop.max_candidates));
    ape[background] = eval::ape(sim.ground_truth, pipeline.trajectory()).translation.rmse;
  }
  EXPECT_LT(ape[true], 1.5 * ape[false] + 0.005) << ape[false] << " m with every solve at once";
  EXPECT_NEAR(static_cast<double>(accepted[true]), static_cast<double>(accepted[false]),
              0.2 * static_cast<double>(accepted[false]))
      << "the same searches";
  RecordProperty("ape_background_mm", static_cast<int>(1000 * ape[true]));
  RecordProperty("closures_background", static_cast<int>(accepted[true]));
  RecordProperty("closures_synchronous", static_cast<int>(accepted[false]));
  RecordProperty("ape_synchronous_mm", static_cast<int>(1000 * ape[false]));
  EXPECT_LT(ape[false], 0.05);
}

// With global.background_lag, a background search or solve joins the graph at a scan set by
// the scans' time alone, waited for if still running: a run slowed to a crawl on one worker
// thread gives the same poses, bit for bit, as one fed as fast as two threads go. (With a lag
// of 0, results are taken by the first scan after they end, which depends on the machine.)
TEST(BackgroundLag, TheSameRunWhateverTheMachinesSpeed) {
  sim::SimulationSettings s = sim::preset("office_loop", true);  // noisier: it drifts
  s.path.duration = 150.0;                                       // a lap and a half
  const sim::SimulatedRun sim = sim::simulate(s);
  struct Run {
    Trajectory trajectory;
    std::size_t closures = 0, corrected = 0;
  };
  const auto run = [&](int threads, std::chrono::microseconds pause) {
    SlamConfig config;
    config.threads = threads;
    EXPECT_TRUE(config.global.background);  // the default
    Pipeline pipeline(config);
    Run r;
    for (const Scan& scan : sim.scans) {
      const ScanResult result = pipeline.add_scan(scan);
      r.closures += result.loop_closures;
      r.corrected += result.corrected ? 1 : 0;
      std::this_thread::sleep_for(pause);
    }
    pipeline.optimize_all();
    r.trajectory = pipeline.trajectory();
    return r;
  };
  const Run fast = run(2, std::chrono::microseconds(0));
  const Run slow = run(1, std::chrono::microseconds(1500));
  EXPECT_GT(fast.closures, 10u);
  EXPECT_GT(fast.corrected, 1u) << "solves carried in by scans";
  EXPECT_EQ(fast.closures, slow.closures);
  EXPECT_EQ(fast.corrected, slow.corrected);
  ASSERT_EQ(fast.trajectory.size(), slow.trajectory.size());
  for (std::size_t i = 0; i < fast.trajectory.size(); ++i) {
    ASSERT_EQ(fast.trajectory.poses()[i].pose.x(), slow.trajectory.poses()[i].pose.x()) << i;
    ASSERT_EQ(fast.trajectory.poses()[i].pose.y(), slow.trajectory.poses()[i].pose.y()) << i;
    ASSERT_EQ(fast.trajectory.poses()[i].pose.theta(), slow.trajectory.poses()[i].pose.theta())
        << i;
  }
  EXPECT_LT(eval::ape(sim.ground_truth, fast.trajectory).translation.rmse, 0.05);
}

// Walking a small room again and again (the a1_2 preset), the closures agree with the
// estimate to millimetres: after such a search the next is loop.settled_attempt_distance on,
// not a metre, and the map is as good.
TEST(LoopCloser, SearchesLessOftenWhereTheMapIsSettled) {
  sim::SimulationSettings s = sim::preset("a1_2");
  s.path.duration = 90.0;
  const sim::SimulatedRun sim = sim::simulate(s);
  std::map<bool, LoopStats> stats;
  std::map<bool, double> ape;
  for (const bool settled : {false, true}) {
    SlamConfig config;
    config.global.background = false;
    if (!settled) config.loop.settled_attempt_distance = config.loop.attempt_distance;
    Pipeline pipeline(config);
    for (const Scan& scan : sim.scans) pipeline.add_scan(scan);
    pipeline.optimize_all();
    stats[settled] = pipeline.loop_stats();
    ape[settled] = eval::ape(sim.ground_truth, pipeline.trajectory()).translation.rmse;
  }
  EXPECT_GT(stats[false].searches, 10u);
  EXPECT_GT(stats[false].accepted, stats[false].searches);  // two candidates, both close
  EXPECT_LT(4 * stats[true].searches, 3 * stats[false].searches);
  EXPECT_GT(stats[true].accepted, 0u);
  EXPECT_LT(ape[true], 1.2 * ape[false] + 0.001) << ape[false] << " m searching every metre";
  EXPECT_LT(ape[true], 0.01);
}

// The loop closer's search radius. Kept keyframes 0.5 m apart along a 12 m line, then the
// newest, back at the start but estimated 3.2 m to its side (drift): whether the closer
// verifies any candidate says whether the start lay within its radius. The radius is
// loop.search_radius with odometry and loop.scan_only_search_radius without, plus
// loop.radius_growth per metre between the two along the graph, where a loop factor is a
// shortcut of no length.
std::size_t candidates_returning_to_the_start(bool odometry, bool linked_by_closure) {
  LoopSettings settings;              // 1.5 / 3 m, 0.05 per m: 2.7 / 4.2 m when unlinked here
  settings.place_search_every = 0.0;  // the radius alone
  const Parallel parallel;
  LoopCloser closer(settings, {}, {}, {}, 3.0, parallel);
  const sim::World office = sim::office();
  std::vector<SE2> estimates;
  for (int i = 0; i <= 24; ++i) estimates.emplace_back(0.5 * i, 0.0, 0.0);
  estimates.emplace_back(0.0, 3.2, M_PI);
  PoseGraph g;
  std::size_t candidates = 0;
  for (std::size_t i = 0; i < estimates.size(); ++i) {
    const std::size_t pose = g.add_pose(static_cast<double>(i), estimates[i], true);
    if (i > 0) {
      Factor step;
      step.kind = odometry ? FactorKind::odometry : FactorKind::skip;
      step.from = pose - 1, step.to = pose;
      step.measurement = estimates[i - 1].between(estimates[i]);
      step.information = information_from_sigmas(0.02, 0.02, kRadPerDeg);
      g.add_factor(step);
    }
    const bool newest = i + 1 == estimates.size();
    if (newest && linked_by_closure) g.add_factor(loop(1, pose, SE2(), RobustKernel::dcs, 3.0));
    const Scan raw = test::static_scan(office, SE2(2.0 + 0.1 * i, 2.0, 0.0));
    const auto scan = std::make_shared<const PreparedScan>(preprocess(raw, {}));
    const std::size_t before = closer.stats().candidates;
    closer.add(g, pose, scan, std::make_shared<const MapScan>(make_map_scan(raw, scan->points)),
               pose);
    if (newest) candidates = closer.stats().candidates - before;
  }
  return candidates;
}

TEST(LoopCloser, SearchesFurtherFromScansAloneAndNearerAlongClosures) {
  EXPECT_EQ(candidates_returning_to_the_start(true, false), 0u) << "2.7 m radius with odometry";
  EXPECT_GT(candidates_returning_to_the_start(false, false), 0u) << "4.2 m from scans alone";
  EXPECT_EQ(candidates_returning_to_the_start(false, true), 0u)
      << "a closure brings the start within 0.5 m along the graph: 3 m radius";
}

// A place search. Kept keyframes 0.5 m apart along the office's top corridor (16 m, from its
// corner), then the robot, come back, 3.5 m before the newest and at the newest, truly near
// the corner again, but estimated 10 m away in the bottom corridor, beyond every radius, and
// turned by `heading_drift` (rad). A place search at every search. With `blind_between`, a
// keyframe 3.2 m before the newest saw nothing of the place (it faced a cupboard's inside).
// `people` stand within 1.5 m of the keyframe 3.5 m before the newest when it scans, where the
// place saw nobody.
struct PlaceSearch {
  std::vector<LoopClosure> closures;  ///< accepted for the newest
  LoopStats stats;
};
const SE2 kCornerPlace(-9.0, 5.0, 0.0);       // the first kept keyframe
const SE2 kBackAtTheCorner(-8.6, 4.7, 3.05);  // where the newest truly is
PlaceSearch search_from_far_away(LoopSettings settings, double confirming_error,
                                 double heading_drift = 0.25, bool blind_between = false,
                                 int people = 0) {
  if (settings.place_search_every > 0.0) settings.place_search_every = 1.0;  // at every search
  const Parallel parallel;
  LoopCloser closer(settings, {}, {}, {}, 3.0, parallel);
  const sim::World office = sim::office();
  sim::World cupboard;
  cupboard.add_box({-0.5, -0.4}, {0.5, 0.4});
  std::vector<SE2> truth;
  for (int i = 0; i <= 32; ++i) truth.push_back(kCornerPlace * SE2(0.5 * i, 0.0, 0.0));
  const SE2 confirming = kBackAtTheCorner * SE2(-3.5, 0.0, 0.0);  // came from there
  truth.push_back(confirming);
  sim::World crowded = office;
  for (int k = 0; k < people; ++k) {
    const double bearing = (k + 0.5) / people * 2.6 - 1.3;  // rad, ahead of it
    const double range = 1.0 + 0.5 * (k % 2);
    crowded.circles.push_back(
        {confirming * Eigen::Vector2d(range * std::cos(bearing), range * std::sin(bearing)), 0.2});
  }
  const std::size_t blind = truth.size();
  if (blind_between) truth.push_back(kBackAtTheCorner * SE2(-3.2, 0.0, 0.0));
  truth.push_back(kBackAtTheCorner);
  const SE2 drifted(-6.0, -5.0, kBackAtTheCorner.theta() + heading_drift);  // the estimate
  const SE2 step = confirming.between(kBackAtTheCorner) * SE2(confirming_error, 0.0, 0.0);
  PoseGraph g;
  PlaceSearch out;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const bool newest = i + 1 == truth.size(), came_from = i + 1 == blind;
    const bool faces_cupboard = blind_between && i == blind;
    const SE2 estimate = newest           ? drifted
                         : came_from      ? drifted * step.inverse()
                         : faces_cupboard ? drifted * truth[i].between(kBackAtTheCorner).inverse()
                                          : truth[i];
    const std::size_t pose = g.add_pose(static_cast<double>(i), estimate, true);
    if (i > 0) {
      Factor skip;
      skip.from = pose - 1, skip.to = pose;
      skip.measurement = g.pose(pose - 1).between(estimate);
      g.add_factor(skip);
    }
    const Scan raw = faces_cupboard ? test::static_scan(cupboard, SE2())
                     : came_from    ? test::static_scan(crowded, truth[i])
                                    : test::static_scan(office, truth[i]);
    const auto scan = std::make_shared<const PreparedScan>(preprocess(raw, {}));
    out.closures = closer.add(
        g, pose, scan, std::make_shared<const MapScan>(make_map_scan(raw, scan->points)), pose);
  }
  out.stats = closer.stats();
  return out;
}

TEST(LoopCloser, APlaceSearchFindsWhereTheRobotIsBeyondEveryRadius) {
  const PlaceSearch found = search_from_far_away({}, 0.0);
  // The corner's place, tried as one of the kept places 3 m apart, and perhaps a kept keyframe
  // beside it whose place looks most like the newest's.
  ASSERT_GE(found.closures.size(), 1u);
  ASSERT_LE(found.closures.size(), 2u);
  EXPECT_EQ(found.stats.accepted, found.closures.size())
      << "nothing before: the corridor looks alike along it";
  EXPECT_EQ(found.stats.place_accepted, found.closures.size());
  EXPECT_GE(found.stats.place_searches, 7u) << "from 10 m along the corridor on";
  EXPECT_TRUE(std::any_of(found.closures.begin(), found.closures.end(), [](const LoopClosure& c) {
    return c.factor.from == 0;
  })) << "the corner's place";
  for (const LoopClosure& closure : found.closures) {
    const Factor& f = closure.factor;
    ASSERT_LE(f.from, 3u) << "within 1.5 m of the corner";
    const SE2 error = (kCornerPlace * SE2(0.5 * static_cast<double>(f.from), 0.0, 0.0))
                          .between(kBackAtTheCorner)
                          .between(f.measurement);
    EXPECT_LT(error.translation().norm(), 0.05);
    EXPECT_LT(std::abs(error.theta()), 1.0 * kRadPerDeg);
  }

  const PlaceSearch unconfirmed = search_from_far_away({}, 0.6);  // the path between is wrong
  EXPECT_TRUE(unconfirmed.closures.empty());
  EXPECT_GE(unconfirmed.stats.rejected.at(LoopRejection::unconfirmed), 1u);

  // The keyframe 3 m back saw nothing of the place: the one before it decides (with the
  // latest alone deciding, the closure was unconfirmed), and it still refuses a wrong path.
  const PlaceSearch past_blind = search_from_far_away({}, 0.0, 0.25, true);
  EXPECT_FALSE(past_blind.closures.empty());
  EXPECT_TRUE(search_from_far_away({}, 0.6, 0.25, true).closures.empty());

  // People around the keyframe it came from hide part of the place from it: matched where the
  // path puts it, as a near candidate is, with a near closure's score it confirms; held to a
  // place's score it sees nothing of the place and nothing before it decides.
  LoopSettings as_a_place;
  as_a_place.min_score = as_a_place.place_min_score;
  EXPECT_FALSE(search_from_far_away(as_a_place, 0.0).closures.empty()) << "nobody in the way";
  const PlaceSearch crowded = search_from_far_away({}, 0.0, 0.25, false, 6);
  EXPECT_FALSE(crowded.closures.empty());
  EXPECT_EQ(crowded.stats.rejected.count(LoopRejection::unconfirmed), 0u);
  EXPECT_TRUE(search_from_far_away(as_a_place, 0.0, 0.25, false, 6).closures.empty());
  EXPECT_TRUE(search_from_far_away({}, 0.6, 0.25, false, 6).closures.empty())
      << "and the path between still has to be right";

  // Turned 146° after 33 m along the graph: faster than drift (2°/m), a look-alike.
  const PlaceSearch spun = search_from_far_away({}, 0.0, -2.55);
  EXPECT_TRUE(spun.closures.empty());
  EXPECT_GE(spun.stats.rejected.at(LoopRejection::implausible), 1u);
  LoopSettings lenient;
  lenient.place_max_turn_per_m = 10.0;
  EXPECT_FALSE(search_from_far_away(lenient, 0.0, -2.55).closures.empty())
      << "the same closure, allowed to turn that far";

  // Moved 10.4 m after about 33 m along the graph, turned 14°: within the turn's lever over
  // that distance (8 m) and a tenth of it; with no share for drift without turning, a
  // look-alike.
  LoopSettings turned_only;
  turned_only.place_max_shift_share = 0.0;
  const PlaceSearch moved = search_from_far_away(turned_only, 0.0);
  EXPECT_TRUE(moved.closures.empty());
  EXPECT_GE(moved.stats.rejected.at(LoopRejection::implausible), 1u);

  LoopSettings never;
  never.place_search_every = 0.0;
  const PlaceSearch radius_alone = search_from_far_away(never, 0.0);
  EXPECT_TRUE(radius_alone.closures.empty());
  EXPECT_EQ(radius_alone.stats.place_searches, 0u);
}

// A lap of the rectangle whose front end guessed one step 15° wrong (a wide search with one
// registration), every other keyframe registered against the three before it; one closure
// back at the start. A weak link takes the whole turn there and the poses either side stay
// true; links alike spread it round the lap.
double lap_error_after_one_closure(double weak_link_scale) {
  const std::vector<SE2> truth = two_laps();
  const std::size_t wrong = kLap / 2, last = kLap;
  PoseGraph g;
  SE2 estimate = truth[0];
  for (std::size_t i = 0; i <= last; ++i) {
    if (i > 0)
      estimate = estimate * (i == wrong ? drifted_step(truth, i, 15.0 * kRadPerDeg)
                                        : truth[i - 1].between(truth[i]));
    g.add_pose(static_cast<double>(i), estimate, true);
    for (std::size_t back = 1; back <= (i == wrong ? 1u : 3u) && back <= i; ++back) {
      Factor skip;
      skip.from = i - back, skip.to = i;
      skip.measurement = g.pose(i - back).between(estimate);
      g.add_factor(skip);
    }
  }
  g.add_factor(loop(0, last, truth[0].between(truth[last]), RobustKernel::dcs, 3.0));
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i <= last; ++i) kept.push_back(i);
  GlobalSettings settings;
  settings.weak_link_scale = weak_link_scale;
  GlobalOptimizer(settings, {}).optimize_kept(g, kept, 0);
  return max_error(g, std::vector<SE2>(truth.begin(), truth.begin() + last + 1));
}

TEST(GlobalOptimizer, AClosureBendsTheLapAtItsWeakLink) {
  const double weak = lap_error_after_one_closure(GlobalSettings{}.weak_link_scale);
  const double alike = lap_error_after_one_closure(1.0);
  EXPECT_LT(weak, 0.02) << alike;
  EXPECT_GT(alike, 0.2) << "links alike spread the turn round the lap";
  EXPECT_GT(alike, 10.0 * weak);
}

}  // namespace
}  // namespace a1slam
