#include <gtest/gtest.h>

#include "a1slam/global_optimizer.hpp"
#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/g2o.hpp"
#include "a1slam/solver.hpp"
#include "test_helpers.hpp"

namespace a1slam {
namespace {

TEST(G2o, WriteReadRoundTripKeepsPosesFactorsAndCost) {
  PoseGraph graph;
  graph.add_pose(0.0, SE2(0, 0, 0), true);
  graph.add_pose(0.1, SE2(1.0, 0.1, 0.5), true);
  graph.add_pose(0.2, SE2(1.5, 0.9, 1.2), true);
  graph.add_factor({FactorKind::prior, 0, 0, SE2(), information_from_sigmas(1e-6, 1e-6, 1e-6)});
  Eigen::Matrix3d info;
  info << 900, 50, 10, 50, 400, 20, 10, 20, 3000;
  graph.add_factor({FactorKind::skip, 0, 1, SE2(1.02, 0.08, 0.52), info});
  graph.add_factor({FactorKind::skip, 1, 2, SE2(0.9, 0.3, 0.68), info});
  graph.add_factor({FactorKind::loop, 0, 2, SE2(1.1, 1.4, 1.19), info, RobustKernel::dcs,
                    GlobalSettings{}.loop_kernel_width});
  test::TempDir dir;
  io::write_g2o(dir / "g.g2o", graph);
  const PoseGraph back = io::read_g2o(dir / "g.g2o");
  ASSERT_EQ(back.size(), 3u);
  ASSERT_EQ(back.factors().size(), 4u);
  EXPECT_NEAR(back.pose(2).theta(), 1.2, 1e-9);
  EXPECT_NE(io::format_g2o(graph).find("EDGE_SE2_LOOP 0 2 "), std::string::npos);
  EXPECT_EQ(back.factors()[3].kind, FactorKind::loop) << "a closure reads back as one";
  EXPECT_EQ(back.factors()[3].kernel, RobustKernel::dcs);
  EXPECT_EQ(back.factors()[1].kind, FactorKind::skip);
  // The information is converted to g2o's convention and back: the cost is unchanged.
  PoseGraph moved = graph, moved_back = back;
  moved.set_pose(1, SE2(1.1, 0.0, 0.45));
  moved_back.set_pose(1, SE2(1.1, 0.0, 0.45));
  EXPECT_NEAR(moved.cost(), moved_back.cost(), 1e-6 * moved.cost());
}

TEST(G2o, RejectsMalformedFilesWithLocation) {
  test::TempDir dir;
  io::write_file_atomic(dir / "bad.g2o", "VERTEX_SE2 0 0 0 0\nEDGE_SE2 0 5 1 0 0 1 0 0 1 0 1\n");
  EXPECT_THROW(io::read_g2o(dir / "bad.g2o"), io::InputError);
  io::write_file_atomic(dir / "bad2.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_XYZ 1 0 0 0\n");
  try {
    io::read_g2o(dir / "bad2.g2o");
    FAIL();
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad2.g2o:2:"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace a1slam
