#!/usr/bin/env python3
"""Cross-check our TOPP-RA durations against the `toppra` package (hungpham2511/toppra).

Reads the JSON that `cargo run -p motion-planning --example toppra_export -- OUT.json` writes,
rebuilds each path as toppra's SplineInterpolator (scipy's natural cubic spline through the
same waypoints at the same knots), times it under the same joint velocity and acceleration
limits on the same uniform grid (toppra's default interpolation discretisation, seidel solver,
constant path acceleration per stage, rest at both ends), and prints both durations and their
ratio. Exits 1 if any ratio is off by more than the tolerance (default 1 %).

    python3 tools/toppra_check.py OUT.json [--tolerance 0.01]
"""

import argparse
import json
import sys
import time
from importlib.metadata import version

import numpy as np
import toppra as ta
import toppra.algorithm as algo
import toppra.constraint as constraint


def toppra_duration(rec):
    knots = np.array(rec["knots"])
    waypoints = np.array(rec["waypoints"])
    path = ta.SplineInterpolator(knots, waypoints, bc_type="natural")
    v = np.array(rec["velocity"])
    a = np.array(rec["acceleration"])
    vel = constraint.JointVelocityConstraint(np.stack([-v, v], axis=1))
    acc = constraint.JointAccelerationConstraint(np.stack([-a, a], axis=1))
    grid = np.linspace(knots[0], knots[-1], rec["stages"] + 1)
    instance = algo.TOPPRA(
        [vel, acc],
        path,
        gridpoints=grid,
        solver_wrapper="seidel",
        parametrizer="ParametrizeConstAccel",
    )
    started = time.perf_counter()
    traj = instance.compute_trajectory(0.0, 0.0)
    elapsed = time.perf_counter() - started
    if traj is None:
        raise RuntimeError(f"toppra could not parameterise {rec['name']!r}")
    return traj.duration, elapsed


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths")
    parser.add_argument("--tolerance", type=float, default=0.01)
    args = parser.parse_args()
    with open(args.paths) as f:
        records = json.load(f)
    print(f"toppra {version('toppra')}, numpy {np.__version__}")
    print(f"{'path':38} {'stages':>6} {'ours (s)':>10} {'toppra (s)':>10} {'ratio':>9} {'ours µs':>8} {'toppra ms':>9}")
    worst = 0.0
    for rec in records:
        theirs, elapsed = toppra_duration(rec)
        ratio = rec["duration"] / theirs
        worst = max(worst, abs(ratio - 1.0))
        print(
            f"{rec['name']:38} {rec['stages']:>6} {rec['duration']:>10.6f} {theirs:>10.6f} "
            f"{ratio:>9.6f} {rec['micros']:>8.0f} {elapsed * 1e3:>9.1f}"
        )
    print(f"largest |ratio - 1| = {worst:.2e} (tolerance {args.tolerance})")
    sys.exit(0 if worst <= args.tolerance else 1)


if __name__ == "__main__":
    main()
