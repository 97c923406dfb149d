// se2.hpp — rigid motions of the plane: (x, y, θ) poses, composition, exp/log and Jacobians.
//
// A pose T_a_b maps points from frame b into frame a: p_a = R(θ) p_b + t. Angles are always
// kept in (-π, π]. Jacobians are with respect to the additive parameterisation (x, y, θ) that
// the solvers update, in that order. A pose keeps cos θ and sin θ alongside θ: composing
// poses then needs no trigonometry (angle-addition formulas), only building one from θ does.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <vector>

namespace a1slam {

/// Radians in one degree: settings are in degrees, the core computes in radians. (A literal:
/// the ROS units that include this header are C++17, without std::numbers.)
inline constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;

/// Wraps an angle (rad) into (-π, π].
double normalize_angle(double angle);

/// A unit quaternion (x, y, z, w), as TUM files and ROS messages store rotations.
struct Quaternion {
  double x = 0.0, y = 0.0, z = 0.0, w = 1.0;
};
/// The rotation about z by `yaw` (rad).
Quaternion quaternion_from_yaw(double yaw);
/// The yaw (rotation about z, rad) of a quaternion; roll and pitch are dropped.
double yaw_from_quaternion(const Quaternion& q);

class SE2 {
 public:
  using Vector3 = Eigen::Vector3d;
  using Matrix3 = Eigen::Matrix3d;

  SE2() = default;
  SE2(double x, double y, double theta);
  /// From (x, y, θ).
  explicit SE2(const Vector3& xytheta) : SE2(xytheta.x(), xytheta.y(), xytheta.z()) {}

  double x() const { return x_; }
  double y() const { return y_; }
  double theta() const { return theta_; }
  /// The cos θ and sin θ the pose composes with (see above): a file that must give the pose
  /// back bit for bit keeps them too.
  double cos_theta() const { return cos_; }
  double sin_theta() const { return sin_; }
  /// A pose exactly as kept by cos_theta() and sin_theta(); std::invalid_argument unless θ is
  /// in (-π, π] and (cos, sin) is within 1e-9 of unit length.
  static SE2 exactly(double x, double y, double theta, double cos_theta, double sin_theta);
  Eigen::Vector2d translation() const { return {x_, y_}; }
  Eigen::Matrix2d rotation() const;
  /// (x, y, θ).
  Vector3 vector() const { return {x_, y_, theta_}; }
  /// Homogeneous 3×3 matrix.
  Matrix3 matrix() const;

  /// this ∘ other: T_a_c = T_a_b * T_b_c.
  SE2 operator*(const SE2& other) const;
  SE2 inverse() const;
  /// this⁻¹ ∘ other: the pose of `other` seen from this pose.
  SE2 between(const SE2& other) const { return inverse() * other; }
  /// Maps a point from this pose's child frame into its parent frame.
  Eigen::Vector2d operator*(const Eigen::Vector2d& point) const;

  /// Group exponential of the twist (v_x, v_y, ω): the pose reached after one unit of time at
  /// that constant body-frame velocity.
  static SE2 exp(const Vector3& twist);
  /// Inverse of exp: the constant body-frame twist that reaches this pose in unit time.
  Vector3 log() const;
  /// Adjoint: maps a body-frame twist of the child to the parent frame.
  Matrix3 adjoint() const;

  /// Jacobians of a ∘ b with respect to (x, y, θ) of a and of b.
  static void compose_jacobians(const SE2& a, const SE2& b, Matrix3* d_a, Matrix3* d_b);
  /// Jacobians of a⁻¹ ∘ b with respect to (x, y, θ) of a and of b.
  static void between_jacobians(const SE2& a, const SE2& b, Matrix3* d_a, Matrix3* d_b);

  /// Interpolates along the geodesic: s = 0 gives a, s = 1 gives b.
  static SE2 interpolate(const SE2& a, const SE2& b, double s);

  bool is_finite() const;
  /// Whether this offset moves at most `distance` (m) and turns at most `angle` (rad).
  bool within(double distance, double angle) const {
    return translation().norm() <= distance && std::abs(theta_) <= angle;
  }

 private:
  /// `cos_theta`, `sin_theta` must be those of `theta` (already normalised).
  SE2(double x, double y, double theta, double cos_theta, double sin_theta)
      : x_(x), y_(y), theta_(theta), cos_(cos_theta), sin_(sin_theta) {}

  double x_ = 0.0;
  double y_ = 0.0;
  double theta_ = 0.0;
  double cos_ = 1.0;
  double sin_ = 0.0;
};

/// How many of `poses` are within `distance` (m) and `angle` (rad) of `centre`.
std::size_t count_within(const std::vector<SE2>& poses, const SE2& centre, double distance,
                         double angle);
/// The most of `poses` within `distance` (m) and `angle` (rad) of one of them, itself counted:
/// how many agree on one pose (0 when there are none).
std::size_t most_within(const std::vector<SE2>& poses, double distance, double angle);

}  // namespace a1slam
