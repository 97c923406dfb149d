#!/usr/bin/env bash
# The main job on built-in data: simulate an A1 run, run SLAM on it, score it against the
# ground truth, and say where everything is. Usage: tools/demo.sh BUILD_DIR [OUT_DIR]
set -euo pipefail
build=${1:-build}
out=${2:-out/demo}
a1slam="$build/apps/a1slam"
rm -rf "$out"
mkdir -p "$out"
echo "== simulating the A1 preset a1_1 (34.5 s at 0.15 m/s in the 5 m motion-capture room)"
"$a1slam" simulate --preset a1_1 -o "$out/sim"
echo "== running SLAM"
"$a1slam" run "$out/sim/scans.log" -o "$out/run" --ground-truth "$out/sim/ground_truth.tum"
echo "== error against ground truth (final trajectory, then online poses)"
"$a1slam" eval ape "$out/sim/ground_truth.tum" "$out/run/trajectory.tum"
"$a1slam" eval ape "$out/sim/ground_truth.tum" "$out/run/online.tum" | sed -n 2p
echo "== outputs"
echo "simulated log and ground truth: $out/sim/"
echo "SLAM results:                   $out/run/ (trajectory.tum, online.tum, graph.g2o, stats.json)"
echo "map:                            $out/run/map.png (map_server: map.pgm + map.yaml)"
echo "report to open in a browser:    $out/run/report.html"
