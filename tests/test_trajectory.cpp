#include <gtest/gtest.h>

#include <numbers>

#include "a1slam/trajectory.hpp"

namespace a1slam {
namespace {

TEST(Trajectory, InterpolatesPositionAndWrappedAngle) {
  Trajectory t;
  t.push_back(1.0, SE2(0, 0, std::numbers::pi - 0.2));
  t.push_back(2.0, SE2(0, 0, -std::numbers::pi + 0.2));
  const auto mid = t.interpolate(1.5);
  ASSERT_TRUE(mid);
  EXPECT_NEAR(std::abs(mid->theta()), std::numbers::pi, 1e-9);
  EXPECT_FALSE(t.interpolate(0.5));
  EXPECT_FALSE(t.interpolate(2.5));
  ASSERT_TRUE(t.interpolate(2.0));
  EXPECT_NEAR(t.interpolate(2.0)->theta(), -std::numbers::pi + 0.2, 1e-12);
}

TEST(Trajectory, StraightLineInterpolationAndLength) {
  Trajectory t;
  t.push_back(0.0, SE2(0, 0, 0));
  t.push_back(4.0, SE2(4, 0, 0));
  t.push_back(6.0, SE2(4, 3, 0));
  EXPECT_NEAR(t.interpolate(1.0)->x(), 1.0, 1e-12);
  EXPECT_NEAR(t.path_length(), 7.0, 1e-12);
}

TEST(Trajectory, RejectsTimeGoingBackwards) {
  Trajectory t;
  t.push_back(1.0, SE2());
  EXPECT_THROW(t.push_back(1.0, SE2()), std::invalid_argument);
  EXPECT_THROW(t.push_back(0.5, SE2()), std::invalid_argument);
}

}  // namespace
}  // namespace a1slam
