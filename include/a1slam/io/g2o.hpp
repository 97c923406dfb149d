// io/g2o.hpp — pose graphs as g2o text files (VERTEX_SE2, EDGE_SE2, FIX), loadable by g2o's
// tools; loop closures are EDGE_SE2_LOOP lines (EDGE_SE2's fields). Information matrices are
// converted to g2o's error convention, which measures the translation error in the measurement's
// frame rather than in the first pose's.
#pragma once

#include <filesystem>
#include <string>

#include "a1slam/pose_graph.hpp"

namespace a1slam::io {

/// The g2o text of a graph: every pose, every relative factor; prior poses are FIXed.
std::string format_g2o(const PoseGraph& graph);
void write_g2o(const std::filesystem::path& path, const PoseGraph& graph);
/// Reads a g2o 2D graph (VERTEX_SE2, EDGE_SE2, EDGE_SE2_LOOP, FIX; other lines are
/// InputErrors; loop edges get DCS at its default width). Vertex ids
/// must be 0..n-1; FIXed vertices get a tight prior.
PoseGraph read_g2o(const std::filesystem::path& path);

}  // namespace a1slam::io
