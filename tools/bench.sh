#!/usr/bin/env bash
# Runs the benchmarks and keeps their JSON in out/bench/. Usage: tools/bench.sh BUILD_DIR
set -euo pipefail
build=${1:-build}
mkdir -p out/bench
"$build/bench/bench_gicp" --benchmark_out=out/bench/gicp.json --benchmark_out_format=json
"$build/bench/bench_correlative" --benchmark_out=out/bench/correlative.json --benchmark_out_format=json
"$build/bench/bench_pipeline" > out/bench/pipeline.json
"$build/bench/bench_ros2_bag" --benchmark_out=out/bench/ros2_bag.json --benchmark_out_format=json
"$build/bench/bench_localization" --benchmark_out=out/bench/localization.json --benchmark_out_format=json
results="out/bench/gicp.json, out/bench/correlative.json, out/bench/pipeline.json, out/bench/ros2_bag.json, out/bench/localization.json"
if [ -x "$build/bench/bench_solver" ]; then  # built only when Ceres is installed (make bench-deps)
  "$build/bench/bench_solver" --benchmark_out=out/bench/solver.json --benchmark_out_format=json
  results="$results, out/bench/solver.json"
fi
if ls "$build"/python/a1slam*.so >/dev/null 2>&1; then  # the Python module, when built
  PYTHONPATH="$build/python" /usr/bin/python3 bench/bench_python.py > out/bench/python.json
  results="$results, out/bench/python.json"
fi
echo "benchmark results: $results"
