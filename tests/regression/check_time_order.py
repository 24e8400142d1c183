#!/usr/bin/env python3
"""Fixed-step time convergence of the loop with moving contact angles that start mid-range
(-water_theta_initial 45 in 0-170 deg: no bridge reaches a clamp in the 0.45-0.55 window).
The loop error between DT and DT/2 must fall at least MIN_RATIO times per halving, as with a
fixed angle (measured 3.8x and 3.5x; started at the clamp theta_min the same runs give 1.7x and
1.8x: README "Fixed-step convergence and its cause").
Usage: check_time_order.py MIN_RATIO RUN_DT RUN_DT/2 RUN_DT/4 [...]"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src", "plot"))
import loop_error  # noqa: E402  (src/plot/loop_error.py, the twin of scene/loop_error.cpp)


def main(argv):
    min_ratio, runs = float(argv[1]), argv[2:]
    records = [loop_error.read_records(r) for r in runs]
    errors = [loop_error.loop_error(a, b, 0.45, 0.55) for a, b in zip(records, records[1:])]
    ratios = [e0 / e1 for e0, e1 in zip(errors, errors[1:])]
    print("loop error between DT and DT/2: " + ", ".join("%.3g" % e for e in errors)
          + "; ratios per halving " + ", ".join("%.2f" % r for r in ratios))
    failures = []
    if not errors or not all(0.0 < e < 0.01 for e in errors):
        failures.append("errors between halvings %r not in (0, 1 %%)" % errors)
    if not ratios or min(ratios) < min_ratio:
        failures.append("order below %.2f per halving" % min_ratio)
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
