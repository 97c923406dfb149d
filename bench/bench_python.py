#!/usr/bin/env python3
"""bench_python — what calling the pipeline from Python costs on top of the pipeline: each
add_scan of a simulated A1 walk (a1_1, 345 scans of 720 beams) timed around the call in
Python and, inside it, by the pipeline's own clock (ScanResult.seconds); once with the
reader's Scan objects, once building each scan from numpy arrays. Prints JSON.

    PYTHONPATH=build/python python3 bench/bench_python.py [--repeat 3]
"""
import argparse
import json
import statistics
import time

import a1slam


def run(sim, from_arrays):
    pipeline = a1slam.Pipeline(a1slam.Config())
    calls, inside = [], []
    for scan in sim.scans:
        if from_arrays:
            ranges, angles = scan.ranges, scan.angles
            start = time.perf_counter()
            result = pipeline.add_scan(ranges, scan.time, angles=angles, range_max=scan.range_max)
        else:
            start = time.perf_counter()
            result = pipeline.add_scan(scan)
        calls.append(time.perf_counter() - start)
        inside.append(result.seconds)
    return calls, inside


def summary(calls, inside):
    overhead = [c - i for c, i in zip(calls, inside)]
    return {
        "call_median_us": 1e6 * statistics.median(calls),
        "pipeline_median_us": 1e6 * statistics.median(inside),
        "overhead_median_us": 1e6 * statistics.median(overhead),
        "overhead_share_of_pipeline": sum(overhead) / sum(inside),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs of each kind; the median is kept")
    args = parser.parse_args()
    sim = a1slam.simulate("a1_1")
    out = {"scans": len(sim.scans)}
    for name, from_arrays in (("scan_objects", False), ("numpy_arrays", True)):
        runs = [summary(*run(sim, from_arrays)) for _ in range(args.repeat)]
        runs.sort(key=lambda r: r["overhead_share_of_pipeline"])
        out[name] = runs[len(runs) // 2]
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
