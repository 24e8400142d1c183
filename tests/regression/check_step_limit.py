#!/usr/bin/env python3
"""The sample step limit (-dt_target_dSr): under homogeneous loading S_r moves in proportion to
the step, so after the first steps every accepted step's |dS_r| sits at the limit.

  check_step_limit.py RUN_DIR TARGET

Every step's |dS_r| <= 1.02 TARGET (after the growth from -dt_initial), and at least 5 steps
reach 0.98 TARGET (the limit binds, not the cell limit or -dt_max)."""
import csv
import sys

run_dir, target = sys.argv[1], float(sys.argv[2])
with open(run_dir + "/retention.csv") as f:
    rows = list(csv.DictReader(l for l in f if not l.startswith("#")))
steps = [abs(float(b["Sr"]) - float(a["Sr"])) for a, b in zip(rows, rows[1:]) if float(b["dt"]) > 0]
worst = max(steps)
at_limit = sum(1 for d in steps if d >= 0.98 * target)
print("%d steps, largest |dS_r| %.6g (limit %g), %d at the limit" % (len(steps), worst, target, at_limit))
ok = worst <= 1.02 * target and at_limit >= 5
print("%d passed, %d failed" % (1 if ok else 0, 0 if ok else 1))
sys.exit(0 if ok else 1)
