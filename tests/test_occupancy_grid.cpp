#include <cairo.h>
#include <gtest/gtest.h>

#include <set>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/map_files.hpp"
#include "a1slam/occupancy_grid.hpp"
#include "a1slam/pipeline.hpp"
#include "a1slam/sim/simulator.hpp"
#include "test_helpers.hpp"

namespace a1slam {
namespace {

MapScan scan_of(std::initializer_list<Eigen::Vector2f> points) { return MapScan{points, {}}; }

TEST(OccupancyGrid, RayCastingMarksHitsAndFreeSpace) {
  OccupancyGrid grid;
  for (int i = 0; i < 5; ++i) grid.insert(SE2(0, 0, 0), scan_of({{2.0f, 0.0f}}));
  int ix = 0, iy = 0;
  ASSERT_TRUE(grid.cell_of({2.01, 0.01}, &ix, &iy));
  EXPECT_EQ(grid.state(ix, iy), OccupancyGrid::Cell::occupied);
  ASSERT_TRUE(grid.cell_of({1.0, 0.01}, &ix, &iy));
  EXPECT_EQ(grid.state(ix, iy), OccupancyGrid::Cell::free);
  ASSERT_TRUE(grid.cell_of({0.0, 1.5}, &ix, &iy));
  EXPECT_EQ(grid.state(ix, iy), OccupancyGrid::Cell::unknown);
}

TEST(OccupancyGrid, NoReturnBeamsClearFreeSpaceOnly) {
  GridSettings settings;
  settings.no_return_range = 3.0;
  OccupancyGrid grid(settings);
  MapScan scan;
  scan.no_return.emplace_back(0.0f, 1.0f);
  for (int i = 0; i < 5; ++i) grid.insert(SE2(1, 1, 0), scan);
  int ix = 0, iy = 0;
  ASSERT_TRUE(grid.cell_of({1.01, 3.01}, &ix, &iy));
  EXPECT_EQ(grid.state(ix, iy), OccupancyGrid::Cell::free);
  for (int y = 0; y < grid.height(); ++y) {
    for (int x = 0; x < grid.width(); ++x)
      EXPECT_NE(grid.state(x, y), OccupancyGrid::Cell::occupied);
  }
}

TEST(OccupancyGrid, GrowingKeepsWhatWasThere) {
  OccupancyGrid grid;
  grid.insert(SE2(), scan_of({{1.0f, 0.0f}}));
  int ix = 0, iy = 0;
  ASSERT_TRUE(grid.cell_of({1.01, 0.01}, &ix, &iy));
  const double before = grid.log_odds(ix, iy);
  grid.insert(SE2(-40, 30, 1.0), scan_of({{1.0f, 0.0f}}));
  ASSERT_TRUE(grid.cell_of({1.01, 0.01}, &ix, &iy));
  EXPECT_EQ(grid.log_odds(ix, iy), before);
  EXPECT_GT(grid.width(), 800);
  EXPECT_THROW(OccupancyGrid(GridSettings{0.0}), std::invalid_argument);
}

// A pose at 1e20 m (garbage odometry, a typo) used to overflow the grid's size and crash.
TEST(OccupancyGrid, AScanBeyondTheMemoryBoundIsLeftOutAndTheGridKept) {
  GridSettings settings;
  settings.max_memory_mib = 8;  // 2 M cells: 70 m square at 5 cm
  OccupancyGrid grid(settings);
  grid.insert(SE2(), scan_of({{1.0f, 0.0f}}));
  const int width = grid.width();
  for (const SE2& far : {SE2(1e20, 0, 0), SE2(0, -500, 0), SE2(1e308, 1e308, 0)}) {
    EXPECT_THROW(grid.insert(far, scan_of({{1.0f, 0.0f}})), MapTooLarge);
    EXPECT_EQ(grid.width(), width);
  }
  const auto scan = std::make_shared<const MapScan>(scan_of({{1.0f, 0.0f}}));
  const std::vector<MapKeyframe> keyframes{
      {SE2(), scan}, {SE2(1e20, 0, 0), scan}, {SE2(2, 0, 0), scan}};
  LeftOut left_out;
  const OccupancyGrid built = build_grid(keyframes, settings, &left_out);
  EXPECT_EQ(left_out.count, 1u);
  EXPECT_NE(left_out.reason.find("map.max_memory_mib = 8"), std::string::npos) << left_out.reason;
  int ix = 0, iy = 0;
  ASSERT_TRUE(built.cell_of({3.01, 0.01}, &ix, &iy));  // the keyframe after it is in the map
  EXPECT_EQ(built.state(ix, iy), OccupancyGrid::Cell::occupied);
  MapBuilder builder(settings);
  builder.submit(keyframes);
  builder.wait_idle();
  ASSERT_NE(builder.latest(), nullptr);
  EXPECT_EQ(builder.latest()->width(), built.width());
  EXPECT_EQ(builder.left_out().count, 1u);
}

TEST(MapBuilder, IncrementalAndRebuiltGridsMatchABatchBuild) {
  std::vector<MapKeyframe> keyframes;
  for (int i = 0; i < 10; ++i) {
    keyframes.push_back({SE2(0.1 * i, 0, 0.05 * i),
                         std::make_shared<const MapScan>(scan_of({{2.0f, 0.5f}, {1.5f, -1.0f}}))});
  }
  MapBuilder builder(GridSettings{});
  builder.submit({keyframes.begin(), keyframes.begin() + 4});
  builder.wait_idle();
  builder.submit(keyframes);
  builder.wait_idle();
  const auto grid = builder.latest();
  const OccupancyGrid batch = build_grid(keyframes, GridSettings{});
  ASSERT_EQ(grid->width(), batch.width());
  int ix = 0, iy = 0;
  ASSERT_TRUE(batch.cell_of({2.0, 0.5}, &ix, &iy));
  EXPECT_EQ(grid->log_odds(ix, iy), batch.log_odds(ix, iy));
  // After a global solve the poses move: the builder redraws everything.
  for (auto& k : keyframes) k.pose = SE2(k.pose.x(), k.pose.y() + 0.5, k.pose.theta());
  builder.submit(keyframes);
  builder.wait_idle();
  ASSERT_TRUE(builder.latest()->cell_of({2.0, 1.0}, &ix, &iy));
  EXPECT_EQ(builder.latest()->state(ix, iy), OccupancyGrid::Cell::occupied);
}

// The acceptance test of the map issue: a SLAM run's map of the simulated room puts walls
// where the world has them.
TEST(OccupancyGrid, SimulatedRoomMapMatchesTheWorld) {
  const sim::SimulationSettings s = sim::preset("a1_1");
  const sim::SimulatedRun run = sim::simulate(s);
  Pipeline pipeline{SlamConfig{}};
  for (const auto& scan : run.scans) pipeline.add_scan(scan);
  pipeline.optimize_all();
  const OccupancyGrid grid = build_grid(pipeline.map_keyframes(), GridSettings{});
  const SE2 T_world_map = run.ground_truth[0].pose;  // SLAM's frame is the first pose's
  const double r = grid.settings().resolution;
  // Precision: occupied cells whose centre is within one cell of a wall.
  std::size_t occupied = 0, on_wall = 0;
  for (int y = 0; y < grid.height(); ++y) {
    for (int x = 0; x < grid.width(); ++x) {
      if (grid.state(x, y) != OccupancyGrid::Cell::occupied) continue;
      ++occupied;
      on_wall += s.world.clearance(T_world_map * grid.cell_center(x, y)) <= r ? 1 : 0;
    }
  }
  // Recall: the wall cells the robot saw (true hits of noiseless beams from the true poses)
  // that the map marks occupied, within one cell.
  std::set<std::pair<int, int>> seen;
  for (std::size_t k = 0; k < run.ground_truth.size(); k += 10) {
    const SE2& pose = run.ground_truth[k].pose;
    for (int b = 0; b < 720; b += 2) {
      const double a = pose.theta() + b * 3.14159265358979 / 360.0;
      const double d = s.world.cast_horizontal(pose.translation(), {std::cos(a), std::sin(a)});
      if (!std::isfinite(d) || d > s.lidar.range_max) continue;
      int ix = 0, iy = 0;
      const Eigen::Vector2d hit =
          pose.translation() + d * Eigen::Vector2d(std::cos(a), std::sin(a));
      if (grid.cell_of(T_world_map.inverse() * hit, &ix, &iy)) seen.insert({ix, iy});
    }
  }
  std::size_t found = 0;
  for (const auto& [ix, iy] : seen) {
    bool any = false;
    for (int dy = -1; dy <= 1 && !any; ++dy) {
      for (int dx = -1; dx <= 1 && !any; ++dx) {
        const int x = ix + dx, y = iy + dy;
        any = x >= 0 && y >= 0 && x < grid.width() && y < grid.height() &&
              grid.state(x, y) == OccupancyGrid::Cell::occupied;
      }
    }
    found += any ? 1 : 0;
  }
  const double precision = static_cast<double>(on_wall) / static_cast<double>(occupied);
  const double recall = static_cast<double>(found) / static_cast<double>(seen.size());
  EXPECT_GE(precision, 0.9) << occupied << " occupied cells";
  EXPECT_GE(recall, 0.9) << seen.size() << " wall cells seen";
  RecordProperty("precision", std::to_string(precision));
  RecordProperty("recall", std::to_string(recall));
  std::cout << "map precision " << precision << ", recall " << recall << "\n";
}

TEST(MapFiles, MapServerFilesParseBackAndPngDecodes) {
  OccupancyGrid grid;
  for (int i = 0; i < 5; ++i)
    grid.insert(SE2(0.3, -0.2, 0.1), scan_of({{2.0f, 0.0f}, {0.0f, 1.5f}, {-1.0f, -1.0f}}));
  test::TempDir dir;
  io::write_map_server(dir / "map", grid);
  const io::MapServerMap map = io::read_map_server(dir / "map.yaml");
  EXPECT_EQ(map.image, "map.pgm");
  EXPECT_EQ(map.width, grid.width());
  EXPECT_EQ(map.height, grid.height());
  EXPECT_DOUBLE_EQ(map.resolution, grid.settings().resolution);
  EXPECT_DOUBLE_EQ(map.origin[0], grid.origin().x());
  EXPECT_DOUBLE_EQ(map.origin[1], grid.origin().y());
  // The hit at (2.3, -0.2) + rotation lies where map_server would put it: row 0 is the top.
  int ix = 0, iy = 0;
  ASSERT_TRUE(grid.cell_of(SE2(0.3, -0.2, 0.1) * Eigen::Vector2d(2.0, 0.0), &ix, &iy));
  EXPECT_EQ(map.pixels[static_cast<std::size_t>(map.height - 1 - iy) * map.width + ix], 0);
  std::set<int> values(map.pixels.begin(), map.pixels.end());
  EXPECT_EQ(values, (std::set<int>{0, 205, 254}));

  Trajectory t;
  t.push_back(0, SE2(0.3, -0.2, 0.1));
  t.push_back(1, SE2(0.5, 0.2, 0.1));
  io::write_map_png(dir / "map.png", grid, {{t, {0, 0, 1}, "path"}}, 400);
  cairo_surface_t* png = cairo_image_surface_create_from_png((dir / "map.png").c_str());
  EXPECT_EQ(cairo_surface_status(png), CAIRO_STATUS_SUCCESS);
  EXPECT_GT(cairo_image_surface_get_width(png), 300);
  cairo_surface_destroy(png);
  EXPECT_THROW(io::read_map_server(dir / "missing.yaml"), io::InputError);
}

// Cairo's images stop at 32767 px a side: a grid 2 km wide at 5 cm used to crash map.png.
TEST(MapFiles, PictureOfAGridWiderThanCairoAllows) {
  OccupancyGrid grid;
  grid.insert(SE2(), scan_of({{2.0f, 0.0f}}));
  grid.insert(SE2(2000, 0, 0), scan_of({{2.0f, 0.0f}}));
  ASSERT_GT(grid.width(), 32767);
  test::TempDir dir;
  io::write_map_png(dir / "map.png", grid, {}, 1000);
  cairo_surface_t* png = cairo_image_surface_create_from_png((dir / "map.png").c_str());
  EXPECT_EQ(cairo_surface_status(png), CAIRO_STATUS_SUCCESS);
  EXPECT_EQ(cairo_image_surface_get_width(png), 1000);
  cairo_surface_destroy(png);
}

}  // namespace
}  // namespace a1slam
