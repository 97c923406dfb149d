// bench_ros2_bag — reading scans from ROS 2 bag storage: every sensor_msgs/msg/LaserScan of a
// 2-minute simulated run (1200 scans of 720 beams, 3.5 MB of CDR) read and decoded from an MCAP
// file with zstd, lz4 or uncompressed chunks, and from an SQLite3 .db3. bytes_per_second is
// the scan messages' CDR bytes (the target: at least 50 MB/s from zstd MCAP). Files
// are written once, to the temp directory. Single-threaded. Run with --benchmark_format=json.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "a1slam/io/ros2_messages.hpp"
#include "a1slam/io/ros2_storage.hpp"
#include "a1slam/sim/simulator.hpp"

namespace {

using namespace a1slam;

struct Files {
  std::filesystem::path dir;
  std::size_t scan_bytes = 0, scans = 0;
  ~Files() { std::filesystem::remove_all(dir); }
};

const Files& files() {
  static const Files f = [] {
    Files out;
    out.dir = std::filesystem::temp_directory_path() /
              ("a1slam-bench-ros2-" + std::to_string(::getpid()));
    std::filesystem::create_directories(out.dir);
    sim::SimulationSettings s = sim::preset("a1_1");
    s.path.duration = 120.0;
    const sim::SimulatedRun run = sim::simulate(s);
    std::vector<std::string> messages;
    for (const Scan& scan : run.scans) messages.push_back(io::encode_laser_scan(scan, "laser"));
    const auto write = [&](std::unique_ptr<io::Ros2StorageWriter> writer) {
      const std::size_t topic = writer->add_topic("/scan", io::ros2_types::kLaserScan, "");
      for (std::size_t k = 0; k < messages.size(); ++k)
        writer->write(topic, io::nanoseconds_of(run.scans[k].timestamp), messages[k]);
      writer->finish();
    };
    write(io::create_mcap(out.dir / "zstd.mcap", io::McapCompression::zstd));
    write(io::create_mcap(out.dir / "lz4.mcap", io::McapCompression::lz4));
    write(io::create_mcap(out.dir / "none.mcap", io::McapCompression::none));
    write(io::create_sqlite_bag(out.dir / "run.db3"));
    for (const auto& m : messages) out.scan_bytes += m.size();
    out.scans = messages.size();
    return out;
  }();
  return f;
}

void read_scans(benchmark::State& state, const char* file) {
  const Files& f = files();
  std::size_t beams = 0;
  for (auto _ : state) {
    const auto storage = io::open_ros2_storage(f.dir / file);
    io::StoredMessage m;
    while (storage->next(&m)) beams += io::decode_laser_scan(m.data, file).scan.size();
    benchmark::DoNotOptimize(beams);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * f.scan_bytes));
  state.counters["scans"] = static_cast<double>(f.scans);
  state.counters["file_MB"] = static_cast<double>(std::filesystem::file_size(f.dir / file)) / 1e6;
}

void BM_read_mcap_zstd(benchmark::State& state) { read_scans(state, "zstd.mcap"); }
void BM_read_mcap_lz4(benchmark::State& state) { read_scans(state, "lz4.mcap"); }
void BM_read_mcap_uncompressed(benchmark::State& state) { read_scans(state, "none.mcap"); }
void BM_read_sqlite(benchmark::State& state) { read_scans(state, "run.db3"); }

BENCHMARK(BM_read_mcap_zstd)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_read_mcap_lz4)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_read_mcap_uncompressed)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_read_sqlite)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
