#include "a1slam/io/g2o.hpp"

#include <fmt/format.h>

#include <map>

#include "a1slam/global_optimizer.hpp"
#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/text_fields.hpp"

namespace a1slam::io {

namespace {

// A loop closure: EDGE_SE2's fields under a tag of its own, so a reader can tell closures from
// the scan-to-scan factors (and weigh them robustly, as the run did).
constexpr const char* kLoopTag = "EDGE_SE2_LOOP";

// Our error puts the translation in frame i, g2o's in the measurement frame:
// e_ours ≈ B e_g2o with B = diag(R_ij, 1), so Ω_g2o = Bᵀ Ω B.
Eigen::Matrix3d frame_change(const SE2& measurement) {
  Eigen::Matrix3d b = Eigen::Matrix3d::Identity();
  b.topLeftCorner<2, 2>() = measurement.rotation();
  return b;
}

}  // namespace

std::string format_g2o(const PoseGraph& graph) {
  std::string out;
  auto it = std::back_inserter(out);
  for (std::size_t i = 0; i < graph.size(); ++i) {
    const SE2& p = graph.pose(i);
    fmt::format_to(it, "VERTEX_SE2 {} {:.9g} {:.9g} {:.9g}\n", i, p.x(), p.y(), p.theta());
  }
  for (const Factor& f : graph.factors()) {
    if (f.is_prior()) {
      fmt::format_to(it, "FIX {}\n", f.from);
      continue;
    }
    const Eigen::Matrix3d b = frame_change(f.measurement);
    const Eigen::Matrix3d info = b.transpose() * f.information * b;
    fmt::format_to(it, "{} {} {} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g}\n",
                   f.kind == FactorKind::loop ? kLoopTag : "EDGE_SE2", f.from, f.to,
                   f.measurement.x(), f.measurement.y(), f.measurement.theta(), info(0, 0),
                   info(0, 1), info(0, 2), info(1, 1), info(1, 2), info(2, 2));
  }
  return out;
}

void write_g2o(const std::filesystem::path& path, const PoseGraph& graph) {
  write_file_atomic(path, format_g2o(graph));
}

PoseGraph read_g2o(const std::filesystem::path& path) {
  PoseGraph graph;
  std::vector<Factor> edges;
  std::vector<std::size_t> fixed;
  for_each_data_line(read_file(path), path.string(), [&](FieldCursor& f) {
    const std::string tag(f.word());
    if (tag == "VERTEX_SE2") {
      const std::size_t id = f.count(100000000);
      if (id != graph.size())
        throw std::invalid_argument("vertex ids must be 0, 1, 2, ... in order");
      const double x = f.number(), y = f.number(), theta = f.number();
      graph.add_pose(static_cast<double>(id), SE2(x, y, theta), true);
    } else if (tag == "EDGE_SE2" || tag == kLoopTag) {
      Factor e;
      if (tag == kLoopTag) {
        e.kind = FactorKind::loop;
        e.kernel = RobustKernel::dcs;
        e.kernel_width = GlobalSettings{}.loop_kernel_width;
      }
      e.from = f.count(100000000);
      e.to = f.count(100000000);
      const double x = f.number(), y = f.number(), theta = f.number();
      e.measurement = SE2(x, y, theta);
      double v[6];
      for (double& x6 : v) x6 = f.number();
      Eigen::Matrix3d info;
      info << v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5];
      const Eigen::Matrix3d b = frame_change(e.measurement);
      e.information = b * info * b.transpose();
      edges.push_back(e);
    } else if (tag == "FIX") {
      fixed.push_back(f.count(100000000));
    } else {
      throw std::invalid_argument("unsupported line type '" + tag +
                                  "' (VERTEX_SE2, EDGE_SE2, EDGE_SE2_LOOP, FIX)");
    }
    if (!f.done()) throw std::invalid_argument("unexpected extra fields");
  });
  try {
    for (std::size_t id : fixed) {
      Factor prior;
      prior.kind = FactorKind::prior;
      prior.from = prior.to = id;
      if (id >= graph.size())
        throw std::invalid_argument("FIX of unknown vertex " + std::to_string(id));
      prior.measurement = graph.pose(id);
      prior.information = information_from_sigmas(1e-6, 1e-6, 1e-6);
      graph.add_factor(prior);
    }
    for (const auto& e : edges) graph.add_factor(e);
  } catch (const std::invalid_argument& e) {
    throw InputError(path.string() + ": " + e.what());
  }
  return graph;
}

}  // namespace a1slam::io
