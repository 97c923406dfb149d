#include "a1slam/io/map_files.hpp"

#include <cairo.h>
#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "a1slam/io/atomic_file.hpp"
#include "plot_ticks.hpp"

namespace a1slam::io {

namespace {

// Cairo refuses images wider or taller than 32767 px; the map picture needs far fewer.
constexpr int kMaxImageSide = 8192;

std::uint8_t map_server_value(OccupancyGrid::Cell c) {
  switch (c) {
    case OccupancyGrid::Cell::occupied:
      return 0;
    case OccupancyGrid::Cell::free:
      return 254;
    case OccupancyGrid::Cell::unknown:
      break;
  }
  return 205;
}

// The PNG encoding of an image surface.
std::string png_bytes(cairo_surface_t* surface) {
  cairo_surface_flush(surface);
  std::string bytes;
  const auto status = cairo_surface_write_to_png_stream(
      surface,
      [](void* closure, const unsigned char* data, unsigned int length) {
        static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
        return CAIRO_STATUS_SUCCESS;
      },
      &bytes);
  if (status != CAIRO_STATUS_SUCCESS) throw std::runtime_error("PNG encoding failed");
  return bytes;
}

// A block of cells drawn as one pixel shows its most telling cell: a wall over free space over
// unknown.
OccupancyGrid::Cell more_telling(OccupancyGrid::Cell shown, OccupancyGrid::Cell cell) {
  if (cell == OccupancyGrid::Cell::occupied ||
      (cell == OccupancyGrid::Cell::free && shown == OccupancyGrid::Cell::unknown))
    return cell;
  return shown;
}

std::uint32_t pixel_colour(OccupancyGrid::Cell shown) {
  return shown == OccupancyGrid::Cell::free       ? 0xffffff
         : shown == OccupancyGrid::Cell::occupied ? 0x000000
                                                  : 0xcccccc;
}

// Owns a cairo image surface and its context; writes the PNG atomically.
class Canvas {
 public:
  Canvas(int width, int height)
      : surface_(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height)),
        cr_(cairo_create(surface_)) {
    cairo_set_source_rgb(cr_, 1, 1, 1);
    cairo_paint(cr_);
  }
  ~Canvas() {
    cairo_destroy(cr_);
    cairo_surface_destroy(surface_);
  }
  Canvas(const Canvas&) = delete;
  Canvas& operator=(const Canvas&) = delete;
  cairo_t* cr() { return cr_; }
  cairo_surface_t* surface() { return surface_; }
  void save(const std::filesystem::path& path) { write_file_atomic(path, png_bytes(surface_)); }

 private:
  cairo_surface_t* surface_;
  cairo_t* cr_;
};

struct Bounds {
  Eigen::Vector2d lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max()};
  Eigen::Vector2d hi{-std::numeric_limits<double>::max(), -std::numeric_limits<double>::max()};
  void add(const Eigen::Vector2d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  bool valid() const { return lo.x() <= hi.x(); }
};

// World → pixel mapping with equal scales, y up.
struct View {
  Eigen::Vector2d lo;
  double scale = 1.0;  // px per m
  double left = 0, top = 0, height = 0;
  Eigen::Vector2d pixel(const Eigen::Vector2d& w) const {
    return {left + (w.x() - lo.x()) * scale, top + height - (w.y() - lo.y()) * scale};
  }
};

void draw_curves(cairo_t* cr, const View& view, const std::vector<Curve>& curves, double width) {
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (const auto& c : curves) {
    if (c.trajectory.empty()) continue;
    cairo_set_source_rgb(cr, c.color[0], c.color[1], c.color[2]);
    cairo_set_line_width(cr, width * c.width);
    for (std::size_t i = 0; i < c.trajectory.size(); ++i) {
      const Eigen::Vector2d p = view.pixel(c.trajectory[i].pose.translation());
      if (i == 0 || (c.pairs && i % 2 == 0))
        cairo_move_to(cr, p.x(), p.y());
      else
        cairo_line_to(cr, p.x(), p.y());
    }
    cairo_stroke(cr);
  }
}

void draw_legend(cairo_t* cr, const std::vector<Curve>& curves, double x, double y) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 16);
  for (const auto& c : curves) {
    if (c.label.empty()) continue;
    cairo_set_source_rgb(cr, c.color[0], c.color[1], c.color[2]);
    cairo_rectangle(cr, x, y - 11, 24, 6);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_move_to(cr, x + 32, y);
    cairo_show_text(cr, c.label.c_str());
    y += 22;
  }
}

void draw_text(cairo_t* cr, double x, double y, double size, const std::string& text) {
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, text.c_str());
}

void draw_axes(cairo_t* cr, const View& v, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
               double width, const std::string& x_label, const std::string& y_label,
               double y_scale) {
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, v.left, v.top, width, v.height);
  cairo_stroke(cr);
  cairo_set_font_size(cr, 12);
  const double sx = tick_step(hi.x() - lo.x()), sy = tick_step(hi.y() - lo.y());
  for (double x = std::ceil(lo.x() / sx) * sx; x <= hi.x() + 1e-9; x += sx) {
    const double px = v.left + (x - lo.x()) * v.scale;
    draw_text(cr, px - 10, v.top + v.height + 16, 12, fmt::format("{:g}", x));
  }
  for (double y = std::ceil(lo.y() / sy) * sy; y <= hi.y() + 1e-9; y += sy) {
    const double py = v.top + v.height - (y - lo.y()) * y_scale;
    draw_text(cr, v.left - 44, py + 4, 12, fmt::format("{:g}", y));
  }
  draw_text(cr, v.left + width / 2 - 20, v.top + v.height + 36, 14, x_label);
  draw_text(cr, 8, v.top - 10, 14, y_label);
}

}  // namespace

void write_map_server(const std::filesystem::path& stem, const OccupancyGrid& grid) {
  std::string pgm = fmt::format("P5\n# a1slam occupancy grid, {} m per cell\n{} {}\n255\n",
                                grid.settings().resolution, grid.width(), grid.height());
  for (int y = grid.height() - 1; y >= 0; --y) {
    for (int x = 0; x < grid.width(); ++x)
      pgm += static_cast<char>(map_server_value(grid.state(x, y)));
  }
  std::filesystem::path image = stem;
  image += ".pgm";
  std::filesystem::path yaml = stem;
  yaml += ".yaml";
  write_file_atomic(image, pgm);
  write_file_atomic(
      yaml, fmt::format("image: {}\nresolution: {}\norigin: [{}, {}, 0.0]\nnegate: 0\n"
                        "occupied_thresh: {}\nfree_thresh: {}\nmode: trinary\n",
                        image.filename().string(), grid.settings().resolution, grid.origin().x(),
                        grid.origin().y(), grid.settings().occupied_threshold,
                        grid.settings().free_threshold));
}

MapServerMap read_map_server(const std::filesystem::path& yaml_path) {
  MapServerMap map;
  try {
    const YAML::Node y = YAML::Load(read_file(yaml_path));
    map.image = y["image"].as<std::string>();
    map.resolution = y["resolution"].as<double>();
    for (int i = 0; i < 3; ++i)
      map.origin[static_cast<std::size_t>(i)] = y["origin"][i].as<double>();
    map.occupied_thresh = y["occupied_thresh"].as<double>();
    map.free_thresh = y["free_thresh"].as<double>();
  } catch (const YAML::Exception& e) {
    throw InputError(yaml_path.string() + ": not a map_server YAML: " + e.what());
  }
  const std::filesystem::path image = yaml_path.parent_path() / map.image;
  std::istringstream in(read_file(image));
  std::string magic, line;
  in >> magic;
  if (magic != "P5") throw InputError(image.string() + ": not a binary PGM");
  int max_value = 0;
  // Header fields may be separated by comments.
  const auto next_int = [&]() {
    while (in >> std::ws && in.peek() == '#') std::getline(in, line);
    int v = 0;
    in >> v;
    return v;
  };
  map.width = next_int();
  map.height = next_int();
  max_value = next_int();
  in.get();
  if (map.width <= 0 || map.height <= 0 || max_value != 255)
    throw InputError(image.string() + ": bad PGM header");
  map.pixels.resize(static_cast<std::size_t>(map.width) * map.height);
  in.read(reinterpret_cast<char*>(map.pixels.data()),
          static_cast<std::streamsize>(map.pixels.size()));
  if (in.gcount() != static_cast<std::streamsize>(map.pixels.size()))
    throw InputError(image.string() + ": truncated PGM");
  return map;
}

OccupancyImage occupancy_image(const MapServerMap& map) {
  OccupancyImage image;
  image.width = map.width;
  image.height = map.height;
  image.resolution = map.resolution;
  image.origin = Eigen::Vector2d(map.origin[0], map.origin[1]);
  image.cells.resize(map.pixels.size());
  for (int y = 0; y < map.height; ++y) {
    for (int x = 0; x < map.width; ++x) {
      // map_server's trinary reading of a pixel (negate 0): darker is more likely occupied;
      // the image's top row is the grid's last.
      const std::size_t pixel = static_cast<std::size_t>(map.height - 1 - y) * map.width + x;
      const double occupancy = (255.0 - map.pixels[pixel]) / 255.0;
      image.cells[static_cast<std::size_t>(y) * map.width + x] =
          occupancy > map.occupied_thresh ? OccupancyGrid::Cell::occupied
          : occupancy < map.free_thresh   ? OccupancyGrid::Cell::free
                                          : OccupancyGrid::Cell::unknown;
    }
  }
  return image;
}

OccupancyImage occupancy_image(const OccupancyGrid& grid) {
  OccupancyImage image;
  image.width = grid.width();
  image.height = grid.height();
  image.resolution = grid.settings().resolution;
  image.origin = grid.origin();
  image.cells.reserve(static_cast<std::size_t>(grid.width()) * grid.height());
  for (int y = 0; y < grid.height(); ++y) {
    for (int x = 0; x < grid.width(); ++x) image.cells.push_back(grid.state(x, y));
  }
  return image;
}

std::string map_server_png(const MapServerMap& map, int max_side, int* block) {
  const OccupancyImage grid = occupancy_image(map);
  const int b = std::max(1, (std::max(map.width, map.height) + max_side - 1) / max_side);
  const int cols = (map.width + b - 1) / b, rows = (map.height + b - 1) / b;
  cairo_surface_t* image = cairo_image_surface_create(CAIRO_FORMAT_RGB24, cols, rows);
  const int stride = cairo_image_surface_get_stride(image);
  unsigned char* data = cairo_image_surface_get_data(image);
  for (int row = 0; row < rows; ++row) {
    auto* pixels = reinterpret_cast<std::uint32_t*>(
        data + static_cast<std::ptrdiff_t>(rows - 1 - row) * stride);  // top row first
    for (int col = 0; col < cols; ++col) {
      auto shown = OccupancyGrid::Cell::unknown;
      for (int y = row * b; y < std::min(map.height, (row + 1) * b); ++y) {
        for (int x = col * b; x < std::min(map.width, (col + 1) * b); ++x)
          shown = more_telling(shown, grid.at(x, y));
      }
      pixels[col] = pixel_colour(shown);
    }
  }
  cairo_surface_mark_dirty(image);
  std::string bytes;
  try {
    bytes = png_bytes(image);
  } catch (...) {
    cairo_surface_destroy(image);
    throw;
  }
  cairo_surface_destroy(image);
  if (block != nullptr) *block = b;
  return bytes;
}

void write_map_png(const std::filesystem::path& path, const OccupancyGrid& grid,
                   const std::vector<Curve>& curves, int size) {
  if (grid.empty()) throw std::invalid_argument("write_map_png: the map is empty");
  // Crop to the observed part of the grid.
  Bounds seen;
  for (int y = 0; y < grid.height(); ++y) {
    for (int x = 0; x < grid.width(); ++x) {
      if (grid.log_odds(x, y) != 0.0) seen.add(grid.cell_center(x, y));
    }
  }
  for (const auto& c : curves) {
    for (const auto& p : c.trajectory.poses()) seen.add(p.pose.translation());
  }
  if (!seen.valid()) seen.add(grid.origin());
  const double margin = 0.5;
  const Eigen::Vector2d lo = seen.lo.array() - margin, hi = seen.hi.array() + margin;
  const double scale = size / std::max(hi.x() - lo.x(), hi.y() - lo.y());
  const int w = static_cast<int>(std::ceil((hi.x() - lo.x()) * scale)),
            h = static_cast<int>(std::ceil((hi.y() - lo.y()) * scale));
  Canvas canvas(w, h);
  const View view{lo, scale, 0.0, 0.0, static_cast<double>(h)};
  cairo_t* cr = canvas.cr();
  cairo_set_source_rgb(cr, 0.8, 0.8, 0.8);
  cairo_paint(cr);
  // The seen part of the grid as an image, one pixel per block of cells (one cell unless the
  // crop is wider than cairo's images may be), scaled to the picture without smoothing.
  int x0 = 0, y0 = 0, x1 = grid.width() - 1, y1 = grid.height() - 1;
  grid.cell_of(lo.cwiseMax(grid.origin()), &x0, &y0);
  grid.cell_of(hi.cwiseMin(grid.cell_center(x1, y1)), &x1, &y1);
  const int block =
      std::max(1, (std::max(x1 - x0, y1 - y0) + 1 + kMaxImageSide - 1) / kMaxImageSide);
  const int cols = (x1 - x0) / block + 1, rows = (y1 - y0) / block + 1;
  cairo_surface_t* cells = cairo_image_surface_create(CAIRO_FORMAT_RGB24, cols, rows);
  const int stride = cairo_image_surface_get_stride(cells);
  unsigned char* data = cairo_image_surface_get_data(cells);
  for (int row = 0; row < rows; ++row) {
    auto* pixels = reinterpret_cast<std::uint32_t*>(
        data + static_cast<std::ptrdiff_t>(rows - 1 - row) * stride);
    for (int col = 0; col < cols; ++col) {
      auto shown = OccupancyGrid::Cell::unknown;
      for (int y = y0 + row * block; y < std::min(y1 + 1, y0 + (row + 1) * block); ++y) {
        for (int x = x0 + col * block; x < std::min(x1 + 1, x0 + (col + 1) * block); ++x)
          shown = more_telling(shown, grid.state(x, y));
      }
      pixels[col] = pixel_colour(shown);
    }
  }
  cairo_surface_mark_dirty(cells);
  const double res = grid.settings().resolution;
  const Eigen::Vector2d top_left =
      view.pixel(grid.origin() + res * Eigen::Vector2d(x0, y0 + rows * block));
  const double cell = res * block * scale;
  cairo_save(cr);
  cairo_translate(cr, top_left.x(), top_left.y());
  cairo_scale(cr, cell, cell);
  cairo_set_source_surface(cr, cells, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_surface_destroy(cells);
  draw_curves(cr, view, curves, std::max(1.5, size / 400.0));
  draw_legend(cr, curves, 12, 24);
  // A scale bar of one "nice" length.
  const double bar = tick_step(hi.x() - lo.x());
  cairo_set_source_rgb(cr, 0.9, 0.1, 0.1);
  cairo_set_line_width(cr, 3);
  cairo_move_to(cr, 12, h - 14);
  cairo_line_to(cr, 12 + bar * scale, h - 14);
  cairo_stroke(cr);
  draw_text(cr, 16 + bar * scale, h - 9, 14, fmt::format("{:g} m", bar));
  canvas.save(path);
}

void write_trajectory_plot(const std::filesystem::path& path, const std::vector<Curve>& curves,
                           const std::string& title) {
  Bounds b;
  for (const auto& c : curves) {
    for (const auto& p : c.trajectory.poses()) b.add(p.pose.translation());
  }
  if (!b.valid()) throw std::invalid_argument("write_trajectory_plot: no poses");
  const double span = std::max({b.hi.x() - b.lo.x(), b.hi.y() - b.lo.y(), 0.1});
  const Eigen::Vector2d mid = 0.5 * (b.lo + b.hi);
  const Eigen::Vector2d lo = mid.array() - 0.55 * span, hi = mid.array() + 0.55 * span;
  const int plot = 700, left = 60, top = 40;
  Canvas canvas(left + plot + 30, top + plot + 50);
  const View view{lo, plot / (hi.x() - lo.x()), left, top, static_cast<double>(plot)};
  draw_curves(canvas.cr(), view, curves, 2.0);
  draw_axes(canvas.cr(), view, lo, hi, plot, "x (m)", "y (m)", view.scale);
  draw_legend(canvas.cr(), curves, left + 12, top + 24);
  draw_text(canvas.cr(), left + 200, 24, 16, title);
  canvas.save(path);
}

void write_error_plot(const std::filesystem::path& path, const std::vector<double>& times,
                      const std::vector<double>& errors, const std::string& title) {
  if (times.empty() || times.size() != errors.size())
    throw std::invalid_argument("write_error_plot: no data");
  const double t0 = *std::min_element(times.begin(), times.end()),
               t1 = *std::max_element(times.begin(), times.end());
  const double e1 = std::max(*std::max_element(errors.begin(), errors.end()), 1e-6);
  const Eigen::Vector2d lo(t0, 0.0), hi(std::max(t1, t0 + 1e-6), e1 * 1.1);
  const int width = 800, height = 300, left = 60, top = 40;
  Canvas canvas(left + width + 30, top + height + 50);
  cairo_t* cr = canvas.cr();
  const View view{lo, width / (hi.x() - lo.x()), left, top, static_cast<double>(height)};
  const double y_scale = height / (hi.y() - lo.y());
  cairo_set_source_rgb(cr, 0.85, 0.2, 0.1);
  cairo_set_line_width(cr, 1.5);
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double x = left + (times[i] - lo.x()) * view.scale,
                 y = top + height - errors[i] * y_scale;
    if (i == 0)
      cairo_move_to(cr, x, y);
    else
      cairo_line_to(cr, x, y);
  }
  cairo_stroke(cr);
  draw_axes(cr, view, lo, hi, width, "time (s)", "error (m)", y_scale);
  draw_text(cr, left + 250, 24, 16, title);
  canvas.save(path);
}

}  // namespace a1slam::io
