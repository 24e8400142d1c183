#!/usr/bin/env python3
"""The loop error, defined once (issue: core redesign, item 1): the C++ function
(scene/loop_error.cpp, through tests/tools/loop_error_cli) and its Python twin
(src/plot/loop_error.py) agree to 1e-12 on synthetic loops and on real runs, and both satisfy
what the definition implies:
  - a run against itself: 0;
  - a run whose psi_bar is the reference's times (1 + eps) on both branches: exactly eps;
  - a constant offset c on one branch of n = 41 points: c * sqrt(41 / sum(psi_ref^2));
  - the last common loop is used (an extra loop in one run does not count);
  - no common loop: NaN.
Usage: check_loop_error.py LOOP_ERROR_CLI [RUN_DIR REF_DIR SMIN SMAX]...
"""
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src", "plot"))
import loop_error as le  # noqa: E402

cli = sys.argv[1]
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def write(path, rows):
    with open(path, "w") as f:
        f.write("# synthetic\ntime,phase,cycle,Sr,psi,psi_bar\n")
        for k, (c, phase, s, p) in enumerate(rows):
            f.write("%d,%s,%d,%.17g,0,%.17g\n" % (k, phase, c, s, p))


def synthetic(cycles, scale=1.0, wet_offset=0.0, s_min=0.1, s_max=0.9, n=57):
    """Initial wetting 0.5 -> s_max, then `cycles` loops; drainage above wetting."""
    rows = []
    for j in range(n):
        s = 0.5 + (s_max - 0.5) * j / (n - 1)
        rows.append((0, "wetting", s, scale * (3.0 / s + 0.5) + wet_offset))
    for c in range(1, cycles + 1):
        for j in range(1, n):
            s = s_max - (s_max - s_min) * j / (n - 1)
            rows.append((c, "drainage", s, scale * (6.0 / s + 1.0 + 0.01 * c)))
        for j in range(1, n):
            s = s_min + (s_max - s_min) * (j / (n - 1)) ** 1.3
            rows.append((c, "wetting", s, scale * (3.0 / s + 0.5) + wet_offset))
    return rows


def cpp(a, b, s_min, s_max):
    out = subprocess.run([cli, a, b, repr(s_min), repr(s_max)], capture_output=True, text=True)
    return float(out.stdout)


with tempfile.TemporaryDirectory() as tmp:
    ref, run, off, extra, none = (os.path.join(tmp, n + ".csv") for n in ("ref", "run", "off", "extra", "none"))
    eps = 0.0123
    write(ref, synthetic(2))
    write(run, synthetic(2, scale=1 + eps))
    write(off, synthetic(2, wet_offset=0.05))
    write(extra, synthetic(3))
    write(none, synthetic(0))
    cases = [(ref, ref), (run, ref), (off, ref), (extra, ref), (none, ref)]
    values = {}
    for a, b in cases:
        e_cpp = cpp(a, b, 0.1, 0.9)
        e_py = le.loop_error(le.read_records(a), le.read_records(b), 0.1, 0.9)
        name = os.path.basename(a)[:-4]
        values[name] = e_cpp
        same = (math.isnan(e_cpp) and math.isnan(e_py)) or abs(e_cpp - e_py) <= 1e-12 * max(1.0, abs(e_cpp))
        check(same, "%s: C++ %.17g equals Python %.17g" % (name, e_cpp, e_py))
    check(values["ref"] == 0.0, "a run against itself: 0")
    check(abs(values["run"] - eps) < 1e-12, "psi scaled by 1+eps: loop error eps (%.3e)" % values["run"])
    refs = le.extract_loop(le.read_records(ref), 2)
    pts = le.loop_error_points(0.1, 0.9)
    norm = sum(le.branch_value(*refs[-1], s) ** 2 + le.branch_value(*refs[1], s) ** 2 for s in pts)
    expect = 0.05 * math.sqrt(41.0 / norm)
    check(abs(values["off"] - expect) < 1e-12, "offset 0.05 on the wetting branch: %.6e (closed form %.6e)" % (values["off"], expect))
    check(values["extra"] == 0.0, "an extra loop in the run does not count (last common loop: 2)")
    check(math.isnan(values["none"]), "no common loop: NaN")
    for k in range(2, len(sys.argv), 4):
        a, b, s_min, s_max = sys.argv[k], sys.argv[k + 1], float(sys.argv[k + 2]), float(sys.argv[k + 3])
        e_cpp = cpp(os.path.join(a, "retention.csv"), os.path.join(b, "retention.csv"), s_min, s_max)
        e_py = le.loop_error(le.read_records(a), le.read_records(b), s_min, s_max)
        check(math.isfinite(e_cpp) and abs(e_cpp - e_py) <= 1e-12 * max(1.0, e_cpp),
              "real runs %s vs %s: C++ %.17g, Python %.17g" % (os.path.basename(a), os.path.basename(b), e_cpp, e_py))

print("%d passed, %d failed" % (0 if failures else 1, 1 if failures else 0))
sys.exit(1 if failures else 0)
