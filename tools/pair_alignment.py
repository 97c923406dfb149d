#!/usr/bin/python3
"""Which relative pose lays a bad pair's two scans closer: ours or the reference's.

`a1slam eval tracking` counts a consecutive pair as bad when its relative motion differs from
the reference's by more than 0.1 m or 2 degrees. On these logs the reference is GMapping's
estimate, not ground truth: where the scans barely constrain the motion (a corridor, an open
hall, a scan seeing little of the last), it is an estimate too. For every bad pair this lays
the later scan on the earlier one with each relative pose and measures how close its points
fall to the earlier scan's (the mean distance to the nearest point, each capped at 0.3 m, and
the share within 0.05 m). Our registrations minimise much the same distance, so our pose lays
most pairs closer, good or bad: what tells is the share among the bad pairs against the share
among all (printed last). Well below it, the bad pairs are mostly ours; about it, the two
estimates differ there by what the scans cannot tell.

Usage: tools/pair_alignment.py LOG TRAJECTORY [--max-translation M] [--max-rotation-deg D]
LOG: a CARMEN log whose FLASER poses are the reference; TRAJECTORY: a run's trajectory.tum.
Standard library only.
"""
import argparse
import math
from collections import defaultdict

from carmen_log import between, flaser_lines, read_tum, scan_points

CAP = 0.3  # m: a point further than this from the other scan counts as this far
CLOSE = 0.05  # m: a point this close matches
MAX_RANGE = 40.0  # m: beyond it (and at the logs' 80 m "no return") a beam is left out


def closeness(target, source, relative):
    """Mean capped nearest distance and share within CLOSE of `source` laid by `relative`."""
    grid = defaultdict(list)
    for p in target:
        grid[(math.floor(p[0] / CAP), math.floor(p[1] / CAP))].append(p)
    c, s = math.cos(relative[2]), math.sin(relative[2])
    total = close = 0.0
    for px, py in source:
        x, y = relative[0] + c * px - s * py, relative[1] + s * px + c * py
        cx, cy = math.floor(x / CAP), math.floor(y / CAP)
        d = CAP
        for i in (-1, 0, 1):
            for j in (-1, 0, 1):
                for qx, qy in grid.get((cx + i, cy + j), ()):
                    d = min(d, math.hypot(x - qx, y - qy))
        total += d
        close += d < CLOSE
    return total / len(source), close / len(source)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("log")
    parser.add_argument("trajectory")
    parser.add_argument("--max-translation", type=float, default=0.1)
    parser.add_argument("--max-rotation-deg", type=float, default=2.0)
    args = parser.parse_args()
    # {time: (ranges, reference pose)}, times as a1slam's reader has them
    scans = {round(t, 2): (ranges, laser) for t, ranges, laser, _ in flaser_lines(args.log)}
    estimate = read_tum(args.trajectory)
    times = sorted(t for t in estimate if t in scans)
    pairs = {"bad": [0, 0], "all": [0, 0]}  # [pairs, laid closer by ours]
    print("t1 -> t2 (s) | error (m, deg) | reference: mean (m), share | ours: mean (m), share")
    for t1, t2 in zip(times, times[1:]):
        target = scan_points(scans[t1][0], MAX_RANGE)
        source = scan_points(scans[t2][0], MAX_RANGE)
        if not target or not source:
            continue
        ref = between(scans[t1][1], scans[t2][1])
        ours = between(estimate[t1], estimate[t2])
        r, o = closeness(target, source, ref), closeness(target, source, ours)
        kinds = ["all"]
        moved = math.hypot(ours[0] - ref[0], ours[1] - ref[1])
        turned = abs(math.degrees(math.remainder(ours[2] - ref[2], 2 * math.pi)))
        if moved > args.max_translation or turned > args.max_rotation_deg:
            kinds.append("bad")
            print(f"{t1:.2f} -> {t2:.2f} | {moved:.3f}, {turned:.2f} | {r[0]:.4f}, {r[1]:.2f} | "
                  f"{o[0]:.4f}, {o[1]:.2f}{'  ours closer' if o[0] < r[0] else ''}")
        for kind in kinds:
            pairs[kind][0] += 1
            pairs[kind][1] += o[0] < r[0]
    share = {k: 100.0 * closer / max(n, 1) for k, (n, closer) in pairs.items()}
    print(f"laid closer by our pose: {pairs['bad'][1]} of {pairs['bad'][0]} bad pairs "
          f"({share['bad']:.0f} %), {pairs['all'][1]} of {pairs['all'][0]} pairs ({share['all']:.0f} %)")


if __name__ == "__main__":
    main()
