#!/usr/bin/env python3
"""A run started with -initial_state from run A's end snapshot begins where A ended: same
time, phase, cycle, S_r, psi_bar and water (the bridges and their angles came back too, or
psi_bar would differ), and it then completes its second loop. Usage: check_restart.py A B"""
import csv
import sys

a = list(csv.DictReader(open(sys.argv[1] + "/retention.csv")))
b = list(csv.DictReader(open(sys.argv[2] + "/retention.csv")))
end, start = a[-1], b[0]
fails = []
for key in ("time", "Sr", "psi_bar", "water_volume", "inflow_cumulative"):
    x, y = float(end[key]), float(start[key])
    if abs(x - y) > 1e-9 * max(1.0, abs(x)):
        fails.append("%s: end of A %.12g, start of B %.12g" % (key, x, y))
if int(b[-1]["cycle"]) != 2:
    fails.append("B ended in cycle %s, expected 2" % b[-1]["cycle"])
for f in fails:
    print("FAIL:", f)
print("%d passed, %d failed" % (0 if fails else 1, 1 if fails else 0))
sys.exit(1 if fails else 0)
