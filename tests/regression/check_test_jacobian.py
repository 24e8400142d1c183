#!/usr/bin/env python3
"""Reads PETSc's -snes_test_jacobian output on stdin and checks every reported
||J - Jfd||_F/||J||_F against a tolerance (argv[1]). Prints 'N passed, M failed'."""
import re
import sys

tol = float(sys.argv[1])
ratios = [float(m.group(1)) for m in re.finditer(r"\|\|J - Jfd\|\|_F/\|\|J\|\|_F\s*=\s*([0-9.eE+-]+)", sys.stdin.read())]
bad = [r for r in ratios if not r < tol]
print("checked %d Jacobians, worst relative difference %s" % (len(ratios), max(ratios) if ratios else "n/a"))
ok = bool(ratios) and not bad
print("%d passed, %d failed" % (1 if ok else 0, 0 if ok else 1))
sys.exit(0 if ok else 1)
