#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "a1slam/se2.hpp"

namespace a1slam {
namespace {

constexpr double kPi = std::numbers::pi;

SE2 random_pose(std::mt19937& rng) {
  std::uniform_real_distribution<double> pos(-5.0, 5.0), ang(-kPi, kPi);
  return {pos(rng), pos(rng), ang(rng)};
}

void expect_near(const SE2& a, const SE2& b, double tol = 1e-9) {
  EXPECT_NEAR(a.x(), b.x(), tol);
  EXPECT_NEAR(a.y(), b.y(), tol);
  EXPECT_NEAR(normalize_angle(a.theta() - b.theta()), 0.0, tol);
}

// Numeric Jacobian of f at v, with the angle difference of the output wrapped.
template <class F>
Eigen::Matrix3d numeric_jacobian(F f, const Eigen::Vector3d& v) {
  Eigen::Matrix3d j;
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d plus = v, minus = v;
    plus[k] += h;
    minus[k] -= h;
    Eigen::Vector3d d = f(plus) - f(minus);
    d.z() = normalize_angle(d.z());
    j.col(k) = d / (2 * h);
  }
  return j;
}

TEST(NormalizeAngle, WrapsIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(normalize_angle(kPi), kPi);
  EXPECT_NEAR(normalize_angle(-kPi), kPi, 1e-15);
  EXPECT_NEAR(normalize_angle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(normalize_angle(2 * kPi + 0.5), 0.5, 1e-12);
  EXPECT_NEAR(normalize_angle(-2 * kPi - 0.5), -0.5, 1e-12);
  EXPECT_NEAR(normalize_angle(1e6), std::remainder(1e6, 2 * kPi), 1e-6);
}

TEST(SE2, ComposeInverseIdentity) {
  std::mt19937 rng(1);
  for (int i = 0; i < 100; ++i) {
    const SE2 a = random_pose(rng), b = random_pose(rng);
    expect_near(a * a.inverse(), SE2());
    expect_near(a.inverse() * a, SE2());
    expect_near(a.between(b), a.inverse() * b);
    expect_near(a * a.between(b), b);
    const Eigen::Vector2d p(1.5, -0.3);
    EXPECT_TRUE(((a * b) * p).isApprox(a * (b * p), 1e-12));
    EXPECT_TRUE((a.matrix() * b.matrix()).isApprox((a * b).matrix(), 1e-12));
  }
}

TEST(SE2, KnownComposition) {
  const SE2 a(1.0, 2.0, kPi / 2);
  const SE2 b(1.0, 0.0, kPi / 2);
  expect_near(a * b, SE2(1.0, 3.0, kPi));
  const Eigen::Vector2d p = a * Eigen::Vector2d(1.0, 0.0);
  EXPECT_NEAR(p.x(), 1.0, 1e-12);
  EXPECT_NEAR(p.y(), 3.0, 1e-12);
}

TEST(SE2, ExpLogRoundTrip) {
  std::mt19937 rng(2);
  for (int i = 0; i < 100; ++i) {
    const SE2 a = random_pose(rng);
    expect_near(SE2::exp(a.log()), a);
  }
  // Near zero rotation the series branch must agree with the closed form.
  const Eigen::Vector3d twist(0.3, -0.2, 1e-8);
  const SE2 small = SE2::exp(twist);
  EXPECT_NEAR(small.x(), 0.3, 1e-8);
  EXPECT_NEAR(small.y(), -0.2, 1e-8);
  // A quarter turn at unit speed travels along an arc of radius 2/π.
  const SE2 arc = SE2::exp(Eigen::Vector3d(1.0, 0.0, kPi / 2));
  EXPECT_NEAR(arc.x(), 2.0 / kPi, 1e-12);
  EXPECT_NEAR(arc.y(), 2.0 / kPi, 1e-12);
}

TEST(SE2, AdjointMapsTwists) {
  std::mt19937 rng(3);
  const SE2 a = random_pose(rng);
  const Eigen::Vector3d xi(0.1, -0.05, 0.02);
  // a · exp(ξ) · a⁻¹ = exp(Ad_a ξ)
  expect_near(a * SE2::exp(xi) * a.inverse(), SE2::exp(a.adjoint() * xi), 1e-12);
}

TEST(SE2, ComposeJacobiansMatchNumeric) {
  std::mt19937 rng(4);
  for (int i = 0; i < 20; ++i) {
    const SE2 a = random_pose(rng), b = random_pose(rng);
    Eigen::Matrix3d d_a, d_b;
    SE2::compose_jacobians(a, b, &d_a, &d_b);
    const auto num_a = numeric_jacobian(
        [&](const Eigen::Vector3d& v) { return (SE2(v) * b).vector(); }, a.vector());
    const auto num_b = numeric_jacobian(
        [&](const Eigen::Vector3d& v) { return (a * SE2(v)).vector(); }, b.vector());
    EXPECT_TRUE(d_a.isApprox(num_a, 1e-6)) << d_a << "\n" << num_a;
    EXPECT_TRUE(d_b.isApprox(num_b, 1e-6)) << d_b << "\n" << num_b;
  }
}

TEST(SE2, BetweenJacobiansMatchNumeric) {
  std::mt19937 rng(5);
  for (int i = 0; i < 20; ++i) {
    const SE2 a = random_pose(rng), b = random_pose(rng);
    Eigen::Matrix3d d_a, d_b;
    SE2::between_jacobians(a, b, &d_a, &d_b);
    const auto num_a = numeric_jacobian(
        [&](const Eigen::Vector3d& v) { return SE2(v).between(b).vector(); }, a.vector());
    const auto num_b = numeric_jacobian(
        [&](const Eigen::Vector3d& v) { return a.between(SE2(v)).vector(); }, b.vector());
    EXPECT_TRUE(d_a.isApprox(num_a, 1e-6)) << d_a << "\n" << num_a;
    EXPECT_TRUE(d_b.isApprox(num_b, 1e-6)) << d_b << "\n" << num_b;
  }
}

TEST(SE2, InterpolateWrapsTheShortWay) {
  const SE2 a(0, 0, kPi - 0.1), b(2, 0, -kPi + 0.1);
  const SE2 mid = SE2::interpolate(a, b, 0.5);
  EXPECT_NEAR(std::abs(mid.theta()), kPi, 1e-9);
  expect_near(SE2::interpolate(a, b, 0.0), a);
  expect_near(SE2::interpolate(a, b, 1.0), b);
}

TEST(SE2, MostWithinCountsTheLargestAgreeingGroup) {
  EXPECT_EQ(most_within({}, 0.1, 0.05), 0u);
  // Three within 0.1 m and 3° of the first, four scattered over metres and tens of degrees.
  const double deg = kRadPerDeg;
  const std::vector<SE2> poses = {SE2(1.0, 0.0, 25 * deg),    SE2(1.05, 0.02, 26 * deg),
                                  SE2(0.96, -0.03, 23 * deg), SE2(1.0, 0.5, -19 * deg),
                                  SE2(2.0, 0.0, -4 * deg),    SE2(0.3, 0.3, 17 * deg),
                                  SE2(1.0, 0.0, -14 * deg)};
  EXPECT_EQ(most_within(poses, 0.1, 3 * deg), 3u);
  EXPECT_EQ(most_within(poses, 0.1, 1.5 * deg), 2u) << "23° is 2° from 25°, 3° from 26°";
  EXPECT_EQ(most_within(poses, 0.01, 3 * deg), 1u) << "each agrees with itself";
  // Around a pose not among them: the three, or none when it is turned away.
  EXPECT_EQ(count_within(poses, SE2(1.0, 0.0, 24.5 * deg), 0.1, 3 * deg), 3u);
  EXPECT_EQ(count_within(poses, SE2(1.0, 0.0, 0.0), 0.1, 3 * deg), 0u);
  // Agreement is in the pose's frame: a turn about a far origin is not a small offset.
  EXPECT_EQ(most_within({SE2(10.0, 0.0, 0.0), SE2(10.0 * std::cos(deg), 10.0 * std::sin(deg), deg)},
                        0.1, 3 * deg),
            1u);
}

}  // namespace
}  // namespace a1slam
