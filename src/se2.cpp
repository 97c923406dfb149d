#include "a1slam/se2.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace a1slam {

double normalize_angle(double angle) {
  if (angle > -std::numbers::pi && angle <= std::numbers::pi) return angle;
  double wrapped = std::remainder(angle, 2.0 * std::numbers::pi);  // in [-π, π]
  if (wrapped <= -std::numbers::pi) wrapped += 2.0 * std::numbers::pi;
  return wrapped;
}

Quaternion quaternion_from_yaw(double yaw) {
  return {0.0, 0.0, std::sin(0.5 * yaw), std::cos(0.5 * yaw)};
}

double yaw_from_quaternion(const Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

SE2::SE2(double x, double y, double theta)
    : x_(x),
      y_(y),
      theta_(normalize_angle(theta)),
      cos_(std::cos(theta_)),
      sin_(std::sin(theta_)) {}

Eigen::Matrix2d SE2::rotation() const {
  Eigen::Matrix2d r;
  r << cos_, -sin_, sin_, cos_;
  return r;
}

SE2::Matrix3 SE2::matrix() const {
  Matrix3 m = Matrix3::Identity();
  m.topLeftCorner<2, 2>() = rotation();
  m.topRightCorner<2, 1>() = translation();
  return m;
}

SE2 SE2::exactly(double x, double y, double theta, double cos_theta, double sin_theta) {
  const double norm = cos_theta * cos_theta + sin_theta * sin_theta;
  if (!std::isfinite(x) || !std::isfinite(y) ||
      !(theta > -std::numbers::pi && theta <= std::numbers::pi) || !(std::abs(norm - 1.0) <= 1e-9))
    throw std::invalid_argument("SE2::exactly: not a pose");
  return {x, y, theta, cos_theta, sin_theta};
}

SE2 SE2::operator*(const SE2& other) const {
  const double c = cos_, s = sin_;
  return {x_ + c * other.x_ - s * other.y_, y_ + s * other.x_ + c * other.y_,
          normalize_angle(theta_ + other.theta_), c * other.cos_ - s * other.sin_,
          s * other.cos_ + c * other.sin_};
}

SE2 SE2::inverse() const {
  const double c = cos_, s = sin_;
  // −θ is outside (−π, π] only for θ = π, whose inverse is π again.
  const double theta = theta_ < std::numbers::pi ? -theta_ : theta_;
  return {-c * x_ - s * y_, s * x_ - c * y_, theta, c, theta_ < std::numbers::pi ? -s : s};
}

Eigen::Vector2d SE2::operator*(const Eigen::Vector2d& point) const {
  return {x_ + cos_ * point.x() - sin_ * point.y(), y_ + sin_ * point.x() + cos_ * point.y()};
}

namespace {
// Coefficients of the SE(2) left Jacobian V(ω) = [[a, -b], [b, a]] with a = sin ω / ω and
// b = (1 - cos ω) / ω, from ω's cosine and sine; by Taylor series near ω = 0 where the closed
// forms lose precision.
void v_coefficients(double omega, double cos_omega, double sin_omega, double* a, double* b) {
  if (std::abs(omega) < 1e-6) {
    *a = 1.0 - omega * omega / 6.0;
    *b = omega / 2.0;
  } else {
    *a = sin_omega / omega;
    *b = (1.0 - cos_omega) / omega;
  }
}
}  // namespace

SE2 SE2::exp(const Vector3& twist) {
  const double omega = twist.z(), c = std::cos(omega), s = std::sin(omega);
  double a = 0.0, b = 0.0;
  v_coefficients(omega, c, s, &a, &b);
  const double x = a * twist.x() - b * twist.y(), y = b * twist.x() + a * twist.y();
  if (omega > -std::numbers::pi && omega <= std::numbers::pi) return {x, y, omega, c, s};
  return {x, y, omega};
}

SE2::Vector3 SE2::log() const {
  double a = 0.0, b = 0.0;
  v_coefficients(theta_, cos_, sin_, &a, &b);
  // V⁻¹ = 1/(a² + b²) [[a, b], [-b, a]].
  const double det = a * a + b * b;
  return {(a * x_ + b * y_) / det, (-b * x_ + a * y_) / det, theta_};
}

SE2::Matrix3 SE2::adjoint() const {
  Matrix3 adj = Matrix3::Identity();
  adj.topLeftCorner<2, 2>() = rotation();
  adj(0, 2) = y_;
  adj(1, 2) = -x_;
  return adj;
}

void SE2::compose_jacobians(const SE2& a, const SE2& b, Matrix3* d_a, Matrix3* d_b) {
  const double c = a.cos_, s = a.sin_;
  if (d_a != nullptr) {
    *d_a = Matrix3::Identity();
    (*d_a)(0, 2) = -s * b.x_ - c * b.y_;
    (*d_a)(1, 2) = c * b.x_ - s * b.y_;
  }
  if (d_b != nullptr) {
    *d_b = Matrix3::Identity();
    d_b->topLeftCorner<2, 2>() = a.rotation();
  }
}

void SE2::between_jacobians(const SE2& a, const SE2& b, Matrix3* d_a, Matrix3* d_b) {
  // a⁻¹ ∘ b = (Rᵀ (t_b - t_a), θ_b - θ_a).
  const Eigen::Matrix2d rt = a.rotation().transpose();
  const Eigen::Vector2d delta = b.translation() - a.translation();
  if (d_a != nullptr) {
    *d_a = -Matrix3::Identity();
    d_a->topLeftCorner<2, 2>() = -rt;
    // d(Rᵀ)/dθ · delta = [[-s, c], [-c, -s]] delta.
    const double c = a.cos_, s = a.sin_;
    (*d_a)(0, 2) = -s * delta.x() + c * delta.y();
    (*d_a)(1, 2) = -c * delta.x() - s * delta.y();
  }
  if (d_b != nullptr) {
    *d_b = Matrix3::Identity();
    d_b->topLeftCorner<2, 2>() = rt;
  }
}

SE2 SE2::interpolate(const SE2& a, const SE2& b, double s) {
  return a * SE2::exp(s * a.between(b).log());
}

bool SE2::is_finite() const {
  return std::isfinite(x_) && std::isfinite(y_) && std::isfinite(theta_);
}

std::size_t count_within(const std::vector<SE2>& poses, const SE2& centre, double distance,
                         double angle) {
  const auto near = [&](const SE2& pose) { return centre.between(pose).within(distance, angle); };
  return static_cast<std::size_t>(std::count_if(poses.begin(), poses.end(), near));
}

std::size_t most_within(const std::vector<SE2>& poses, double distance, double angle) {
  std::size_t most = 0;
  for (const SE2& centre : poses)
    most = std::max(most, count_within(poses, centre, distance, angle));
  return most;
}

}  // namespace a1slam
