#!/usr/bin/env python3
"""-scan_loop_tol (README "Loop change"): RUN ran with -scan_loop_tol TOL and more cycles than
it needs. Each loop compared with the one before it is logged in run.log ("# loop change:
loop k against loop k-1 X (FILE)"); the check recomputes every X from FILE (the curve inside
the steps, which the run has whole) by the same max-norm, to 1e-9 relative, requires every
change before the last to be at least TOL and the last below it, and summary.json's
stop_reason "converged" after loop LOOP. The rows' change (retention.csv) is printed next to it.
Usage: check_loop_tol.py RUN TOL LOOP"""
import json
import math
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src", "plot"))
import loop_error as le  # noqa: E402


def common_range(loop):
    d, w = loop[-1][0], loop[1][0]
    if len(d) < 2 or len(w) < 2:
        return 0.0, 0.0
    return max(min(d), min(w)), min(max(d), max(w))


def loop_change(a, b):
    """scene::loop_change: max |psi_a - psi_b| at 51 S_r of the common range, over a's range."""
    lo, hi = common_range(a)
    lo2, hi2 = common_range(b)
    lo, hi = max(lo, lo2), min(hi, hi2)
    if not hi > lo:
        return math.inf
    values = a[-1][1] + a[1][1]
    diff = 0.0
    for k in range(51):
        s = lo + (hi - lo) * k / 50
        for branch in (-1, 1):
            d = le.branch_value(*a[branch], s) - le.branch_value(*b[branch], s)
            if math.isfinite(d):
                diff = max(diff, abs(d))
    return diff / max(max(values) - min(values), 1e-300)


def main(argv):
    if len(argv) != 4:
        print(__doc__)
        return 2
    run, tol, last = argv[1], float(argv[2]), int(argv[3])
    failures = []
    logged = []
    with open(os.path.join(run, "run.log")) as f:
        for line in f:
            m = re.match(r"# loop change: loop (\d+) against loop (\d+) (\S+) \((\S+)\)", line)
            if m:
                logged.append((int(m.group(1)), float(m.group(3)), m.group(4)))
    if [c for c, _, _ in logged] != list(range(2, last + 1)):
        failures.append(f"loops compared {[c for c, _, _ in logged]}, expected 2..{last}")
    curve = le.read_records(os.path.join(run, "retention_curve.csv"))
    rows = le.read_records(os.path.join(run, "retention.csv"))
    for k, (c, x, src) in enumerate(logged):
        if src != "retention_curve.csv":
            failures.append(f"loop {c}: compared on {src}, not the curve")
        mine = loop_change(le.extract_loop(curve, c), le.extract_loop(curve, c - 1))
        by_rows = loop_change(le.extract_loop(rows, c), le.extract_loop(rows, c - 1))
        print("loop %d against %d: %.6g logged, %.6g recomputed from the curve, %.6g from the rows"
              % (c, c - 1, x, mine, by_rows))
        if not abs(mine - x) <= 1e-9 * max(abs(x), 1e-300):
            failures.append(f"loop {c}: logged {x:.17g}, recomputed {mine:.17g}")
        if k + 1 < len(logged) and not x >= tol:
            failures.append(f"loop {c}: change {x:.3g} below {tol:g}, but the run went on")
    if logged and not logged[-1][1] < tol:
        failures.append(f"last change {logged[-1][1]:.3g} not below {tol:g}")
    with open(os.path.join(run, "summary.json")) as f:
        summary = json.load(f)
    if summary.get("stop_reason") != "converged":
        failures.append(f"stop_reason {summary.get('stop_reason')!r}, expected 'converged'")
    top = max(c for c, _, _, _ in rows)
    if top != last:
        failures.append(f"the run's last cycle is {top}, expected {last}")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
