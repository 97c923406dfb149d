#!/usr/bin/env python3
"""Runs a simulated A1 walk (or any log a1slam reads) through the pipeline, prints its error
against the ground truth and plots both trajectories with matplotlib when it is installed.

    PYTHONPATH=build/python python3 examples/python/run_simulated.py [--preset a1_1]
        [--log sim/scans.log --ground-truth sim/ground_truth.tum] [--plot trajectory.png]
"""
import argparse

import numpy as np

import a1slam


def aligned(trajectory, alignment):
    """The trajectory moved by the APE alignment (x, y, theta), onto the reference."""
    x, y, theta = alignment
    c, s = np.cos(theta), np.sin(theta)
    out = trajectory.copy()
    out[:, 1] = x + c * trajectory[:, 1] - s * trajectory[:, 2]
    out[:, 2] = y + s * trajectory[:, 1] + c * trajectory[:, 2]
    out[:, 3] = trajectory[:, 3] + theta
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="a1_1", help="simulator preset (a1_1 .. a1_4, office_loop)")
    parser.add_argument("--log", help="a CARMEN log or ROS bag instead of the simulator")
    parser.add_argument("--ground-truth", help="TUM reference for --log")
    parser.add_argument("--plot", default="trajectory.png", help="where to save the plot")
    args = parser.parse_args()

    pipeline = a1slam.Pipeline(a1slam.Config())
    if args.log:
        for record in a1slam.LogReader(args.log):
            pipeline.add_scan(record.scan, record.odometry)
        truth = a1slam.read_tum(args.ground_truth) if args.ground_truth else None
    else:
        sim = a1slam.simulate(args.preset)
        for scan in sim.scans:
            pipeline.add_scan(scan)
        truth = sim.ground_truth
    pipeline.optimize_all()
    estimate = pipeline.trajectory()
    stats = pipeline.stats()
    print(f"{stats['scans']['used']} scans, {stats['scans']['keyframes']} keyframes")
    if truth is not None:
        ape = a1slam.eval.ape(truth, estimate)
        print(f"APE {ape['translation']['rmse']:.4f} m, {ape['rotation']['rmse']:.3f} deg (rmse)")
        estimate = aligned(estimate, ape["alignment"])

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed (apt-get install python3-matplotlib): no plot")
        return
    fig, ax = plt.subplots(figsize=(6, 6))
    if truth is not None:
        ax.plot(truth[:, 1], truth[:, 2], label="ground truth", lw=3, alpha=0.5)
    ax.plot(estimate[:, 1], estimate[:, 2], label="a1slam (aligned)")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend()
    fig.savefig(args.plot, dpi=120)
    print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
