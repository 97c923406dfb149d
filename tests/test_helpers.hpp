// test_helpers.hpp — small helpers shared by the tests: temporary directories and shared data.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

namespace a1slam::test {

/// A fresh directory under the system temp dir, removed when the object goes away.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / ("a1slam-test-" + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

/// Path of a file in ../shared/data, or empty when the shared data is not there.
inline std::filesystem::path shared_data(const std::string& relative) {
  const std::filesystem::path p = std::filesystem::path(A1SLAM_SHARED_DATA) / relative;
  return std::filesystem::exists(p) ? p : std::filesystem::path();
}

/// The data a report.html draws its map from (its a1slam-data script), parsed; null when the
/// page has none.
inline nlohmann::json report_data(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"a1slam-data\">";
  const auto begin = html.find(open);
  if (begin == std::string::npos) return nullptr;
  const auto end = html.find("</script>", begin);
  return nlohmann::json::parse(html.substr(begin + open.size(), end - begin - open.size()));
}

}  // namespace a1slam::test

/// Skips the test, visibly, when a file of ../shared/data is absent (as in a user's clone).
#define A1SLAM_REQUIRE_SHARED(var, relative)              \
  const auto var = ::a1slam::test::shared_data(relative); \
  if (var.empty()) GTEST_SKIP() << "shared data not found: " << (relative)
