#!/usr/bin/python3
"""Which way a trajectory turns a building's walls, stretch by stretch.

Most buildings' walls run in two directions at right angles. Laid out by a trajectory, the
scans of each stretch of time show their walls' direction (modulo 90 degrees, the mean of
four times each local surface's angle); where a trajectory's heading drifts, its later
stretches' walls turn by as much against its earlier ones, while the building's do not. So
a drift of heading can be told without ground truth, and of two estimates (ours and a
reference's) the one whose stretches agree is the one that kept its heading. Meaningless in
a building whose walls do not run at right angles.

Usage: tools/wall_directions.py LOG TRAJECTORY EDGES
LOG: a CARMEN log; TRAJECTORY: a run's trajectory.tum, or `reference` for the log's own
FLASER poses; EDGES: comma-separated times (s) splitting the log into stretches.
Prints each stretch's wall direction (deg, modulo 90), its strength (0..1: 1 when every
surface runs one of two ways at right angles) and how many surface pieces it has.
Standard library only.
"""
import argparse
import bisect
import math

from carmen_log import flaser_lines, read_tum, scan_points

MAX_RANGE = 20.0  # m: farther beams are too far apart to say which way their surface runs
MAX_GAP = 0.3  # m: beams further apart than this along a scan are not one surface
MIN_GAP = 0.02  # m: nearer ones say nothing of its direction


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("log")
    parser.add_argument("trajectory")
    parser.add_argument("edges")
    args = parser.parse_args()
    edges = sorted(float(e) for e in args.edges.split(","))
    scans = list(flaser_lines(args.log))
    poses = ({round(t, 2): pose for t, _, pose, _ in scans} if args.trajectory == "reference"
             else read_tum(args.trajectory))
    sums = {}  # stretch -> [sum of cos 4a, sum of sin 4a, count]
    for t, ranges, _, _ in scans:
        pose = poses.get(round(t, 2))
        if pose is None:
            continue
        points = scan_points(ranges, MAX_RANGE)
        total = sums.setdefault(bisect.bisect_right(edges, t), [0.0, 0.0, 0])
        for (ax, ay), (bx, by) in zip(points, points[1:]):
            gap = math.hypot(bx - ax, by - ay)
            if MIN_GAP < gap < MAX_GAP:
                angle = 4.0 * (math.atan2(by - ay, bx - ax) + pose[2])
                total[0] += math.cos(angle)
                total[1] += math.sin(angle)
                total[2] += 1
    bounds = [-math.inf] + edges + [math.inf]
    for stretch in sorted(sums):
        c, s, n = sums[stretch]
        span = f"{bounds[stretch]:g} to {bounds[stretch + 1]:g} s"
        if n == 0:
            print(f"{span}: no surface pieces")
            continue
        print(f"{span}: walls at {math.degrees(math.atan2(s, c)) / 4.0:6.2f} deg "
              f"(strength {math.hypot(c, s) / n:.2f}, {n} pieces)")


if __name__ == "__main__":
    main()
