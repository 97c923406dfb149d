// place_descriptor.hpp — what a place looks like whichever way the robot faces, to choose which
// kept keyframes a place search verifies. A polar occupancy grid of the points around a
// keyframe (rings of range by sectors of bearing, after Scan Context, Kim and Kim, IROS 2018),
// compared in every rotation by shifting its sectors, and the rotation-invariant share of each
// ring occupied (its ring key) to rank many places cheaply before that.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace a1slam {

struct PlaceDescriptorSettings {
  int rings = 20;       ///< of equal width, from the keyframe out to `range`
  int sectors = 60;     ///< of equal bearing: 6 deg each, the finest rotation a comparison tells
  double range = 20.0;  ///< m; points further away are left out
};

/// Throws std::invalid_argument naming the bad field (prefixed with `prefix`).
void validate(const PlaceDescriptorSettings& settings, const char* prefix);

class PlaceDescriptor {
 public:
  PlaceDescriptor() = default;
  /// Describes `points` (m, in the place's frame). Throws std::invalid_argument for bad settings.
  PlaceDescriptor(const std::vector<Eigen::Vector2d>& points,
                  const PlaceDescriptorSettings& settings);
  /// A saved descriptor: `cells` is rings × sectors occupancy (0 or 1), ring after ring. Throws
  /// std::invalid_argument when the sizes disagree or a cell is neither.
  static PlaceDescriptor from_cells(int rings, int sectors, std::vector<std::uint8_t> cells);

  int rings() const { return rings_; }
  int sectors() const { return sectors_; }
  const std::vector<std::uint8_t>& cells() const { return cells_; }
  bool empty() const { return occupied_ == 0; }

  /// Mean absolute difference of the two ring keys (0..1): the same whichever way either faces.
  double ring_distance(const PlaceDescriptor& other) const;

  struct Comparison {
    double distance = 1.0;  ///< 0..1: one minus the cosine similarity at the best rotation
    double yaw = 0.0;       ///< rad, that rotation: this place's heading in `other`'s frame
  };
  /// Both in every rotation of whole sectors. Descriptors of different shapes: distance 1.
  Comparison compare(const PlaceDescriptor& other) const;

 private:
  void count();

  int rings_ = 0;
  int sectors_ = 0;
  std::vector<std::uint8_t> cells_;  ///< ring-major
  std::vector<float> ring_key_;      ///< share of each ring's sectors occupied
  int occupied_ = 0;
};

/// The indices of at most `count` places most like `query`, best first: ranked by ring key,
/// the best few times `count` of those compared in every rotation. Empty places are skipped.
struct PlaceMatch {
  std::size_t index = 0;
  PlaceDescriptor::Comparison comparison;
};
std::vector<PlaceMatch> closest_places(const PlaceDescriptor& query,
                                       const std::vector<const PlaceDescriptor*>& places,
                                       std::size_t count);

}  // namespace a1slam
