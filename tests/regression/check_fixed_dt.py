#!/usr/bin/env python3
"""-dt_adapt 0 keeps every step at -dt_initial (issue: speed-accuracy, fixed-step mode):
every row of retention.csv has dt == DT except steps shortened to land on a turning point
(those end within 1e-6 of SMIN or SMAX). Usage: check_fixed_dt.py RUN_DIR DT SMIN SMAX"""
import csv
import sys

run, dt, s_min, s_max = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
with open(run + "/retention.csv") as f:
    rows = list(csv.DictReader(l for l in f if not l.startswith("#")))[1:]
bad = [r for r in rows if float(r["dt"]) != dt
       and not (float(r["dt"]) < dt and min(abs(float(r["Sr"]) - s_min), abs(float(r["Sr"]) - s_max)) < 1e-6)]
full = sum(1 for r in rows if float(r["dt"]) == dt)
print("%d steps, %d at dt = %g, %d landing steps, %d other" % (len(rows), full, dt, len(rows) - full - len(bad), len(bad)))
ok = not bad and full >= len(rows) - 4
print("%d passed, %d failed" % (1 if ok else 0, 0 if ok else 1))
sys.exit(0 if ok else 1)
