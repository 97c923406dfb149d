// The motion model's prediction: when the velocity it extrapolates counts as measured.
#include <gtest/gtest.h>

#include "a1slam/motion_model.hpp"

namespace a1slam {
namespace {

// Poses two seconds apart at these x positions, the last scan registered and measuring.
Prediction after_steps(const std::vector<double>& xs, bool measured, double next_time) {
  PoseGraph graph;
  for (std::size_t i = 0; i < xs.size(); ++i)
    graph.add_pose(2.0 * static_cast<double>(i), SE2(xs[i], 0.0, 0.0), true);
  MotionModel model(MotionSettings{}, PriorSettings{});
  model.set_last_scan(std::nullopt, true, measured);
  return model.predict(graph, next_time, std::nullopt);
}

TEST(MotionModel, TheVelocityIsMeasuredAfterTwoAgreeingSteps) {
  const Prediction steady = after_steps({0.0, 0.6, 1.2}, true, 6.0);
  EXPECT_TRUE(steady.measured);
  EXPECT_NEAR(steady.pose.x(), 1.8, 1e-9);
  // One step back (a wrong registration) sets no speed to walk on at.
  EXPECT_FALSE(after_steps({0.0, 0.6, 0.2}, true, 6.0).measured);
  EXPECT_FALSE(after_steps({0.0, 0.6, 1.6}, true, 6.0).measured);  // nor a leap
  EXPECT_TRUE(after_steps({0.0, 0.6, 1.3}, true, 6.0).measured);   // within a quarter
  // The last scan did not measure it (too few factors), or too few poses.
  EXPECT_FALSE(after_steps({0.0, 0.6, 1.2}, false, 6.0).measured);
  EXPECT_FALSE(after_steps({0.0, 0.6}, true, 4.0).measured);
  // After a gap the model predicts no motion: nothing measured.
  const Prediction gap = after_steps({0.0, 0.6, 1.2}, true, 60.0);
  EXPECT_FALSE(gap.measured);
  EXPECT_NEAR(gap.pose.x(), 1.2, 1e-9);
}

}  // namespace
}  // namespace a1slam
