#!/usr/bin/env bash
# Runs a1slam on the public CARMEN logs from the scans alone (their pose fields and ODOM lines
# ignored) and scores each run against the logs' corrected poses: tracking (bad consecutive
# pairs), APE (and after a Sim(2) alignment: the scale the estimate needs, and what is left),
# map consistency (`eval consistency`: mean distance of each point to the nearest
# point of a scan 30 s or more apart; the reference poses' measured the same way), run time. Usage: tools/carmen_table.sh BUILD_DIR OUT_DIR [LOG...] [-- RUN_ARGS...]
# (default logs: the six with valid timestamps in ../shared/data/carmen/).
set -euo pipefail
build=${1:?BUILD_DIR}; out=${2:?OUT_DIR}; shift 2
data=${A1SLAM_DATA:-$(dirname "$0")/../../shared/data/carmen}
logs=(); args=()
while (($#)); do [[ $1 == -- ]] && { shift; args=("$@"); break; }; logs+=("$1"); shift; done
((${#logs[@]})) || logs=(intel aces freiburg-079 fhw edmonton acapulco)
a1slam="$build/apps/a1slam"
printf '| log | scans | bad pairs | worst pair | APE (m) | scale; APE with it (m) | consistency (cm) | reference (cm) | run time (s) |\n|---|---|---|---|---|---|---|---|---|\n'
for name in "${logs[@]}"; do
  log="$data/$name-corrected.log.gz"
  dir="$out/$name"
  mkdir -p "$dir"
  start=$(date +%s.%N)
  "$a1slam" run "$log" -o "$dir" -q "${args[@]}" > "$dir/run.txt" 2>&1 || true
  seconds=$(echo "$(date +%s.%N) - $start" | bc)
  "$a1slam" eval tracking "$log" "$dir/trajectory.tum" --json > "$dir/tracking.json"
  "$a1slam" eval ape "$log" "$dir/trajectory.tum" --json > "$dir/ape.json"
  "$a1slam" eval ape "$log" "$dir/trajectory.tum" --align sim2 --json > "$dir/ape_sim2.json"
  "$a1slam" eval consistency "$log" "$dir/trajectory.tum" --json > "$dir/consistency.json"
  "$a1slam" eval consistency "$log" "$log" --json > "$dir/consistency_reference.json"
  python3 - "$name" "$dir" "$seconds" <<'PY'
import json, sys
name, d, seconds = sys.argv[1], sys.argv[2], float(sys.argv[3])
t = json.load(open(f"{d}/tracking.json")); a = json.load(open(f"{d}/ape.json"))
s = json.load(open(f"{d}/ape_sim2.json"))
c = json.load(open(f"{d}/consistency.json")); r = json.load(open(f"{d}/consistency_reference.json"))
cm = lambda j: f"{100 * j['distance_m']['mean']:.2f} ({100 * j['share']:.0f} %)"
w = t["worst"]
print(f"| {name} | {t['pairs'] + 1} | {100 * t['bad_share']:.1f} % ({t['bad']}) | "
      f"{w['translation_error_m']:.2f} m, {w['rotation_error_deg']:.1f}° at {w['t1']:.1f} s | "
      f"{a['translation_m']['rmse']:.2f} | {s['scale']:.4f}; {s['translation_m']['rmse']:.2f} | "
      f"{cm(c)} | {cm(r)} | {seconds:.1f} |")
PY
done
