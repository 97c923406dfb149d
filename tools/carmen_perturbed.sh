#!/usr/bin/env bash
# How robust the CARMEN results are: tools/carmen_table.sh once per voxel size around the
# default (preprocess.voxel_size 0.036 ... 0.044 m), then per log the APE at each size, their
# median and worst, and the median share of bad pairs. A change is better when it holds
# across these, not at the default alone: a one-in-five failure shows here as a worst of
# metres. Usage: tools/carmen_perturbed.sh BUILD_DIR OUT_DIR [LOG...] [-- RUN_ARGS...]
set -euo pipefail
build=${1:?BUILD_DIR}; out=${2:?OUT_DIR}; shift 2
logs=(); args=()
while (($#)); do [[ $1 == -- ]] && { shift; args=("$@"); break; }; logs+=("$1"); shift; done
((${#logs[@]})) || logs=(intel aces freiburg-079 fhw edmonton acapulco)
sizes=(0.036 0.038 0.040 0.042 0.044)
mkdir -p "$out"
for size in "${sizes[@]}"; do
  "$(dirname "$0")/carmen_table.sh" "$build" "$out/voxel-$size" "${logs[@]}" -- \
    "${args[@]}" --set preprocess.voxel_size="$size" > "$out/voxel-$size.md"
done
python3 - "$out" "${sizes[*]}" "${logs[@]}" <<'PY'
import json, statistics, sys
out, sizes, logs = sys.argv[1], sys.argv[2].split(), sys.argv[3:]
print("| log | " + " | ".join(f"APE (m) at {s}" for s in sizes) +
      " | median APE | worst APE | median bad pairs |")
print("|---" * (len(sizes) + 4) + "|")
for name in logs:
    ape = [json.load(open(f"{out}/voxel-{s}/{name}/ape.json"))["translation_m"]["rmse"] for s in sizes]
    bad = [json.load(open(f"{out}/voxel-{s}/{name}/tracking.json"))["bad_share"] for s in sizes]
    print(f"| {name} | " + " | ".join(f"{a:.2f}" for a in ape) +
          f" | {statistics.median(ape):.2f} | {max(ape):.2f} | {100 * statistics.median(bad):.1f} % |")
PY
