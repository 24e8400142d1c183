#!/usr/bin/env python3
"""Checks a run with -transport_limit_literal: its boundary clamp destroyed water (run.log's
"literal limiters" line, > 0), and in its last state snapshot no cell holds more than the
receiver cap 0.995 of its void or less than the floor 0.01 of water.
Usage: check_literal.py RUN_DIR H5_DESCRIBE"""
import glob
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
    failures = []
    log = open(os.path.join(run, "run.log")).read()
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
        if max(S) > 0.995 * (1 + 1e-13):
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
