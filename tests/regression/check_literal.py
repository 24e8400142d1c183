#!/usr/bin/env python3
"""Checks a run with -transport_limit_literal: its boundary clamp destroyed water (run.log's
"literal limiters" line, > 0), and in its last state snapshot no cell holds more than the
receiver cap 0.995 of its void or less than the floor 0.01 of water.
With --kept (moving grains, -mech_overfill keep): run.log says that overfilled cells kept water
(> 0 cells), and a cell may end above the cap, with a finite psi and the air pressure of
S = 0.995 (the pressures' clamp).
Usage: check_literal.py RUN_DIR H5_DESCRIBE [--kept]"""
import glob
import math
import os
import re
import subprocess
import sys


def values(describe, path, dataset):
    out = subprocess.run([describe, "--values", path, dataset], capture_output=True, text=True,
                         check=True).stdout.split()
    return [float(x) for x in out[1:]]


def main():
    run, describe = sys.argv[1], sys.argv[2]
    kept = "--kept" in sys.argv[3:]
    failures = []
    log = open(os.path.join(run, "run.log")).read()
    if kept:
        k = re.search(r"(\d+) overfilled cells kept \(above 1 - margin of their void\) (\S+) of water", log)
        if not k:
            failures.append("run.log has no 'overfilled cells kept' summary")
        elif not int(k.group(1)) > 0:
            failures.append("no cell was overfilled: the case does not test -mech_overfill keep")
        else:
            print("%s overfilled cells kept %s of water" % (k.group(1), k.group(2)))
    m = re.search(r"# literal limiters: (\S+) of water destroyed", log)
    if not m:
        failures.append("run.log has no 'literal limiters' line")
    elif not float(m.group(1)) > 0.0:
        failures.append("the boundary clamp destroyed %s of water (expected > 0)" % m.group(1))
    states = sorted(glob.glob(os.path.join(run, "snapshots", "state_*.h5")))
    if not states:
        failures.append("no state snapshot")
    else:
        S = values(describe, states[-1], "/cells/S")
        V = values(describe, states[-1], "/water/V")
        print("destroyed %s; last state: max S %.17g, min water %.17g over %d cells"
              % (m.group(1) if m else "?", max(S), min(V), len(S)))
        if kept:
            psi = values(describe, states[-1], "/cells/psi")
            du = values(describe, states[-1], "/cells/du_air")
            du_cap = 0.01 * (0.995 - 0.95) / (1.0 - 0.995)  # eq. (4), S_rc 0.95, u_a 0.01
            for s_i, p_i, d_i in zip(S, psi, du):
                if not math.isfinite(p_i):
                    failures.append("a cell at S %.6g has psi %r" % (s_i, p_i))
                if s_i > 0.995 and abs(d_i - du_cap) > 1e-9 * du_cap:
                    failures.append("a cell at S %.6g has du %.17g, not that of S 0.995 (%.17g)"
                                    % (s_i, d_i, du_cap))
            print("cells above the cap at the end: %d" % sum(1 for s_i in S if s_i > 0.995))
        elif max(S) > 0.995 * (1 + 1e-13):
            failures.append("a cell holds S %.17g above the receiver cap 0.995" % max(S))
        if min(V) < 0.01 * (1 - 1e-13):
            failures.append("a cell holds %.17g of water, below the floor 0.01" % min(V))
        if max(S) < 0.99:
            failures.append("no cell came near the cap (max S %.6g): the case does not test it" % max(S))
    for f in failures:
        print("FAIL:", f)
    print("%d passed, %d failed" % (0 if failures else 1, len(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
