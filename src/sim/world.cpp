#include "a1slam/sim/world.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace a1slam::sim {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

double ray_segment(const Eigen::Vector2d& o, const Eigen::Vector2d& d, const Segment& s) {
  const Eigen::Vector2d e = s.b - s.a;
  const double denom = cross(d, e);
  if (std::abs(denom) < 1e-15) return kInf;
  const Eigen::Vector2d w = s.a - o;
  const double t = cross(w, e) / denom;  // along the ray
  const double u = cross(w, d) / denom;  // along the segment
  return (t > 1e-9 && u >= 0.0 && u <= 1.0) ? t : kInf;
}

double ray_circle(const Eigen::Vector2d& o, const Eigen::Vector2d& d, const Circle& c) {
  const Eigen::Vector2d m = o - c.center;
  const double b = m.dot(d);
  const double q = m.squaredNorm() - c.radius * c.radius;
  const double disc = b * b - q;
  if (disc < 0.0) return kInf;
  const double root = std::sqrt(disc);
  const double t0 = -b - root, t1 = -b + root;
  if (t0 > 1e-9) return t0;
  return t1 > 1e-9 ? t1 : kInf;
}

double point_segment(const Eigen::Vector2d& p, const Segment& s) {
  const Eigen::Vector2d e = s.b - s.a;
  const double u = std::clamp((p - s.a).dot(e) / e.squaredNorm(), 0.0, 1.0);
  return (s.a + u * e - p).norm();
}
}  // namespace

void World::add_box(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  const Eigen::Vector2d c1(hi.x(), lo.y()), c2(lo.x(), hi.y());
  segments.push_back({lo, c1});
  segments.push_back({c1, hi});
  segments.push_back({hi, c2});
  segments.push_back({c2, lo});
}

double World::cast_horizontal(const Eigen::Vector2d& origin,
                              const Eigen::Vector2d& direction) const {
  double best = kInf;
  for (const auto& s : segments) best = std::min(best, ray_segment(origin, direction, s));
  for (const auto& c : circles) best = std::min(best, ray_circle(origin, direction, c));
  return best;
}

double World::cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) const {
  // Walls are vertical: find the hit in the horizontal projection, then scale to the 3D beam.
  double range = kInf;
  const Eigen::Vector2d horizontal = direction.head<2>();
  const double horizontal_norm = horizontal.norm();
  if (horizontal_norm > 1e-12) {
    const double distance = cast_horizontal(origin.head<2>(), horizontal / horizontal_norm);
    const double along = distance / horizontal_norm;
    const double z = origin.z() + along * direction.z();
    if (std::isfinite(along) && z <= wall_height) range = along;
  }
  if (direction.z() < 0.0) range = std::min(range, origin.z() / -direction.z());
  return range;
}

double World::clearance(const Eigen::Vector2d& point) const {
  double best = kInf;
  for (const auto& s : segments) best = std::min(best, point_segment(point, s));
  for (const auto& c : circles)
    best = std::min(best, std::abs((point - c.center).norm() - c.radius));
  return best;
}

void World::validate() const {
  for (const auto& s : segments) {
    if (!s.a.allFinite() || !s.b.allFinite() || (s.b - s.a).norm() < 1e-9) {
      throw std::invalid_argument("world '" + name + "': a wall has zero length or bad ends");
    }
  }
  for (const auto& c : circles) {
    if (!c.center.allFinite() || !(c.radius > 0.0)) {
      throw std::invalid_argument("world '" + name + "': a post has a non-positive radius");
    }
  }
  if (segments.empty() && circles.empty()) {
    throw std::invalid_argument("world '" + name + "' has no walls or posts");
  }
}

World mocap_room() {
  World w;
  w.name = "mocap_room";
  w.add_box({-2.5, -2.5}, {2.5, 2.5});
  w.add_box({1.6, 1.5}, {2.2, 2.1});         // cabinet
  w.add_box({-2.2, -2.3}, {-1.5, -1.9});     // table
  w.add_box({-0.15, 1.8}, {0.25, 2.5});      // pillar on the north wall
  w.circles.push_back({{1.9, -1.9}, 0.15});  // post
  w.circles.push_back({{-1.9, 1.9}, 0.2});   // bin
  return w;
}

World office() {
  World w;
  w.name = "office";
  w.add_box({-10.0, -6.0}, {10.0, 6.0});  // outer walls
  // Inner block of rooms, leaving a 2 m corridor ring; doors are gaps in its walls.
  const double x0 = -8.0, x1 = 8.0, y0 = -4.0, y1 = 4.0;
  w.segments.push_back({{x0, y0}, {-1.0, y0}});
  w.segments.push_back({{0.0, y0}, {x1, y0}});
  w.segments.push_back({{x1, y0}, {x1, y1}});
  w.segments.push_back({{x1, y1}, {1.0, y1}});
  w.segments.push_back({{0.0, y1}, {x0, y1}});
  w.segments.push_back({{x0, y1}, {x0, y0}});
  w.segments.push_back({{-3.0, y0}, {-3.0, y1}});  // walls between rooms
  w.segments.push_back({{3.0, y0}, {3.0, y1}});
  // Furniture in the rooms and features along the corridor.
  w.add_box({-6.5, -2.0}, {-5.0, -1.0});
  w.add_box({5.0, 1.0}, {6.5, 2.5});
  w.add_box({-1.0, 0.5}, {1.0, 1.5});
  for (double x : {-6.0, -2.0, 2.0, 6.0})
    w.circles.push_back({{x, 5.6}, 0.15});  // beside the corridor's middle
  for (double x : {-5.0, 0.0, 5.0}) w.add_box({x - 0.3, -6.0}, {x + 0.3, -5.6});
  w.add_box({-10.0, -1.0}, {-9.6, 1.0});
  return w;
}

World corridor() {
  World w;
  w.name = "corridor";
  w.segments.push_back({{-15.0, -1.0}, {15.0, -1.0}});
  w.segments.push_back({{-15.0, 1.0}, {15.0, 1.0}});
  return w;
}

World builtin_world(const std::string& name) {
  if (name == "mocap_room") return mocap_room();
  if (name == "office") return office();
  if (name == "corridor") return corridor();
  throw std::invalid_argument(
      "unknown world '" + name +
      "': no such world file, nor a built-in (mocap_room, office, corridor)");
}

}  // namespace a1slam::sim
