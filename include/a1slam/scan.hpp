// scan.hpp — one sweep of a 2D laser scanner, as it came from the sensor.
//
// Beams are listed in sweep order. Each beam has an angle (rad, sensor frame, x forward,
// counter-clockwise positive), a range (m) and a time relative to the scan's timestamp (s).
// A range that is not finite, not positive, below range_min or at/above range_max is an
// invalid beam ("no return"), never an error.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace a1slam {

/// Metadata in the shape of sensor_msgs/LaserScan.
struct ScanMetadata {
  double angle_min = 0.0;        ///< angle of the first beam (rad)
  double angle_increment = 0.0;  ///< angle between beams (rad)
  double range_min = 0.0;        ///< shorter ranges are invalid (m)
  double range_max = 0.0;        ///< ranges at or above this are "no return" (m)
  double scan_time = 0.0;        ///< time between scans (s); 0 if unknown
  double time_increment = 0.0;   ///< time between beams (s); 0 if the beams are simultaneous
  /// The source said what the beam timing is, 0 too (a CARMEN log's PARAM laser_sweep_time):
  /// a 360° scan with no beam timing is then taken at once, not inferred a rotating one.
  bool timing_stated = false;
};

/// A 2D point cloud with a validity flag per beam (same length as the scan).
struct ScanPoints {
  std::vector<Eigen::Vector2d> points;  ///< sensor frame (m); (0, 0) where invalid
  std::vector<std::uint8_t> valid;      ///< 1 where the beam gave a usable return
  std::size_t valid_count() const;
};

struct Scan {
  double timestamp = 0.0;  ///< time of the first beam, start of the sweep (s)
  ScanMetadata metadata;
  std::vector<double> angles;          ///< per beam (rad)
  std::vector<double> ranges;          ///< per beam (m)
  std::vector<double> relative_times;  ///< per beam, since `timestamp` (s)
  std::vector<double> intensities;     ///< per beam, or empty when the sensor gives none

  /// A scan with evenly spaced beams, laid out from its metadata.
  static Scan uniform(double timestamp, const ScanMetadata& metadata, std::vector<double> ranges);

  std::size_t size() const { return ranges.size(); }
  bool beam_valid(std::size_t i) const;
  /// Time of the last beam relative to `timestamp` (s).
  double sweep_duration() const;
  /// Angle the beams cover (rad): from the first to the last, plus one beam's spacing.
  double field_of_view() const;
  /// Whether the beams are stamped all at once although the scanner must have rotated through
  /// them: a 360° scan (field of view at least 350°) with no beam timing, where the source did
  /// not state it. Scanners of 270° or less may take their beams at once.
  bool needs_sweep_time() const;
  /// The same scan with its beams spread evenly over `duration` (s) from `timestamp`, as a
  /// rotating scanner takes them.
  Scan with_sweep_time(double duration) const;
  /// Points in the sensor frame, ignoring motion during the sweep.
  ScanPoints to_points() const;
  /// Throws std::invalid_argument when the per-beam arrays disagree in length.
  void check_consistent() const;
};

}  // namespace a1slam
