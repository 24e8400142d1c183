#!/usr/bin/python3
"""Loop error of a wetpack run against a reference (twin of src/scene/loop_error.cpp).

    loop_error.py RUN REFERENCE [--window SMIN,SMAX]

RUN and REFERENCE are run directories (their retention.csv) or retention CSV files. The loop
error is the relative RMS difference of psi_bar on both branches of the last loop both
completed, at 41 points from SMIN + 0.02 to SMAX - 0.02, divided by the reference's RMS
psi_bar. Without --window the window is the reference loop's S_r range. Prints the error
(%.17g); one line and exit status 2 on bad input. As a module: read_records, extract_loop,
branch_value, last_common_loop, loop_error, loop_error_points, read_curve.
"""
import csv
import math
import os
import sys

POINTS = 41
MARGIN = 0.02


def read_records(path):
    """(cycle, direction, Sr, psi_bar) per row of a retention CSV (direction +1 wetting)."""
    if os.path.isdir(path):
        path = os.path.join(path, "retention.csv")
    with open(path) as f:
        rows = list(csv.DictReader(l for l in f if not l.startswith("#")))
    return [(int(r["cycle"]), 1 if r["phase"] == "wetting" else -1, float(r["Sr"]), float(r["psi_bar"]))
            for r in rows]


def read_curve(path):
    """read_records of a run's curve: RUN/retention_curve.csv (the steps and the points inside
    them, written by default since the seventeenth session) when RUN is a directory that has
    one, else read_records(path)."""
    curve = os.path.join(path, "retention_curve.csv")
    return read_records(curve if os.path.isdir(path) and os.path.isfile(curve) else path)


def extract_loop(records, cycle):
    """{'drain': (S, psi), 'wet': (S, psi)}: each branch starts at the previous branch's end."""
    loop = {-1: ([], []), 1: ([], [])}
    for k, (c, d, s, p) in enumerate(records):
        if c != cycle:
            continue
        S, P = loop[d]
        if not S and k > 0 and records[k - 1][1] != d:
            S.append(records[k - 1][2])
            P.append(records[k - 1][3])
        S.append(s)
        P.append(p)
    return loop


def branch_value(S, P, s):
    for k in range(len(S) - 1):
        a, b = S[k], S[k + 1]
        if (s - a) * (s - b) <= 0.0 and a != b:
            return P[k] + (P[k + 1] - P[k]) * (s - a) / (b - a)
    return math.nan


def complete(loop):
    return len(loop[-1][0]) >= 2 and len(loop[1][0]) >= 2


def last_common_loop(run, ref):
    top = min(max((r[0] for r in run), default=0), max((r[0] for r in ref), default=0))
    for c in range(top, 0, -1):
        if complete(extract_loop(run, c)) and complete(extract_loop(ref, c)):
            return c
    return 0


def loop_error_points(s_min, s_max):
    lo, hi = s_min + MARGIN, s_max - MARGIN
    return [lo + (hi - lo) * k / (POINTS - 1) for k in range(POINTS)]


def loop_error(run, ref, s_min=None, s_max=None):
    c = last_common_loop(run, ref)
    if c == 0:
        return math.nan
    a, b = extract_loop(run, c), extract_loop(ref, c)
    if s_min is None:
        s_all = b[-1][0] + b[1][0]
        s_min, s_max = min(s_all), max(s_all)
    diff2 = ref2 = 0.0
    for s in loop_error_points(s_min, s_max):
        v = [branch_value(*a[-1], s), branch_value(*b[-1], s), branch_value(*a[1], s), branch_value(*b[1], s)]
        if not all(math.isfinite(x) for x in v):
            return math.nan
        diff2 += (v[0] - v[1]) * (v[0] - v[1]) + (v[2] - v[3]) * (v[2] - v[3])
        ref2 += v[1] * v[1] + v[3] * v[3]
    return math.sqrt(diff2 / ref2) if ref2 > 0 else math.nan


def main(argv):
    args = list(argv)
    window = None
    if "--window" in args:
        i = args.index("--window")
        try:
            window = [float(x) for x in args[i + 1].split(",")]
            assert len(window) == 2
        except (IndexError, ValueError, AssertionError):
            print("loop_error: --window needs SMIN,SMAX", file=sys.stderr)
            return 2
        del args[i:i + 2]
    if len(args) != 2:
        print("loop_error: usage: loop_error.py RUN REFERENCE [--window SMIN,SMAX]", file=sys.stderr)
        return 2
    try:
        run, ref = read_records(args[0]), read_records(args[1])
    except (OSError, KeyError, ValueError) as e:
        print("loop_error: cannot read a retention table: %s" % e, file=sys.stderr)
        return 2
    e = loop_error(run, ref, *(window or [None, None]))
    print("%.17g" % e)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
