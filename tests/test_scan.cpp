#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "a1slam/scan.hpp"

namespace a1slam {
namespace {

ScanMetadata quarter_metadata() {
  ScanMetadata m;
  m.angle_min = 0.0;
  m.angle_increment = std::numbers::pi / 2;
  m.range_min = 0.1;
  m.range_max = 10.0;
  m.time_increment = 0.025;
  return m;
}

TEST(Scan, UniformLayoutAndPoints) {
  const Scan scan = Scan::uniform(5.0, quarter_metadata(), {1.0, 2.0, 3.0, 4.0});
  ASSERT_EQ(scan.size(), 4u);
  EXPECT_NEAR(scan.angles[2], std::numbers::pi, 1e-12);
  EXPECT_NEAR(scan.relative_times[3], 0.075, 1e-12);
  EXPECT_NEAR(scan.sweep_duration(), 0.075, 1e-12);
  const ScanPoints pts = scan.to_points();
  EXPECT_EQ(pts.valid_count(), 4u);
  EXPECT_NEAR(pts.points[1].x(), 0.0, 1e-12);
  EXPECT_NEAR(pts.points[1].y(), 2.0, 1e-12);
  EXPECT_NEAR(pts.points[2].x(), -3.0, 1e-12);
}

TEST(Scan, OnlyUntimedFullTurnsNeedASweepTime) {
  ScanMetadata m = quarter_metadata();
  m.time_increment = 0.0;
  const Scan full = Scan::uniform(1.0, m, {1.0, 2.0, 3.0, 4.0});  // 4 × 90°
  EXPECT_NEAR(full.field_of_view(), 2 * std::numbers::pi, 1e-12);
  EXPECT_TRUE(full.needs_sweep_time());
  const Scan timed = full.with_sweep_time(0.1);
  EXPECT_FALSE(timed.needs_sweep_time());
  EXPECT_NEAR(timed.relative_times[2], 0.05, 1e-12);
  EXPECT_NEAR(timed.sweep_duration(), 0.075, 1e-12);
  m.angle_increment = std::numbers::pi / 180;  // 270° at 1° steps
  EXPECT_FALSE(Scan::uniform(1.0, m, std::vector<double>(271, 1.0)).needs_sweep_time());
  EXPECT_FALSE(Scan::uniform(1.0, quarter_metadata(), {1.0, 2.0, 3.0, 4.0}).needs_sweep_time());
}

TEST(Scan, InvalidBeamsAreMaskedNotErrors) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const Scan scan =
      Scan::uniform(0.0, quarter_metadata(), {nan, inf, -1.0, 0.0, 0.05, 10.0, 11.0, 2.0});
  const ScanPoints pts = scan.to_points();
  EXPECT_EQ(pts.valid_count(), 1u);
  EXPECT_EQ(pts.valid.back(), 1);
  for (std::size_t i = 0; i + 1 < scan.size(); ++i) EXPECT_FALSE(scan.beam_valid(i)) << i;
}

TEST(Scan, InconsistentArraysAreMisuse) {
  Scan scan = Scan::uniform(0.0, quarter_metadata(), {1.0, 2.0});
  scan.angles.pop_back();
  EXPECT_THROW(scan.to_points(), std::invalid_argument);
}

}  // namespace
}  // namespace a1slam
