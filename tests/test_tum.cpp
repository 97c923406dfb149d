#include <gtest/gtest.h>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/tum.hpp"
#include "test_helpers.hpp"

namespace a1slam {
namespace {

TEST(Tum, WriteReadRoundTrip) {
  test::TempDir dir;
  Trajectory t;
  t.push_back(0.5, SE2(1.25, -2.5, 3.0));
  t.push_back(0.6, SE2(1.30, -2.4, -3.1));
  io::write_tum(dir / "t.tum", t);
  const Trajectory back = io::read_tum(dir / "t.tum");
  ASSERT_EQ(back.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(back[i].time, t[i].time, 1e-9);
    EXPECT_NEAR(back[i].pose.x(), t[i].pose.x(), 1e-9);
    EXPECT_NEAR(back[i].pose.y(), t[i].pose.y(), 1e-9);
    EXPECT_NEAR(normalize_angle(back[i].pose.theta() - t[i].pose.theta()), 0.0, 1e-9);
  }
}

TEST(Tum, ReadsEvoStyleQuaternionYaw) {
  // 90° about z: q = (0, 0, sin 45°, cos 45°).
  const auto t =
      io::parse_tum("# comment\n\n1.0 2 3 0 0 0 0.7071067811865476 0.7071067811865476\n", "x");
  ASSERT_EQ(t.size(), 1u);
  EXPECT_NEAR(t[0].pose.theta(), std::numbers::pi / 2, 1e-12);
}

TEST(Tum, ErrorsNameFileAndLine) {
  try {
    io::parse_tum("1 0 0 0 0 0 0 1\n2 0 0 0 0 zero 0 1\n", "bad.tum");
    FAIL() << "no error";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.tum:2:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(io::parse_tum("1 0 0 0 0 0 0\n", "short.tum"), io::InputError);
  EXPECT_THROW(io::parse_tum("2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n", "order.tum"), io::InputError);
  EXPECT_THROW(io::read_tum("/nonexistent/file.tum"), io::InputError);
}

}  // namespace
}  // namespace a1slam
