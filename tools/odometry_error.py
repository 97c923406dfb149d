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
import math
import sys

import numpy as np

from carmen_log import between, flaser_lines


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    odometry = [(t, o) for t, _, _, o in flaser_lines(sys.argv[1])]
    reference = {round(t, 4): laser for t, _, laser, _ in flaser_lines(sys.argv[2])}
    rows = []
    for (t0, o0), (t1, o1) in zip(odometry, odometry[1:]):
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
