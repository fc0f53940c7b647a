#!/usr/bin/env python3
"""Planning time: OMPL's RRTConnect against our RRT-Connect, side by side in one run, on one
collision checker.

Both planners check states and motions through `libplan_checker.so` (the `plan_checker`
example of `drivers/planning`): OMPL through a StateValidityChecker and a MotionValidator
written here (ctypes), ours through the same library's `bt_plan_solve`, which runs
`motion_planning::plan` in this process. A motion is valid when our certified edge check
(`motion_planning::edge_free`) passes at the problem's resolution; every state check of
either planner is counted and timed by the same wrapper inside the library. Per problem of a
`bt-plan-problems-v1` file and per seed 0..N-1 (interleaved: OMPL, then ours, seed by seed), it
measures the search alone and the search followed by smoothing (OMPL's
`PathSimplifier.simplifyMax` against our 200 shortcuts), and prints medians, p95s and the
ratios ours/OMPL. Every path of both is re-checked segment by segment, outside the timing.

This script installs nothing. Set-up (docs/benchmarks.md, "Planning against OMPL"):

    python3 -m venv /tmp/ompl-venv && /tmp/ompl-venv/bin/pip install ompl==2.0.1
    cargo build --release -p motion-planning --example plan_checker
    /tmp/ompl-venv/bin/python drivers/planning/bench/ompl_compare.py --seeds 50

Options: --lib PATH (default: target/release/examples/libplan_checker.so, or
$CARGO_TARGET_DIR's), --problems FILE (default: problems.json beside this script),
--timeout S (OMPL's time budget per solve, default 30), --only NAME (repeatable),
--json OUT (every sample).
"""

import argparse
import ctypes
import json
import math
import os
import platform
import statistics
import sys
import time
from importlib.metadata import version
from pathlib import Path

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

HERE = Path(__file__).resolve().parent
D6 = ctypes.c_double * 6
ABI_VERSION = 1


class Counters(ctypes.Structure):
    _fields_ = [
        ("state_checks", ctypes.c_uint64),
        ("state_calls", ctypes.c_uint64),
        ("motion_calls", ctypes.c_uint64),
        ("check_nanos", ctypes.c_uint64),
    ]


class Result(ctypes.Structure):
    _fields_ = [
        ("iterations", ctypes.c_uint64),
        ("nodes", ctypes.c_uint64),
        ("search_checks", ctypes.c_uint64),
        ("smooth_checks", ctypes.c_uint64),
        ("raw_waypoints", ctypes.c_uint64),
        ("path_waypoints", ctypes.c_uint64),
        ("raw_length", ctypes.c_double),
        ("path_length", ctypes.c_double),
        ("search_seconds", ctypes.c_double),
        ("smooth_seconds", ctypes.c_double),
        ("search_check_seconds", ctypes.c_double),
        ("smooth_check_seconds", ctypes.c_double),
    ]


def open_library(path):
    lib = ctypes.CDLL(str(path))
    h, p, i32, u64 = ctypes.c_void_p, ctypes.POINTER, ctypes.c_int32, ctypes.c_uint64
    sig = {
        "bt_plan_abi_version": ([], ctypes.c_uint32),
        "bt_plan_count": ([ctypes.c_char_p, p(u64)], i32),
        "bt_plan_load": ([ctypes.c_char_p, u64, p(h)], i32),
        "bt_plan_free": ([h], None),
        "bt_plan_name": ([h, ctypes.c_char_p, u64], ctypes.c_int64),
        "bt_plan_arm": ([h], i32),
        "bt_plan_start": ([h, D6], i32),
        "bt_plan_goal": ([h, D6], i32),
        "bt_plan_limits": ([h, D6, D6], i32),
        "bt_plan_params": ([h, p(ctypes.c_double), p(ctypes.c_double), p(u64), p(u64)], i32),
        "bt_plan_is_state_valid": ([h, D6], i32),
        "bt_plan_is_motion_valid": ([h, D6, D6], i32),
        "bt_plan_counters": ([h, p(Counters)], i32),
        "bt_plan_reset_counters": ([h], i32),
        "bt_plan_solve": ([h, u64, u64, p(Result), p(ctypes.c_double), u64], i32),
        "bt_plan_noop_state": ([h, D6], i32),
        "bt_plan_noop_motion": ([h, D6, D6], i32),
        "bt_plan_last_error": ([ctypes.c_char_p, u64], ctypes.c_int64),
    }
    for name, (args, res) in sig.items():
        f = getattr(lib, name)
        f.argtypes, f.restype = args, res
    if lib.bt_plan_abi_version() != ABI_VERSION:
        sys.exit(f"{path}: ABI version {lib.bt_plan_abi_version()}, expected {ABI_VERSION}")
    return lib


class Problem:
    """One loaded problem of the file (a handle of the library)."""

    def __init__(self, lib, path, index):
        self.lib = lib
        self.h = ctypes.c_void_p()
        self.ok(lib.bt_plan_load(str(path).encode(), index, ctypes.byref(self.h)))
        buf = ctypes.create_string_buffer(256)
        lib.bt_plan_name(self.h, buf, 256)
        self.name = buf.value.decode()
        self.start, self.goal, self.lower, self.upper = D6(), D6(), D6(), D6()
        self.ok(lib.bt_plan_start(self.h, self.start))
        self.ok(lib.bt_plan_goal(self.h, self.goal))
        self.ok(lib.bt_plan_limits(self.h, self.lower, self.upper))
        step, res = ctypes.c_double(), ctypes.c_double()
        iters, attempts = ctypes.c_uint64(), ctypes.c_uint64()
        self.ok(lib.bt_plan_params(self.h, step, res, iters, attempts))
        self.step, self.resolution = step.value, res.value
        self.max_iterations, self.shortcut_attempts = iters.value, attempts.value

    def ok(self, rc):
        if rc < 0:
            buf = ctypes.create_string_buffer(2048)
            self.lib.bt_plan_last_error(buf, 2048)
            raise RuntimeError(f"plan_checker error {rc}: {buf.value.decode()}")
        return rc

    def counters(self):
        c = Counters()
        self.ok(self.lib.bt_plan_counters(self.h, ctypes.byref(c)))
        return c

    def reset(self):
        self.ok(self.lib.bt_plan_reset_counters(self.h))

    def motion_valid(self, a, b):
        return self.ok(self.lib.bt_plan_is_motion_valid(self.h, D6(*a), D6(*b))) == 1

    def state_valid(self, q):
        return self.ok(self.lib.bt_plan_is_state_valid(self.h, D6(*q))) == 1

    def path_check(self, states):
        """The verdict: "certified" when every segment passes the motion check on its own; else "dense"
        when the failing segments' states are free at resolution/64 (a sub-segment of a
        certified edge need not certify on its own grid); else "colliding"."""
        verdict = "certified"
        for a, b in zip(states, states[1:]):
            if self.motion_valid(a, b):
                continue
            verdict = "dense"
            n = max(1, math.ceil(max(abs(y - x) for x, y in zip(a, b)) * 64 / self.resolution))
            if not all(
                self.state_valid([x + (y - x) * k / n for x, y in zip(a, b)]) for k in range(n + 1)
            ):
                verdict = "colliding"
                break
        self.reset()
        return verdict

    def free(self):
        self.lib.bt_plan_free(self.h)


# --- OMPL's side: the checker and the motion validator call the library ----------------------


class StateChecker(ob.StateValidityChecker):
    def __init__(self, si, fn, h):
        super().__init__(si)
        self.fn, self.h, self.q, self.error = fn, h, D6(), None

    def isValid(self, s):
        q = self.q
        q[0], q[1], q[2], q[3], q[4], q[5] = s[0], s[1], s[2], s[3], s[4], s[5]
        r = self.fn(self.h, q)
        if r < 0:
            self.error = r
        return r == 1


class MotionChecker(ob.MotionValidator):
    def __init__(self, si, fn, h):
        super().__init__(si)
        self.fn, self.h, self.a, self.b, self.error = fn, h, D6(), D6(), None

    def checkMotion(self, s1, s2):
        a, b = self.a, self.b
        a[0], a[1], a[2], a[3], a[4], a[5] = s1[0], s1[1], s1[2], s1[3], s1[4], s1[5]
        b[0], b[1], b[2], b[3], b[4], b[5] = s2[0], s2[1], s2[2], s2[3], s2[4], s2[5]
        r = self.fn(self.h, a, b)
        if r < 0:
            self.error = r
        return r == 1


def space_information(problem, state_fn, motion_fn):
    space = ob.RealVectorStateSpace(6)
    bounds = ob.RealVectorBounds(6)
    for i in range(6):
        bounds.setLow(i, problem.lower[i])
        bounds.setHigh(i, problem.upper[i])
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    checker = StateChecker(si, state_fn, problem.h)
    motion = MotionChecker(si, motion_fn, problem.h)
    si.setStateValidityChecker(checker)
    si.setMotionValidator(motion)
    si.setup()
    # Python must keep the space and the subclasses alive as long as OMPL uses them.
    return si, (space, bounds, checker, motion)


def state(si, q):
    s = si.allocState()
    for i in range(6):
        s[i] = q[i]
    return s


def set_seed(seed):
    # OMPL ignores seed 0, and complains (harmlessly: it re-seeds its seed generator all the
    # same) when RNGs already exist; the run checks the reproducibility itself.
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(seed + 1)
    ou.setLogLevel(level)


def ompl_run(problem, si, keep, seed, timeout):
    set_seed(seed)
    ss = og.SimpleSetup(si)
    ss.setStartAndGoalStates(state(si, problem.start), state(si, problem.goal))
    planner = og.RRTConnect(si)
    planner.setRange(problem.step)
    ss.setPlanner(planner)
    simplifier = og.PathSimplifier(si)
    ss.setup()
    problem.reset()
    t = time.perf_counter()
    # A termination condition, not a float: `solve(t)` with t >= 1 s polls the time limit on
    # a thread of its own, which cost 1-2.6 ms per solve here (docs/benchmarks.md).
    status = ss.solve(ob.timedPlannerTerminationCondition(timeout))
    search = time.perf_counter() - t
    c = problem.counters()
    for obj in keep[2:]:
        if obj.error is not None:
            raise RuntimeError(f"the checker returned {obj.error} inside OMPL")
    out = {
        "found": bool(ss.haveExactSolutionPath()),
        "status": str(status),
        "search_s": search,
        "search_checks": c.state_checks,
        "search_check_s": c.check_nanos * 1e-9,
        "state_calls": c.state_calls,
        "motion_calls": c.motion_calls,
    }
    if not out["found"]:
        return out
    path = ss.getSolutionPath()
    raw = [[s[i] for i in range(6)] for s in path.getStates()]
    out["raw_waypoints"], out["raw_length"] = len(raw), path.length()
    out["raw_check"] = problem.path_check(raw)
    t = time.perf_counter()
    simplifier.simplifyMax(path)
    out["smooth_s"] = time.perf_counter() - t
    c = problem.counters()
    out["smooth_checks"], out["smooth_check_s"] = c.state_checks, c.check_nanos * 1e-9
    smoothed = [[s[i] for i in range(6)] for s in path.getStates()]
    out["path_waypoints"], out["path_length"] = len(smoothed), path.length()
    out["path_check"] = problem.path_check(smoothed)
    out["raw"] = raw
    return out


def ours_run(problem, seed):
    cap = 4096
    buf = (ctypes.c_double * (6 * cap))()
    r = Result()
    problem.reset()
    rc = problem.ok(
        problem.lib.bt_plan_solve(
            problem.h, seed, problem.shortcut_attempts, ctypes.byref(r), buf, cap
        )
    )
    c = problem.counters()
    out = {
        "found": rc == 0,
        "search_s": r.search_seconds,
        "search_checks": r.search_checks,
        "search_check_s": r.search_check_seconds,
        "iterations": r.iterations,
        "nodes": r.nodes,
    }
    if rc != 0:
        return out
    assert c.state_checks == r.search_checks + r.smooth_checks
    path = [list(buf[6 * k : 6 * k + 6]) for k in range(r.path_waypoints)]
    out.update(
        smooth_s=r.smooth_seconds,
        smooth_checks=r.smooth_checks,
        smooth_check_s=r.smooth_check_seconds,
        raw_waypoints=r.raw_waypoints,
        raw_length=r.raw_length,
        path_waypoints=r.path_waypoints,
        path_length=r.path_length,
        path_check=problem.path_check(path),
    )
    return out


# --- The binding's own cost ---------------------------------------------------------------


def per_call(f, n):
    t = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - t) / n


def binding_overhead(lib, problem, n=20000):
    """Per-call cost (s) of: a ctypes call alone; OMPL calling our Python checker (one state,
    one motion) that makes a ctypes call checking nothing; and, as the baseline, OMPL's own C++
    checker that says yes to everything (each called from a Python loop)."""
    q = D6(*problem.start)
    ctypes_only = per_call(lambda: lib.bt_plan_noop_state(problem.h, q), n)
    si, keep = space_information(problem, lib.bt_plan_noop_state, lib.bt_plan_noop_motion)
    s1, s2 = state(si, problem.start), state(si, problem.goal)
    via_state = per_call(lambda: si.isValid(s1), n)
    via_motion = per_call(lambda: si.checkMotion(s1, s2), n)
    space = ob.RealVectorStateSpace(6)
    space.setBounds(keep[1])
    si_cpp = ob.SpaceInformation(space)
    si_cpp.setStateValidityChecker(ob.AllValidStateValidityChecker(si_cpp))
    si_cpp.setup()
    s3 = state(si_cpp, problem.start)
    baseline = per_call(lambda: si_cpp.isValid(s3), n)
    return {
        "ctypes_call_s": ctypes_only,
        "ompl_state_callback_s": via_state,
        "ompl_motion_callback_s": via_motion,
        "ompl_cpp_checker_s": baseline,
    }


# --- Figures -----------------------------------------------------------------------------


def pick(values, p):
    v = sorted(values)
    return v[round((len(v) - 1) * p)]


def summary(runs, key):
    vals = [r[key] for r in runs if r["found"] and key in r]
    if not vals:
        return None
    return {"median": pick(vals, 0.5), "p95": pick(vals, 0.95), "mean": statistics.fmean(vals)}


def default_library():
    roots = [os.environ.get("CARGO_TARGET_DIR"), HERE.parents[2] / "target"]
    for root in roots:
        if root:
            p = Path(root) / "release" / "examples" / "libplan_checker.so"
            if p.exists():
                return p
    sys.exit(
        "libplan_checker.so not found: cargo build --release -p motion-planning "
        "--example plan_checker (or pass --lib)"
    )


def machine():
    model = next(
        (l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")),
        platform.processor(),
    )
    return f"{os.cpu_count()} CPUs ({model}), load average {os.getloadavg()[0]:.2f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lib", type=Path)
    ap.add_argument("--problems", type=Path, default=HERE / "problems.json")
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--timeout", type=float, default=30.0)
    ap.add_argument("--only", action="append", default=[])
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()

    lib = open_library(args.lib or default_library())
    ou.setLogLevel(ou.LOG_WARN)
    count = ctypes.c_uint64()
    if lib.bt_plan_count(str(args.problems).encode(), ctypes.byref(count)) != 0:
        buf = ctypes.create_string_buffer(2048)
        lib.bt_plan_last_error(buf, 2048)
        sys.exit(buf.value.decode())
    print(
        f"ompl {version('ompl')}, Python {platform.python_version()}; {machine()}; "
        f"{args.problems.name}, seeds 0..{args.seeds - 1}, OMPL timeout {args.timeout} s"
    )
    record = {"ompl": version("ompl"), "machine": machine(), "problems": {}}
    rows = []
    for index in range(count.value):
        problem = Problem(lib, args.problems, index)
        if args.only and problem.name not in args.only:
            problem.free()
            continue
        for which, q in (("start", problem.start), ("goal", problem.goal)):
            if problem.ok(lib.bt_plan_is_state_valid(problem.h, q)) != 1:
                sys.exit(f"{problem.name}: the {which} is not valid")
        problem.reset()
        si, keep = space_information(
            problem, lib.bt_plan_is_state_valid, lib.bt_plan_is_motion_valid
        )
        # Reproducibility: the same OMPL seed twice gives the same raw path.
        a = ompl_run(problem, si, keep, 0, args.timeout)
        b = ompl_run(problem, si, keep, 0, args.timeout)
        reproducible = a.get("raw") == b.get("raw")
        ompl, ours = [], []
        for seed in range(args.seeds):
            o = ompl_run(problem, si, keep, seed, args.timeout)
            o.pop("raw", None)
            ompl.append(o)
            ours.append(ours_run(problem, seed))
        overhead = binding_overhead(lib, problem)
        record["problems"][problem.name] = {
            "step": problem.step,
            "resolution": problem.resolution,
            "ompl_reproducible": reproducible,
            "ompl": ompl,
            "ours": ours,
            "binding": overhead,
        }
        rows.append((problem.name, ompl, ours, overhead, reproducible))
        def verdicts(runs, key):
            counts = {}
            for r in runs:
                if key in r:
                    counts[r[key]] = counts.get(r[key], 0) + 1
            return ", ".join(f"{n} {v}" for v, n in sorted(counts.items()))

        failed = (sum(not r["found"] for r in ompl), sum(not r["found"] for r in ours))
        print(
            f"  {problem.name}: step {problem.step} rad, resolution {problem.resolution} rad; "
            f"not found OMPL {failed[0]}, ours {failed[1]}; OMPL reproducible per seed: "
            f"{reproducible}; paths re-checked: OMPL raw {verdicts(ompl, 'raw_check')}, "
            f"simplified {verdicts(ompl, 'path_check')}; ours smoothed "
            f"{verdicts(ours, 'path_check')}",
            flush=True,
        )
        problem.free()

    ms = lambda v: f"{v * 1e3:.1f}"
    print()
    print("Search alone (OMPL RRTConnect.solve vs our plan() with no shortcuts), ms:")
    print(
        f"{'problem':24} {'OMPL med':>9} {'p95':>8} {'ours med':>9} {'p95':>8} "
        f"{'ratio med':>9} {'p95':>6} {'checks OMPL':>11} {'ours':>7} {'in checker OMPL':>15} {'ours':>6}"
    )
    for name, ompl, ours, _, _ in rows:
        so, su = summary(ompl, "search_s"), summary(ours, "search_s")
        co, cu = summary(ompl, "search_checks"), summary(ours, "search_checks")
        ko, ku = summary(ompl, "search_check_s"), summary(ours, "search_check_s")
        print(
            f"{name:24} {ms(so['median']):>9} {ms(so['p95']):>8} {ms(su['median']):>9} "
            f"{ms(su['p95']):>8} {su['median'] / so['median']:>9.2f} {su['p95'] / so['p95']:>6.2f} "
            f"{co['mean']:>11.0f} {cu['mean']:>7.0f} "
            f"{100 * ko['mean'] / so['mean']:>14.0f}% {100 * ku['mean'] / su['mean']:>5.0f}%"
        )
    print()
    print("Search + smoothing (OMPL + PathSimplifier.simplifyMax vs ours + shortcuts), ms:")
    print(
        f"{'problem':24} {'OMPL med':>9} {'p95':>8} {'ours med':>9} {'p95':>8} "
        f"{'ratio med':>9} {'p95':>6} {'smooth checks OMPL':>18} {'ours':>6} "
        f"{'length raw OMPL':>15} {'ours':>5} {'smoothed OMPL':>13} {'ours':>5}"
    )
    for name, ompl, ours, _, _ in rows:
        for r in ompl + ours:
            if r["found"]:
                r["total_s"] = r["search_s"] + r["smooth_s"]
        so, su = summary(ompl, "total_s"), summary(ours, "total_s")
        co, cu = summary(ompl, "smooth_checks"), summary(ours, "smooth_checks")
        lo, lu = summary(ompl, "raw_length"), summary(ours, "raw_length")
        po, pu = summary(ompl, "path_length"), summary(ours, "path_length")
        print(
            f"{name:24} {ms(so['median']):>9} {ms(so['p95']):>8} {ms(su['median']):>9} "
            f"{ms(su['p95']):>8} {su['median'] / so['median']:>9.2f} {su['p95'] / so['p95']:>6.2f} "
            f"{co['mean']:>18.0f} {cu['mean']:>6.0f} {lo['mean']:>15.2f} {lu['mean']:>5.2f} "
            f"{po['mean']:>13.2f} {pu['mean']:>5.2f}"
        )
    print()
    print("Binding cost per call (µs; from a Python loop):")
    for name, ompl, _, o, _ in rows:
        calls = statistics.fmean(r["state_calls"] + r["motion_calls"] for r in ompl)
        extra = o["ompl_motion_callback_s"] - o["ompl_cpp_checker_s"]
        search = summary(ompl, "search_s")["mean"]
        print(
            f"  {name}: ctypes call {o['ctypes_call_s'] * 1e6:.2f}, OMPL → Python → ctypes "
            f"state {o['ompl_state_callback_s'] * 1e6:.2f} / motion {o['ompl_motion_callback_s'] * 1e6:.2f}, "
            f"OMPL's C++ checker {o['ompl_cpp_checker_s'] * 1e6:.2f}; OMPL's search makes "
            f"{calls:.0f} checker calls: ≈ {calls * extra * 1e3:.2f} ms of binding per search "
            f"({100 * calls * extra / search:.1f} % of its mean)"
        )
    print(f"load average at the end: {os.getloadavg()[0]:.2f}")
    if args.json:
        args.json.write_text(json.dumps(record, indent=1))
    sys.stdout.flush()
    # nanobind reports the OMPL objects Python still holds at exit as leaks; skip that.
    os._exit(0)


if __name__ == "__main__":
    main()
