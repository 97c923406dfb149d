// Bag support when a1slam is built without ROS: every entry point says so clearly.
#include "a1slam/io/atomic_file.hpp"
#include "a1slam/io/bag.hpp"

namespace a1slam::io {

namespace {
[[noreturn]] void unavailable(const std::filesystem::path& path) {
  throw InputError(
      path.string() +
      ": ROS bags need a build with ROS (cmake -DA1SLAM_WITH_ROS=ON and Debian's ROS1 packages)");
}
}  // namespace

bool bag_support() { return false; }

struct BagReader::Impl {};

BagReader::BagReader(const std::filesystem::path& path, const BagTopics&) { unavailable(path); }
BagReader::~BagReader() = default;
std::optional<BagRecord> BagReader::next() { return std::nullopt; }
BagTopics BagReader::topics() const { return {}; }
std::size_t BagReader::scan_count() const { return 0; }

void write_simulation_bag(const std::filesystem::path& path, const sim::SimulatedRun&,
                          const BagWriteTopics&) {
  unavailable(path);
}

}  // namespace a1slam::io
