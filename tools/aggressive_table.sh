#!/usr/bin/env bash
# The aggressive 5 Hz presets from scans alone (no gyro): final APE of every preset and seed.
# Usage: tools/aggressive_table.sh BUILD_DIR OUT_DIR [SEEDS] [-- RUN_ARGS...]  (seeds default 1-5)
set -euo pipefail
build=${1:?BUILD_DIR}; out=${2:?OUT_DIR}; seeds=${3:-"1 2 3 4 5"}; shift $(($# < 3 ? $# : 3))
[[ ${1:-} == -- ]] && shift
a1slam="$build/apps/a1slam"
printf '| preset |'; for s in $seeds; do printf ' seed %s |' "$s"; done; echo
for preset in a1_1 a1_2 a1_3 a1_4; do
  row="| $preset |"
  for seed in $seeds; do
    dir="$out/$preset-$seed"
    "$a1slam" simulate --preset "$preset" --aggressive --rate 5 --seed "$seed" -o "$dir/sim" > /dev/null
    "$a1slam" run "$dir/sim/scans.log" -o "$dir/run" -q "$@" > /dev/null 2>&1 || true
    ape=$("$a1slam" eval ape "$dir/sim/ground_truth.tum" "$dir/run/trajectory.tum" --json |
          python3 -c 'import json,sys; print("%.3f" % json.load(sys.stdin)["translation_m"]["rmse"])')
    row="$row $ape |"
  done
  echo "$row"
done
