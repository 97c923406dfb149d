// io/tum.hpp — TUM trajectory files: "t x y z qx qy qz qw" per line, as evo reads them.
//
// Planar poses are written with z = 0 and a yaw-only quaternion; reading keeps x, y and the
// yaw of the quaternion (roll and pitch are dropped).
#pragma once

#include <filesystem>
#include <string>

#include "a1slam/trajectory.hpp"

namespace a1slam::io {

/// The TUM text of a trajectory (full double precision).
std::string format_tum(const Trajectory& trajectory);
/// Writes atomically.
void write_tum(const std::filesystem::path& path, const Trajectory& trajectory);
/// Parses TUM text; `name` is used in error messages ("name:line: ..."). Lines starting with
/// '#' and blank lines are skipped. Throws InputError on malformed lines or unordered times.
Trajectory parse_tum(const std::string& text, const std::string& name);
Trajectory read_tum(const std::filesystem::path& path);

}  // namespace a1slam::io
