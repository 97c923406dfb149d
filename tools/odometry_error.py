#!/usr/bin/python3
"""How far a CARMEN log's odometry errs per scan step, against the corrected log's poses.

Usage: tools/odometry_error.py ODOMETRY_LOG CORRECTED_LOG
  e.g. tools/odometry_error.py ../shared/data/carmen/intel-rawodom.log.gz \\
           ../shared/data/carmen/intel-corrected.log.gz

For every pair of consecutive FLASER lines found in both logs (by timestamp), the odometry
fields' relative motion is compared with the corrected laser poses': translation and rotation
error (median, 90th percentile, max), the share beyond 0.1 m or 2 deg, and the error as a share
of the step. This is what motion.odometry_search_* must cover.
"""
import gzip
import math
import sys

import numpy as np


def flaser_poses(path):
    """(timestamp, laser pose, odometry pose) of each FLASER line."""
    rows = []
    with gzip.open(path, "rt") if path.endswith(".gz") else open(path) as f:
        for line in f:
            fields = line.split()
            if not fields or fields[0] != "FLASER":
                continue
            rest = fields[2 + int(fields[1]):]
            rows.append((float(rest[6]), [float(x) for x in rest[0:3]],
                         [float(x) for x in rest[3:6]]))
    return rows


def between(a, b):
    """Relative pose a^-1 b of (x, y, theta)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    c, s = math.cos(a[2]), math.sin(a[2])
    turn = math.atan2(math.sin(b[2] - a[2]), math.cos(b[2] - a[2]))
    return [c * dx + s * dy, -s * dx + c * dy, turn]


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    odometry = flaser_poses(sys.argv[1])
    reference = {round(t, 4): laser for t, laser, _ in flaser_poses(sys.argv[2])}
    rows = []
    for (t0, _, o0), (t1, _, o1) in zip(odometry, odometry[1:]):
        r0, r1 = reference.get(round(t0, 4)), reference.get(round(t1, 4))
        if r0 is None or r1 is None:
            continue
        measured, true = between(o0, o1), between(r0, r1)
        error = between(measured, true)
        rows.append((math.hypot(error[0], error[1]), abs(math.degrees(error[2])),
                     math.hypot(true[0], true[1]), abs(math.degrees(true[2]))))
    if not rows:
        sys.exit("no consecutive scans of the odometry log found in the corrected log")
    e = np.array(rows)

    def spread(column, unit):
        return (f"median {np.median(column):.3f}{unit}, 90 % {np.percentile(column, 90):.3f}"
                f"{unit}, max {column.max():.3f}{unit}")

    print(f"{len(e)} steps (median {np.median(e[:, 2]):.2f} m, {np.median(e[:, 3]):.1f} deg; "
          f"max {e[:, 2].max():.2f} m, {e[:, 3].max():.1f} deg)")
    print("translation error:", spread(e[:, 0], " m"))
    print("rotation error:   ", spread(e[:, 1], " deg"))
    print(f"beyond 0.1 m or 2 deg: {100 * np.mean((e[:, 0] > 0.1) | (e[:, 1] > 2)):.1f} %")
    print("translation error per distance:", spread(e[:, 0] / np.maximum(e[:, 2], 0.05), ""))
    print("rotation error per turn:       ", spread(e[:, 1] / np.maximum(e[:, 3], 1.0), ""))


if __name__ == "__main__":
    main()
