// sim/world.hpp — a 2D world of vertical walls and round posts for the simulator, with exact
// ray casting of 3D beams (walls are vertical, the floor is z = 0).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace a1slam::sim {

struct Segment {
  Eigen::Vector2d a, b;  ///< end points (m)
};

struct Circle {
  Eigen::Vector2d center;  ///< m
  double radius = 0.0;     ///< m
};

/// A world: vertical walls (segments) and posts (circles) of a common height, on a flat floor.
struct World {
  std::string name;
  std::vector<Segment> segments;
  std::vector<Circle> circles;
  double wall_height = 2.0;  ///< m; beams passing above the walls hit nothing

  /// Adds the four walls of an axis-aligned box.
  void add_box(const Eigen::Vector2d& min_corner, const Eigen::Vector2d& max_corner);
  /// Distance along the horizontal ray (origin, unit direction) to the nearest wall or post,
  /// or +inf when nothing is hit.
  double cast_horizontal(const Eigen::Vector2d& origin, const Eigen::Vector2d& direction) const;
  /// Range along a 3D beam from `origin` (z = height above the floor) with unit `direction`:
  /// the nearest of walls, posts and floor; +inf when nothing is hit within the walls' height.
  double cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) const;
  /// Distance from a point to the nearest wall or post surface (m).
  double clearance(const Eigen::Vector2d& point) const;
  /// Throws std::invalid_argument on degenerate geometry (zero-length walls, non-positive radii).
  void validate() const;
};

/// The 5 m × 5 m motion-capture room of the A1 experiments: walls, a few boxes and a post.
World mocap_room();
/// A 20 m × 12 m office: a corridor ring around a block of rooms, with doors, so that
/// trajectories can close loops.
World office();
/// A 30 m × 2 m straight corridor: registration along it is degenerate.
World corridor();
/// A built-in world by name (mocap_room, office, corridor); throws std::invalid_argument.
World builtin_world(const std::string& name);

}  // namespace a1slam::sim
