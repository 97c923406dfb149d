#include <gtest/gtest.h>

#include "a1slam/sliding_window.hpp"

namespace a1slam {
namespace {

TEST(SlidingWindow, KeepsTheLastNKeyframesInOrder) {
  SlidingWindow window(WindowSettings{3, 0.0, 0.0});
  EXPECT_TRUE(window.empty());
  for (std::size_t i = 0; i < 5; ++i) window.add({i, nullptr});
  ASSERT_EQ(window.keyframes().size(), 3u);
  EXPECT_EQ(window.keyframes().front().pose, 2u);
  EXPECT_EQ(window.keyframes().back().pose, 4u);
}

TEST(SlidingWindow, EveryScanThatMovedIsAKeyframeWithoutThresholds) {
  SlidingWindow window(WindowSettings{});
  window.add({0, nullptr});
  EXPECT_TRUE(window.wants_keyframe(SE2(0.004, 0, 0), SE2()));
  EXPECT_TRUE(window.wants_keyframe(SE2(0, 0, 0.3 * kRadPerDeg), SE2()));
  // Standing still (within 3 mm and 0.2 degrees of the newest keyframe): no keyframe.
  EXPECT_FALSE(window.wants_keyframe(SE2(0.002, 0.002, 0.1 * kRadPerDeg), SE2()));
  EXPECT_TRUE(window.standing_still(SE2(0.002, 0.002, 0.1 * kRadPerDeg), SE2()));
  WindowSettings off;
  off.still_distance = off.still_angle_deg = 0.0;
  SlidingWindow every(off);
  every.add({0, nullptr});
  EXPECT_TRUE(every.wants_keyframe(SE2(0.001, 0, 0), SE2()));
  EXPECT_FALSE(every.standing_still(SE2(), SE2()));
}

TEST(SlidingWindow, DistanceAndAngleThresholds) {
  SlidingWindow window(WindowSettings{12, 0.1, 0.2});
  EXPECT_TRUE(window.wants_keyframe(SE2(), SE2()));  // the first one always
  window.add({0, nullptr});
  const SE2 last(1.0, 1.0, 0.5);
  EXPECT_FALSE(window.wants_keyframe(last * SE2(0.05, 0.05, 0.1), last));
  EXPECT_TRUE(window.wants_keyframe(last * SE2(0.08, 0.08, 0.0), last));  // 0.113 m
  EXPECT_TRUE(window.wants_keyframe(last * SE2(0.0, 0.0, -0.25), last));
}

TEST(SlidingWindow, RejectsBadSettings) {
  EXPECT_THROW(SlidingWindow(WindowSettings{0, 0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(SlidingWindow(WindowSettings{5, -1.0, 0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace a1slam
