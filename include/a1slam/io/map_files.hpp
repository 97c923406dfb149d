// io/map_files.hpp — maps and pictures: ROS map_server files (PGM + YAML, trinary), PNG
// renderings of the map with trajectories drawn over it, and trajectory and error plots.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "a1slam/localizer.hpp"
#include "a1slam/occupancy_grid.hpp"
#include "a1slam/trajectory.hpp"

namespace a1slam::io {

/// Writes `stem`.pgm and `stem`.yaml as map_server reads them: occupied 0, free 254,
/// unknown 205; origin is the lower-left corner, image rows top (max y) first.
void write_map_server(const std::filesystem::path& stem, const OccupancyGrid& grid);

/// A map_server map read back: for tests and for `a1slam map` users to check files.
struct MapServerMap {
  std::string image;
  double resolution = 0.0;
  std::array<double, 3> origin{};
  double occupied_thresh = 0.0, free_thresh = 0.0;
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;  ///< row-major, top row first
};
MapServerMap read_map_server(const std::filesystem::path& yaml);

/// A map_server map's cells as map_server reads them (trinary, by its thresholds).
OccupancyImage occupancy_image(const MapServerMap& map);
/// A grid's cells by their state (unknown, free, occupied).
OccupancyImage occupancy_image(const OccupancyGrid& grid);

/// A map_server map as PNG bytes: free white, occupied black, unknown grey, top row first,
/// one pixel per cell, or per block of cells (its most telling cell shown: a wall over free
/// space over unknown) when a side would exceed `max_side`; `block` receives the cells per
/// pixel.
std::string map_server_png(const MapServerMap& map, int max_side, int* block);

/// A trajectory to draw, with a colour (r, g, b in 0..1) and a legend label.
struct Curve {
  Trajectory trajectory;
  std::array<double, 3> color{0.1, 0.3, 0.9};
  std::string label;
  double width = 1.0;  ///< line width relative to the default
  bool pairs = false;  ///< poses 0-1, 2-3, ... are separate segments (loop closures), not a path
};

/// PNG of the grid (free white, occupied black, unknown grey) scaled to about `size` pixels
/// on its long side, with the curves drawn over it.
void write_map_png(const std::filesystem::path& path, const OccupancyGrid& grid,
                   const std::vector<Curve>& curves, int size = 1000);
/// PNG plot of trajectories in the plane, equal axes, with a legend.
void write_trajectory_plot(const std::filesystem::path& path, const std::vector<Curve>& curves,
                           const std::string& title);
/// PNG plot of an error (y, m) over time (x, s).
void write_error_plot(const std::filesystem::path& path, const std::vector<double>& times,
                      const std::vector<double>& errors, const std::string& title);

}  // namespace a1slam::io
