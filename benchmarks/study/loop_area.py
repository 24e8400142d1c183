#!/usr/bin/env python3
"""Loop areas and branch values of a wetpack retention curve (Python 3 standard library only).

A run's retention.csv has one row per accepted step with (among others) the columns
time,phase,cycle,Sr,psi_bar. Cycle 0 is the initial wetting from S_r = 0.5; loop k >= 1 is the
drainage and then the wetting of cycle k. Each branch here starts at the state the previous
branch ended in (the turning point), so a drainage branch covers [S_min, S_max] in full.

Loop area of loop k = integral of (psi_bar_drain - psi_bar_wet) dS_r over the S_r range that both
branches of the loop cover. Each branch is taken as the polyline through its rows and
integrated along its own points (trapezoids, exact for the polyline), so no resampling error
enters and a branch whose S_r is not strictly monotone is still integrated consistently.

Command line:
  loop_area.py RUN [--loop K] [--at S ...] [--compare K1 K2]
RUN is a run directory (its retention_curve.csv when it has one, else its retention.csv) or a
retention CSV file. --loop defaults to
the last complete loop. --at prints psi_bar of each branch of the loop at the given S_r.
--compare prints the largest |delta psi_bar| between loops K1 and K2 at matched S_r.
Exit status 2 with one line on stderr for a missing file/column or a loop that does not exist.

As a module: read_run, branches, complete_loops, loop_area, psi_at, loop_range, loop_difference.
"""

import argparse
import csv
import math
import os
import sys

PROG = "loop_area"


class LoopError(Exception):
    """A user-facing error (missing file, column or loop)."""


def read_run(run):
    """Rows of RUN/retention_curve.csv (the steps and the points inside them, written by
    default since the seventeenth session), else of RUN/retention.csv (or of the CSV file RUN),
    as a list of dicts with keys time (float), phase (str), cycle (int), Sr (float), psi_bar
    (float), in file order."""
    path = run
    if os.path.isdir(run):
        path = os.path.join(run, "retention_curve.csv")
        if not os.path.isfile(path):
            path = os.path.join(run, "retention.csv")
    if not os.path.isfile(path):
        raise LoopError("%s: no such file" % path)
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        need = ("time", "phase", "cycle", "Sr", "psi_bar")
        missing = [c for c in need if c not in (reader.fieldnames or [])]
        if missing:
            raise LoopError("%s: missing column(s) %s" % (path, ",".join(missing)))
        rows = []
        for r in reader:
            rows.append({"time": float(r["time"]), "phase": r["phase"], "cycle": int(r["cycle"]),
                         "Sr": float(r["Sr"]), "psi_bar": float(r["psi_bar"])})
    if not rows:
        raise LoopError("%s: no rows" % path)
    return rows


def branches(rows):
    """Ordered list of branches: dicts with cycle, phase and points [(Sr, psi_bar), ...].
    Every branch after the first starts with the last point of the branch before it."""
    out = []
    for r in rows:
        key = (r["cycle"], r["phase"])
        if not out or (out[-1]["cycle"], out[-1]["phase"]) != key:
            start = [out[-1]["points"][-1]] if out else []
            out.append({"cycle": key[0], "phase": key[1], "points": list(start)})
        out[-1]["points"].append((r["Sr"], r["psi_bar"]))
    return out


def _branch_dict(rows_or_branches):
    bs = rows_or_branches
    if bs and "points" not in bs[0]:
        bs = branches(bs)
    return {(b["cycle"], b["phase"]): b for b in bs}


def complete_loops(rows_or_branches, tol=1e-4):
    """Loop numbers k >= 1 with both branches present and the wetting branch finished: either a
    later branch follows it or it returns to the S_r its drainage started from (within tol)."""
    bs = rows_or_branches
    if bs and "points" not in bs[0]:
        bs = branches(bs)
    out = []
    for i, b in enumerate(bs):
        if b["phase"] != "drainage" or b["cycle"] < 1:
            continue
        if i + 1 >= len(bs) or bs[i + 1]["phase"] != "wetting" or bs[i + 1]["cycle"] != b["cycle"]:
            continue
        wet = bs[i + 1]
        s_top = b["points"][0][0]
        if i + 2 < len(bs) or abs(wet["points"][-1][0] - s_top) <= tol:
            out.append(b["cycle"])
    return out


def _loop_branches(rows_or_branches, k):
    d = _branch_dict(rows_or_branches)
    if (k, "drainage") not in d or (k, "wetting") not in d:
        raise LoopError("loop %d has no drainage and wetting branch" % k)
    return d[(k, "drainage")]["points"], d[(k, "wetting")]["points"]


def _span(points):
    s = [p[0] for p in points]
    return min(s), max(s)


def common_range(drain, wet):
    """The S_r interval both branches cover."""
    a1, b1 = _span(drain)
    a2, b2 = _span(wet)
    return max(a1, a2), min(b1, b2)


def _integral(points, a, b):
    """Integral of psi_bar dS_r along the polyline, clipped to a <= S_r <= b, oriented so that a
    branch monotone in S_r gives the ordinary integral from a to b."""
    total = 0.0
    for (s0, p0), (s1, p1) in zip(points, points[1:]):
        if s0 == s1:
            continue
        lo, hi = max(min(s0, s1), a), min(max(s0, s1), b)
        if hi <= lo:
            continue
        slope = (p1 - p0) / (s1 - s0)
        plo, phi = p0 + slope * (lo - s0), p0 + slope * (hi - s0)
        part = 0.5 * (plo + phi) * (hi - lo)
        total += part if s1 > s0 else -part
    if points[-1][0] < points[0][0]:
        total = -total
    return total


def psi_at(points, s):
    """psi_bar of a branch at S_r = s (linear interpolation on the first bracketing segment);
    None if the branch does not reach s."""
    for (s0, p0), (s1, p1) in zip(points, points[1:]):
        if (s - s0) * (s - s1) <= 0 and s0 != s1:
            return p0 + (p1 - p0) * (s - s0) / (s1 - s0)
    for s0, p0 in points:
        if s0 == s:
            return p0
    return None


def last_complete_loop(rows_or_branches):
    loops = complete_loops(rows_or_branches)
    if not loops:
        raise LoopError("no complete loop (drainage followed by a finished wetting)")
    return loops[-1]


def loop_area(rows_or_branches, k=None):
    """Area of loop k (default: the last complete loop) as a dict: loop, area, s_lo, s_hi."""
    if k is None:
        k = last_complete_loop(rows_or_branches)
    drain, wet = _loop_branches(rows_or_branches, k)
    a, b = common_range(drain, wet)
    area = _integral(drain, a, b) - _integral(wet, a, b) if b > a else 0.0
    return {"loop": k, "area": area, "s_lo": a, "s_hi": b}


def loop_values(rows_or_branches, k, s):
    """(psi_bar drainage, psi_bar wetting) of loop k at S_r = s (None where a branch misses s)."""
    drain, wet = _loop_branches(rows_or_branches, k)
    return psi_at(drain, s), psi_at(wet, s)


def loop_range(rows_or_branches, k):
    """max - min of psi_bar over both branches of loop k."""
    drain, wet = _loop_branches(rows_or_branches, k)
    p = [q for _, q in drain + wet]
    return max(p) - min(p)


def loop_difference(rows_or_branches, k1, k2, samples=101):
    """Largest |psi_bar(k2) - psi_bar(k1)| at matched S_r over both branches, sampled at
    `samples` evenly spaced S_r strictly inside the range the two branches share."""
    worst = 0.0
    b1 = _loop_branches(rows_or_branches, k1)
    b2 = _loop_branches(rows_or_branches, k2)
    for p1, p2 in zip(b1, b2):
        lo1, hi1 = _span(p1)
        lo2, hi2 = _span(p2)
        lo, hi = max(lo1, lo2), min(hi1, hi2)
        if hi <= lo:
            return math.inf
        for i in range(samples):
            s = lo + (hi - lo) * (i + 0.5) / samples
            v1, v2 = psi_at(p1, s), psi_at(p2, s)
            if v1 is None or v2 is None:
                continue
            worst = max(worst, abs(v2 - v1))
    return worst


def main(argv=None):
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("run", metavar="RUN", help="run directory or retention CSV")
    p.add_argument("--loop", type=int, default=None, help="loop number (default: last complete)")
    p.add_argument("--at", type=float, nargs="*", default=[], metavar="S",
                   help="print psi_bar of both branches at these S_r")
    p.add_argument("--compare", type=int, nargs=2, metavar=("K1", "K2"),
                   help="largest |delta psi_bar| between loops K1 and K2 at matched S_r")
    args = p.parse_args(argv)
    try:
        bs = branches(read_run(args.run))
        res = loop_area(bs, args.loop)
        k = res["loop"]
        print("loop %d: area %.6g over S_r %.6g-%.6g; psi_bar range %.6g"
              % (k, res["area"], res["s_lo"], res["s_hi"], loop_range(bs, k)))
        for s in args.at:
            d, w = loop_values(bs, k, s)
            fmt = lambda v: "n/a" if v is None else "%.6g" % v  # noqa: E731
            print("S_r %.6g: drainage %s wetting %s" % (s, fmt(d), fmt(w)))
        if args.compare:
            k1, k2 = args.compare
            print("loops %d and %d: max |delta psi_bar| %.6g"
                  % (k1, k2, loop_difference(bs, k1, k2)))
    except LoopError as exc:
        print("%s: error: %s" % (PROG, exc), file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
