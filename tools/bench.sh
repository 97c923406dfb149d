#!/usr/bin/env bash
# Runs the benchmarks and keeps their JSON in out/bench/. Usage: tools/bench.sh BUILD_DIR
set -euo pipefail
build=${1:-build}
mkdir -p out/bench
"$build/bench/bench_gicp" --benchmark_out=out/bench/gicp.json --benchmark_out_format=json
"$build/bench/bench_correlative" --benchmark_out=out/bench/correlative.json --benchmark_out_format=json
"$build/bench/bench_pipeline" > out/bench/pipeline.json
results="out/bench/gicp.json, out/bench/correlative.json, out/bench/pipeline.json"
if [ -x "$build/bench/bench_solver" ]; then  # built only when Ceres is installed (make bench-deps)
  "$build/bench/bench_solver" --benchmark_out=out/bench/solver.json --benchmark_out_format=json
  results="$results, out/bench/solver.json"
fi
echo "benchmark results: $results"
