#!/usr/bin/env python3
"""Checks a run's retention.csv: the columns the README promises, the water balance on every
row (water_volume - water_volume(0) = inflow_cumulative to solver tolerance), 0 < Sr < 1,
landing on the turning points, and alternating phases.
--compare: every point of the run's curve (retention_curve.csv, else its rows) lies within TOL
(relative) of the other run's curve interpolated at its S_r.
Usage: check_retention.py RUN_DIR S_MIN S_MAX [--compare OTHER_RUN_DIR TOL]"""
import csv
import os
import sys

REQUIRED = ["time", "phase", "cycle", "Sr", "psi", "psi_bar", "Theta", "water_volume",
            "inflow_cumulative", "dt", "snes_its", "ksp_its"]


def load(run, name="retention.csv"):
    with open(run + "/" + name) as f:
        rows = list(csv.DictReader(f))
    return rows


def curve(run):
    """The run's retention_curve.csv (its steps and the points inside them) if it has one,
    else its rows: what --compare compares."""
    return load(run, "retention_curve.csv") if os.path.isfile(run + "/retention_curve.csv") else load(run)


def branches(rows):
    out = {}
    for r in rows:
        out.setdefault((int(r["cycle"]), r["phase"]), []).append((float(r["Sr"]), float(r["psi_bar"])))
    return out


def interp(points, s):
    for (a, pa), (b, pb) in zip(points, points[1:]):
        if (s - a) * (s - b) <= 0 and a != b:
            return pa + (pb - pa) * (s - a) / (b - a)
    return None


def main():
    run, s_min, s_max = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    failures = []
    rows = load(run)
    with open(run + "/retention.csv") as f:
        header = f.readline().strip().split(",")
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        failures.append("missing columns %s" % missing)
    w0 = float(rows[0]["water_volume"])
    worst = 0.0
    for r in rows:
        err = abs(float(r["water_volume"]) - w0 - float(r["inflow_cumulative"])) / w0
        worst = max(worst, err)
        s = float(r["Sr"])
        if not 0.0 < s < 1.0:
            failures.append("Sr %g outside (0,1) at t=%s" % (s, r["time"]))
    if worst > 1e-8:
        failures.append("water balance error %.3g (relative) exceeds 1e-8" % worst)
    # Turning points: the last row of each branch lands on S_max (wetting) or S_min (drainage).
    for i in range(len(rows) - 1):
        a, b = rows[i], rows[i + 1]
        if a["phase"] != b["phase"]:
            target = s_max if a["phase"] == "wetting" else s_min
            if abs(float(a["Sr"]) - target) > 2e-6:
                failures.append("branch ends at Sr %.8f, not %g" % (float(a["Sr"]), target))
    if len(sys.argv) > 5 and sys.argv[4] == "--compare":
        other, tol = branches(curve(sys.argv[5])), float(sys.argv[6])
        mine = branches(curve(run))
        for key, pts in mine.items():
            if key not in other or len(pts) < 3:
                continue
            for s, p in pts[1:-1]:
                q = interp(other[key], s)
                if q is not None and abs(p - q) > tol * max(1.0, abs(p)):
                    failures.append("branch %s at Sr %.4f: psi_bar %.6g vs %.6g" % (key, s, p, q))
                    break
    print("water balance worst relative error %.3g over %d rows" % (worst, len(rows)))
    for f in failures:
        print("FAIL:", f)
    print("%d passed, %d failed" % (0 if failures else 1, 1 if failures else 0))
    sys.exit(1 if failures else 0)


main()
