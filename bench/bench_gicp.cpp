// bench_gicp — time and accuracy of 2D registration on pairs of simulated scans.
//
// Cases are named METHOD/BEAMS/threads:N (METHOD: a1slam, a1slam_prepare, a1slam_align, icp,
// pcl) so that results compare by script; counters err_mm and err_deg hold the mean error
// against the true motion over the pairs. Run with --benchmark_format=json.
#include <benchmark/benchmark.h>

#include <Eigen/SVD>
#include <nanoflann.hpp>
#include <numbers>
#include <random>

#include "a1slam/gicp.hpp"
#include "a1slam/sim/world.hpp"
#include "scan_factory.hpp"

#ifdef A1SLAM_BENCH_PCL
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#endif

namespace {

using namespace a1slam;

struct Pair {
  Scan target, source;
  SE2 truth;  // T_target_source
  SE2 guess;  // a perturbed start, as a motion prediction would give
};

// Pairs of scans 0.1–0.3 m and a few degrees apart in the A1 room, with 1 cm range noise.
const std::vector<Pair>& pairs(int beams) {
  static std::map<int, std::vector<Pair>> cache;
  auto& out = cache[beams];
  if (!out.empty()) return out;
  const sim::World room = sim::mocap_room();
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> pos(-1.0, 1.0), step(-0.15, 0.15), turn(-0.08, 0.08),
      off(-0.03, 0.03);
  for (int i = 0; i < 16; ++i) {
    const SE2 a(pos(rng), pos(rng), 3.0 * turn(rng) * 10);
    const SE2 b = a * SE2(0.1 + std::abs(step(rng)), step(rng), turn(rng));
    const SE2 truth = a.between(b);
    out.push_back({test::static_scan(room, a, beams, 0.01, 12.0, 2 * i + 1),
                   test::static_scan(room, b, beams, 0.01, 12.0, 2 * i + 2), truth,
                   truth * SE2(off(rng), off(rng), off(rng))});
  }
  return out;
}

void report_error(benchmark::State& state, double err_m, double err_rad, std::size_t n) {
  state.counters["err_mm"] = 1000.0 * err_m / static_cast<double>(n);
  state.counters["err_deg"] = err_rad * 180.0 / std::numbers::pi / static_cast<double>(n);
}

void accumulate_error(const SE2& estimate, const SE2& truth, double* err_m, double* err_rad) {
  const SE2 e = truth.between(estimate);
  *err_m += e.translation().norm();
  *err_rad += std::abs(e.theta());
}

// Raw scans in, pose out: both scans prepared inside the timing, as PCL does in align().
void BM_a1slam(benchmark::State& state) {
  const auto& ps = pairs(static_cast<int>(state.range(0)));
  const Parallel parallel(static_cast<int>(state.range(1)));
  double err_m = 0, err_rad = 0;
  std::size_t n = 0, k = 0;
  for (auto _ : state) {
    const Pair& p = ps[k++ % ps.size()];
    const PreparedScan target = preprocess(p.target, PreprocessSettings{});
    const PreparedScan source = preprocess(p.source, PreprocessSettings{});
    const auto r = register_scans(target, source, p.guess, GicpSettings{}, &parallel);
    benchmark::DoNotOptimize(r);
    if (n < ps.size()) accumulate_error(r.T_target_source, p.truth, &err_m, &err_rad), ++n;
  }
  report_error(state, err_m, err_rad, n);
}

void BM_a1slam_prepare(benchmark::State& state) {
  const auto& ps = pairs(static_cast<int>(state.range(0)));
  std::size_t k = 0;
  for (auto _ : state) {
    PreparedScan prepared = preprocess(ps[k++ % ps.size()].source, PreprocessSettings{});
    benchmark::DoNotOptimize(prepared);
  }
}

// As a1slam_prepare, deskewed for a walk with a turn (0.8 m/s, 1 rad/s): the pipeline's case.
void BM_a1slam_prepare_deskew(benchmark::State& state) {
  const auto& ps = pairs(static_cast<int>(state.range(0)));
  const SweepMotion walking{Eigen::Vector3d(0.8, 0.0, 1.0), {}};
  std::size_t k = 0;
  for (auto _ : state) {
    PreparedScan prepared = preprocess(ps[k++ % ps.size()].source, PreprocessSettings{}, walking);
    benchmark::DoNotOptimize(prepared);
  }
}

// Registration alone, both scans prepared beforehand (the sliding window's case).
void BM_a1slam_align(benchmark::State& state) {
  const auto& ps = pairs(static_cast<int>(state.range(0)));
  std::vector<std::pair<PreparedScan, PreparedScan>> prepared;
  for (const auto& p : ps)
    prepared.emplace_back(preprocess(p.target, {}), preprocess(p.source, {}));
  const Parallel parallel(static_cast<int>(state.range(1)));
  double err_m = 0, err_rad = 0, iterations = 0;
  std::size_t n = 0, k = 0;
  for (auto _ : state) {
    const std::size_t i = k++ % ps.size();
    const RegistrationResult r = register_scans(prepared[i].first, prepared[i].second, ps[i].guess,
                                                GicpSettings{}, &parallel);
    benchmark::DoNotOptimize(r);
    if (n < ps.size()) {
      accumulate_error(r.T_target_source, ps[i].truth, &err_m, &err_rad);
      iterations += r.iterations;
      ++n;
    }
  }
  report_error(state, err_m, err_rad, n);
  state.counters["iterations"] = iterations / static_cast<double>(n);
}

// Plain point-to-point ICP (Besl & McKay) with a KD-tree, the baseline every user knows.
struct Cloud {
  std::vector<Eigen::Vector2d> pts;
  std::size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return pts[i][static_cast<int>(d)]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud,
                                                 2, std::size_t>;

SE2 point_to_point_icp(const Cloud& target, const Tree& tree, const Cloud& source, SE2 pose) {
  for (int it = 0; it < 50; ++it) {
    Eigen::Vector2d ms = Eigen::Vector2d::Zero(), mt = Eigen::Vector2d::Zero();
    std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> matches;
    for (const auto& p : source.pts) {
      const Eigen::Vector2d q = pose * p;
      std::size_t idx = 0;
      double d2 = 0;
      nanoflann::KNNResultSet<double, std::size_t> res(1);
      res.init(&idx, &d2);
      tree.findNeighbors(res, q.data(), nanoflann::SearchParams());
      if (d2 > 0.04) continue;
      matches.emplace_back(q, target.pts[idx]);
      ms += q;
      mt += target.pts[idx];
    }
    if (matches.size() < 3) break;
    ms /= static_cast<double>(matches.size());
    mt /= static_cast<double>(matches.size());
    Eigen::Matrix2d h = Eigen::Matrix2d::Zero();
    for (const auto& [s, t] : matches) h += (s - ms) * (t - mt).transpose();
    const double angle = std::atan2(h(0, 1) - h(1, 0), h(0, 0) + h(1, 1));
    const SE2 rot(0, 0, angle);
    const Eigen::Vector2d t = mt - rot * ms;
    const SE2 step(t.x(), t.y(), angle);
    pose = step * pose;
    if (t.norm() < 1e-5 && std::abs(angle) < 1e-5) break;
  }
  return pose;
}

Cloud to_cloud(const Scan& scan) {
  Cloud c;
  const ScanPoints p = scan.to_points();
  for (std::size_t i = 0; i < p.points.size(); ++i) {
    if (p.valid[i]) c.pts.push_back(p.points[i]);
  }
  return c;
}

void BM_icp(benchmark::State& state) {
  const auto& ps = pairs(static_cast<int>(state.range(0)));
  double err_m = 0, err_rad = 0;
  std::size_t n = 0, k = 0;
  for (auto _ : state) {
    const Pair& p = ps[k++ % ps.size()];
    const Cloud target = to_cloud(p.target), source = to_cloud(p.source);
    Tree tree(2, target, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    tree.buildIndex();
    const SE2 r = point_to_point_icp(target, tree, source, p.guess);
    benchmark::DoNotOptimize(r);
    if (n < ps.size()) accumulate_error(r, p.truth, &err_m, &err_rad), ++n;
  }
  report_error(state, err_m, err_rad, n);
}

#ifdef A1SLAM_BENCH_PCL
pcl::PointCloud<pcl::PointXYZ>::Ptr to_pcl(const Scan& scan) {
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& p : to_cloud(scan).pts)
    cloud->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.0f));
  return cloud;
}

void BM_pcl(benchmark::State& state) {
  const auto& ps = pairs(static_cast<int>(state.range(0)));
  std::vector<std::pair<pcl::PointCloud<pcl::PointXYZ>::Ptr, pcl::PointCloud<pcl::PointXYZ>::Ptr>>
      clouds;
  for (const auto& p : ps) clouds.emplace_back(to_pcl(p.target), to_pcl(p.source));
  double err_m = 0, err_rad = 0;
  std::size_t n = 0, k = 0, reported_converged_wrong = 0;
  for (auto _ : state) {
    const std::size_t i = k++ % ps.size();
    pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
    gicp.setMaxCorrespondenceDistance(0.2);
    gicp.setInputTarget(clouds[i].first);
    gicp.setInputSource(clouds[i].second);
    pcl::PointCloud<pcl::PointXYZ> aligned;
    Eigen::Matrix4f guess = Eigen::Matrix4f::Identity();
    guess.topLeftCorner<3, 3>() =
        Eigen::AngleAxisf(static_cast<float>(ps[i].guess.theta()), Eigen::Vector3f::UnitZ())
            .toRotationMatrix();
    guess(0, 3) = static_cast<float>(ps[i].guess.x());
    guess(1, 3) = static_cast<float>(ps[i].guess.y());
    gicp.align(aligned, guess);
    const Eigen::Matrix4f m = gicp.getFinalTransformation();
    const SE2 r(m(0, 3), m(1, 3), std::atan2(m(1, 0), m(0, 0)));
    if (n < ps.size()) {
      accumulate_error(r, ps[i].truth, &err_m, &err_rad);
      if (gicp.hasConverged() && ps[i].truth.between(r).translation().norm() > 0.01)
        ++reported_converged_wrong;
      ++n;
    }
  }
  report_error(state, err_m, err_rad, n);
  state.counters["converged_but_off_1cm"] = static_cast<double>(reported_converged_wrong);
}
#endif

void beam_args(benchmark::internal::Benchmark* b, bool threads) {
  b->ArgNames({"", "threads"});
  for (int beams : {360, 720, 1440}) {
    b->Args({beams, 1});
    if (threads) b->Args({beams, 2});
  }
  b->Unit(benchmark::kMicrosecond);
}

}  // namespace

BENCHMARK(BM_a1slam)->Name("a1slam")->Apply([](auto* b) { beam_args(b, true); });
BENCHMARK(BM_a1slam_prepare)->Name("a1slam_prepare")->Apply([](auto* b) { beam_args(b, false); });
BENCHMARK(BM_a1slam_prepare_deskew)->Name("a1slam_prepare_deskew")->Apply([](auto* b) {
  beam_args(b, false);
});
BENCHMARK(BM_a1slam_align)->Name("a1slam_align")->Apply([](auto* b) { beam_args(b, true); });
BENCHMARK(BM_icp)->Name("icp")->Apply([](auto* b) { beam_args(b, false); });
#ifdef A1SLAM_BENCH_PCL
BENCHMARK(BM_pcl)->Name("pcl")->Apply([](auto* b) { beam_args(b, false); });
#endif

BENCHMARK_MAIN();
