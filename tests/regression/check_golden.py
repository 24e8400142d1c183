#!/usr/bin/env python3
"""Results must not change (issue: core redesign): a reduced run against its stored retention
table in tests/regression/golden/.

  check_golden.py RUN_DIR GOLDEN.csv fixed|adaptive SMIN SMAX

fixed:    the same steps; time, Sr, psi_bar and water_volume equal to 1e-10 relative.
adaptive: loop error (src/plot/loop_error.py) <= 1e-6 and the same number of loops.
Only the columns the stored file has are compared. A change of results on purpose
regenerates the stored files (copy the new retention.csv) in its own commit.
"""
import csv
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src", "plot"))
import loop_error as le  # noqa: E402

run_dir, golden, mode, s_min, s_max = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4]), float(sys.argv[5])


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(l for l in f if not l.startswith("#")))


new, ref = rows(os.path.join(run_dir, "retention.csv")), rows(golden)
errors = []
if mode == "fixed":
    if len(new) != len(ref):
        errors.append("%d rows, stored %d" % (len(new), len(ref)))
    for k, (a, b) in enumerate(zip(new, ref)):
        for col in ("time", "Sr", "psi_bar", "water_volume"):
            x, y = float(a[col]), float(b[col])
            if not abs(x - y) <= 1e-10 * max(abs(y), 1e-300) and not (x == y):
                errors.append("row %d %s: %.17g, stored %.17g" % (k, col, x, y))
                break
        if len(errors) > 5:
            break
else:
    e = le.loop_error(le.read_records(run_dir), le.read_records(golden), s_min, s_max)
    if not (e <= 1e-6):
        errors.append("loop error %.3e against the stored loop (limit 1e-6)" % e)
    if max(int(r["cycle"]) for r in new) != max(int(r["cycle"]) for r in ref):
        errors.append("a different number of loops")
for e in errors:
    print("FAIL " + e)
print("%d passed, %d failed" % (0 if errors else 1, 1 if errors else 0))
sys.exit(1 if errors else 0)
