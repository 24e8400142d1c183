#!/usr/bin/env python3
"""The chop at S_rc (-transport_chop_air) changes Newton's path, not the solution: a run with
it and one without (-transport_chop_air 0) on the same wetting branch take the same steps,
their S_r and psi_bar agree to the solver's tolerance, the chop acts (summary.json's pre-check
count of chopped cells) and saves Newton iterations
(the run without it has steps whose full Newton update carries a cell deep into the air
region, which the line search then cuts to a tenth, iteration after iteration).
Usage: check_air_chop.py RUN_WITH RUN_WITHOUT
       check_air_chop.py --retry RUN
--retry: a run where a chopped update was no descent direction and the line search failed
(500 grains, Delta p 0.04, fixed Delta t 10, backward Euler): PETSc reported that failure as
convergence by step norm after 0 iterations, the step was accepted unchanged and the run stalled
at the turning point. The run must end its loop (stop reason cycles, S_r back at 0.55) with at
least one step solved again without the chop."""
import csv
import json
import sys


def rows(run):
    with open(run + "/retention.csv") as f:
        return list(csv.DictReader(l for l in f if not l.startswith("#")))


def summary(run):
    with open(run + "/summary.json") as f:
        return json.load(f)


if sys.argv[1] == "--retry":
    s = summary(sys.argv[2])
    pc = s.get("precheck") or {}
    ok = (s["stop_reason"] == "cycles" and abs(s["final"]["Sr"] - 0.55) < 1e-6
          and pc.get("unchopped_retries", 0) >= 1)
    print("stop reason %s, final S_r %.6f, %s steps solved again without the chop, %d failed solves"
          % (s["stop_reason"], s["final"]["Sr"], pc.get("unchopped_retries"), s["failed_solves"]))
    print("%d passed, %d failed" % (1 if ok else 0, 0 if ok else 1))
    sys.exit(0 if ok else 1)

with_chop, without = sys.argv[1], sys.argv[2]
a, b = rows(with_chop), rows(without)
failed = []
if len(a) != len(b):
    failed.append("%d rows against %d" % (len(a), len(b)))
else:
    psi = [float(r["psi_bar"]) for r in b]
    span = max(psi) - min(psi)
    d_psi = max(abs(float(x["psi_bar"]) - float(y["psi_bar"])) for x, y in zip(a, b))
    d_sr = max(abs(float(x["Sr"]) - float(y["Sr"])) for x, y in zip(a, b))
    print("%d rows; max |d psi_bar| %.3g (%.3g of its range), max |d Sr| %.3g"
          % (len(a), d_psi, d_psi / span, d_sr))
    if not d_psi <= 1e-6 * span:
        failed.append("psi_bar differs by %.3g of its range (bound 1e-6)" % (d_psi / span))
    if not d_sr <= 1e-8:
        failed.append("Sr differs by %.3g (bound 1e-8)" % d_sr)
sa, sb = summary(with_chop), summary(without)
n_a, n_b = sa["newton_iterations"], sb["newton_iterations"]
c_a, c_b = sa["precheck"]["chopped_cells"], sb["precheck"]["chopped_cells"]
print("Newton iterations: %d with the chop, %d without; cells chopped: %d, %d"
      % (n_a, n_b, c_a, c_b))
if not n_a < n_b:
    failed.append("the chop saved no Newton iteration (%d against %d)" % (n_a, n_b))
if not (c_a > 0 and c_b == 0):
    failed.append("chopped cells %d with the chop and %d without (expected > 0 and 0)" % (c_a, c_b))
for f in failed:
    print("FAILED: " + f)
print("%d passed, %d failed" % (0 if failed else 1, 1 if failed else 0))
sys.exit(1 if failed else 0)
