#include <gtest/gtest.h>

#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/config_yaml.hpp"
#include "test_helpers.hpp"

namespace a1slam {
namespace {

TEST(ConfigYaml, OverridesOnlyWhatItNames) {
  SlamConfig config;
  io::apply_config_yaml("window:\n  size: 8\ngicp:\n  kernel: huber\nmotion:\n  use_imu: true\n",
                        "t.yaml", &config);
  EXPECT_EQ(config.window.size, 8);
  EXPECT_EQ(config.gicp.kernel, RobustKernel::huber);
  EXPECT_TRUE(config.motion.use_imu);
  EXPECT_EQ(config.threads, SlamConfig{}.threads);
  EXPECT_EQ(config.gicp.max_correspondence_distance, SlamConfig{}.gicp.max_correspondence_distance);
}

TEST(ConfigYaml, DumpReadsBackToTheSameValues) {
  SlamConfig changed;
  changed.window.size = 5;
  changed.factors.information = SkipInformation::fixed;
  changed.preprocess.voxel_size = 0.037;
  changed.gicp.min_points = 42;
  SlamConfig back;
  io::apply_config_yaml(io::dump_config(changed), "dump", &back);
  EXPECT_EQ(io::dump_config(back), io::dump_config(changed));
  EXPECT_EQ(back.gicp.min_points, 42u);
}

TEST(ConfigYaml, ShippedDefaultFileMatchesTheDefaults) {
  // config/default.yaml documents every setting; it must say what the code does.
  const std::string shipped =
      io::read_file(std::filesystem::path(A1SLAM_SOURCE_DIR) / "config/default.yaml");
  EXPECT_EQ(shipped, io::dump_config(SlamConfig{}))
      << "regenerate with: a1slam run --dump-config > config/default.yaml";
}

TEST(ConfigYaml, UnknownKeysAndBadValuesNameFileLineAndKey) {
  SlamConfig config;
  const std::pair<const char*, const char*> cases[] = {
      {"window:\n  sise: 3\n", "t.yaml:2: unknown key 'window.sise'"},
      {"window:\n  size: many\n", "t.yaml:2: window.size"},
      {"gicp:\n  kernel: tukey\n", "t.yaml:2: gicp.kernel"},
      {"threads: [1, 2]\n", "t.yaml:1: 'threads' must be a single value"},
      {"window: [\n", "t.yaml:"},
      {"- 1\n- 2\n", "t.yaml: a config file is a YAML map"},
      {"window:\n  ? size: 5\n", "t.yaml:2: a key must be a plain name"},
      {"? [a, b]\n: 1\n", "t.yaml:1: a key must be a plain name"},
  };
  for (const auto& [text, expected] : cases) {
    try {
      io::apply_config_yaml(text, "t.yaml", &config);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const io::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  }
}

TEST(ConfigYaml, LoadValidatesAndSetAssigns) {
  test::TempDir dir;
  io::write_file_atomic(dir / "bad.yaml", "window:\n  size: 0\n");
  SlamConfig config;
  try {
    io::load_config(dir / "bad.yaml", &config);
    FAIL();
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("window.size must be"), std::string::npos) << e.what();
  }
  io::set_config_value("gicp.max_correspondence_distance=0.3", &config);
  EXPECT_DOUBLE_EQ(config.gicp.max_correspondence_distance, 0.3);
  EXPECT_THROW(io::set_config_value("gicp.max_distance=0.3", &config), io::InputError);
  EXPECT_THROW(io::set_config_value("threads", &config), io::InputError);
  EXPECT_THROW(io::set_config_value("preprocess.range_max=nan", &config), io::InputError);
}

}  // namespace
}  // namespace a1slam
