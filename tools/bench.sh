#!/usr/bin/env bash
# Runs the benchmarks and keeps their JSON in out/bench/. Usage: tools/bench.sh BUILD_DIR
set -euo pipefail
build=${1:-build}
mkdir -p out/bench
"$build/bench/bench_gicp" --benchmark_out=out/bench/gicp.json --benchmark_out_format=json
"$build/bench/bench_pipeline" > out/bench/pipeline.json
echo "benchmark results: out/bench/gicp.json, out/bench/pipeline.json"
