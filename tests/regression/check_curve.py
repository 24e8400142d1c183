#!/usr/bin/env python3
"""The retention curve inside the steps (-output_curve_dSr, README "The retention curve between
steps"). RUN has retention_curve.csv with spacing H; PLAIN is the same run without it; REF is
a small-step reference of the same loop.
  - the curve changes nothing: RUN's retention.csv is PLAIN's, byte for byte;
  - the curve's 'step' rows are retention.csv's rows (its first nine columns, in order);
  - every 'within' point lies at a multiple of H (to 1e-9), strictly between the S_r of the
    steps around it, its time and inflow between theirs, in the order S_r passes them;
  - accuracy: the loop error against REF of the curve is at most MAX_RATIO times that of the
    steps' rows (measured 0.30 % against 4.4 %, a ratio of 0.068) and below MAX_ERROR.
Usage: check_curve.py RUN PLAIN REF H MAX_RATIO MAX_ERROR SMIN,SMAX
       check_curve.py --ranks RUN_P RUN_1 TOL SMIN,SMAX   (the curves of two rank counts: the
       same points, their loop error one against the other below TOL)"""
import csv
import filecmp
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src", "plot"))
import loop_error  # noqa: E402  (src/plot/loop_error.py, the twin of scene/loop_error.cpp)

COLUMNS = ["time", "phase", "cycle", "Sr", "psi", "psi_bar", "Theta", "water_volume", "inflow_cumulative"]


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(l for l in f if not l.startswith("#")))


def ranks(argv):
    a, b, tol = argv[2], argv[3], float(argv[4])
    s_min, s_max = (float(x) for x in argv[5].split(","))
    ca, cb = rows(os.path.join(a, "retention_curve.csv")), rows(os.path.join(b, "retention_curve.csv"))
    e = loop_error.loop_error(loop_error.read_records(os.path.join(a, "retention_curve.csv")),
                              loop_error.read_records(os.path.join(b, "retention_curve.csv")), s_min, s_max)
    print("%d and %d curve rows; loop error of one against the other %.3g" % (len(ca), len(cb), e))
    failures = []
    if [r["point"] for r in ca] != [r["point"] for r in cb]:
        failures.append("the curves have different rows")
    if not (e < tol):
        failures.append("loop error %.3g not below %g" % (e, tol))
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


def main(argv):
    if len(argv) > 1 and argv[1] == "--ranks":
        return ranks(argv)
    run, plain, ref, h, max_ratio, max_error = argv[1], argv[2], argv[3], float(argv[4]), float(argv[5]), float(argv[6])
    s_min, s_max = (float(x) for x in argv[7].split(","))
    failures = []
    if not filecmp.cmp(os.path.join(run, "retention.csv"), os.path.join(plain, "retention.csv"), shallow=False):
        failures.append("retention.csv differs from the run without the curve")
    steps = rows(os.path.join(run, "retention.csv"))
    curve = rows(os.path.join(run, "retention_curve.csv"))
    own = [r for r in curve if r["point"] == "step"]
    if [[r[c] for c in COLUMNS] for r in own] != [[r[c] for c in COLUMNS] for r in steps]:
        failures.append("the curve's step rows are not retention.csv's rows")
    within = 0
    prev = None  # the last step row
    pending = []
    for r in curve:
        if r["point"] == "within":
            pending.append(r)
            continue
        if prev is not None and pending:
            s0, s1 = float(prev["Sr"]), float(r["Sr"])
            t0, t1 = float(prev["time"]), float(r["time"])
            q0, q1 = float(prev["inflow_cumulative"]), float(r["inflow_cumulative"])
            last = s0
            for p in pending:
                s, t, q = float(p["Sr"]), float(p["time"]), float(p["inflow_cumulative"])
                k = round(s / h)
                if abs(s - k * h) > 1e-9:
                    failures.append("point at S_r %.12g is not a multiple of %g" % (s, h))
                if not (min(s0, s1) < s < max(s0, s1)) or not (t0 < t < t1) or not (min(q0, q1) <= q <= max(q0, q1)):
                    failures.append("point at S_r %.12g, t %.12g outside its step (%.12g, %.12g)" % (s, t, s0, s1))
                if (s - last) * (s1 - s0) <= 0:
                    failures.append("point at S_r %.12g out of order" % s)
                if p["phase"] != r["phase"] or p["cycle"] != r["cycle"]:
                    failures.append("point at S_r %.12g in another branch than its step" % s)
                last = s
                within += 1
        elif pending:
            failures.append("curve points before the first step row")
        pending = []
        prev = r
    if pending:
        failures.append("curve points after the last step row")
    ref_rec = loop_error.read_records(ref)
    e_steps = loop_error.loop_error(loop_error.read_records(os.path.join(run, "retention.csv")), ref_rec, s_min, s_max)
    e_curve = loop_error.loop_error(loop_error.read_records(os.path.join(run, "retention_curve.csv")), ref_rec, s_min, s_max)
    print("%d steps, %d points inside them; loop error against the reference: steps %.4g %%, curve %.4g %% (ratio %.3g)"
          % (len(steps), within, 100 * e_steps, 100 * e_curve, e_curve / e_steps if e_steps > 0 else float("nan")))
    if within < len(steps):
        failures.append("fewer curve points (%d) than steps (%d): the test's steps are too short" % (within, len(steps)))
    if not (e_curve <= max_ratio * e_steps):
        failures.append("the curve's loop error is not below %g of the steps'" % max_ratio)
    if not (e_curve < max_error):
        failures.append("the curve's loop error is not below %g" % max_error)
    for f in failures[:20]:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
