#!/usr/bin/env python3
"""Physics checks of contact-angle hysteresis on finished wetpack runs (issue 5).

Usage:
  hysteresis_checks.py RUN_FIXED_HOMOG RUN_DYN_HOMOG RUN_FIXED_BOUNDARY RUN_DYN_BOUNDARY
                       RUN_FIXED_BOUNDARY_HALF [RUN_WINDOW_0.4-0.6 RUN_WINDOW_0.2-0.8 RUN_WINDOW_0.1-0.9]

FIXED runs have theta_min = theta_max (45 deg), DYN runs 5-60 deg; HOMOG runs use
-load_mode homogeneous, BOUNDARY runs the fixed boundary flux at one -load_delta_p and
RUN_FIXED_BOUNDARY_HALF at half of it. All in the same window; RUN_DYN_HOMOG needs at least 3
loops (-scan_cycles 3) for check (f). The optional window runs are 5-60 deg under one loading
(RUN_WINDOW_0.4-0.6 may be RUN_DYN_HOMOG itself). Loop areas are those of the last complete loop
(benchmarks/study/loop_area.py).

The rate-dependent loop of boundary loading grows with the column height, so the BOUNDARY runs
should use a column as tall as the scene they stand for (the regression suite uses 1000 grains
in a 1:1:8.3333 box, 41.7 diameters like the default scene; the 500-grain 1:1:2.5 box is only
13.7 tall and its fixed-angle loop at the default strength is at noise level, which check (c)
then reports as a failure rather than pass vacuously).

Checks:
  (a) homogeneous: |area fixed| < 1 % of area 5-60 (no contact-angle hysteresis, no fronts);
  (b) boundary:    |area fixed| < 5 % of area 5-60 (rate-dependent loop kept small);
  (c) the fixed-angle boundary loop shrinks when the driving strength is halved, and the full-
      strength one stands above the quasi-static noise (> 5 x |area fixed, homogeneous|);
  (d) 5-60, every complete loop of RUN_DYN_HOMOG and RUN_DYN_BOUNDARY: drainage psi_bar above
      wetting psi_bar at S_r = 0.5 by more than 10 % of that loop's psi_bar range;
  (e) nesting at S_r = 0.45, 0.5, 0.55 (last loop of each window): drainage psi_bar
      0.4-0.6 <= 0.2-0.8 <= 0.1-0.9 and wetting psi_bar the other way round, each inequality
      allowed to fail by at most 0.1 % of the larger value (the two wide windows' branches
      coincide there once all angles sit at their limit);
  (f) the loop settles: in RUN_DYN_HOMOG, max |delta psi_bar| at matched S_r over both branches
      between loops 2 and 3 is smaller than between loops 1 and 2 and below 1 % of loop 3's
      psi_bar range.
One line per check, then "N passed, M failed"; exit status 1 on any failure, 2 on bad usage.
"""

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "benchmarks", "study"))
import loop_area as la  # noqa: E402

HOMOG_LIMIT = 0.01
BOUNDARY_LIMIT = 0.05
NOISE_FACTOR = 5.0
D_MARGIN = 0.10
E_S = (0.45, 0.5, 0.55)
E_TOL = 1e-3
F_LIMIT = 0.01

_cache = {}


def run_branches(run):
    if run not in _cache:
        _cache[run] = la.branches(la.read_run(run))
    return _cache[run]


def area(run):
    return la.loop_area(run_branches(run))


def ratio_check(fixed, dyn, limit):
    af, ad = area(fixed), area(dyn)
    if not ad["area"] > 0:
        return False, "5-60 loop area %.4g is not positive" % ad["area"]
    r = abs(af["area"]) / ad["area"]
    return r < limit, ("area 45-45 %.4g (abs) / area 5-60 %.4g = %.3g %% (limit %g %%; loops %d, %d)"
                       % (af["area"], ad["area"], 100 * r, 100 * limit, af["loop"], ad["loop"]))


def check_a(a):
    return ratio_check(a.fixed_homog, a.dyn_homog, HOMOG_LIMIT)


def check_b(a):
    return ratio_check(a.fixed_boundary, a.dyn_boundary, BOUNDARY_LIMIT)


def check_c(a):
    full, half = area(a.fixed_boundary)["area"], area(a.fixed_boundary_half)["area"]
    noise = abs(area(a.fixed_homog)["area"])
    ok = half < full and full > NOISE_FACTOR * noise
    return ok, ("area 45-45 at full strength %.4g, at half %.4g (factor %.3g); quasi-static noise "
                "%.3g (need full > %g x noise)" % (full, half, full / half if half else float("inf"),
                                                    noise, NOISE_FACTOR))


def check_d(a):
    ok, parts = True, []
    for name, run in (("homogeneous", a.dyn_homog), ("boundary", a.dyn_boundary)):
        bs = run_branches(run)
        loops = la.complete_loops(bs)
        if not loops:
            return False, "%s: no complete loop" % run
        for k in loops:
            d, w = la.loop_values(bs, k, 0.5)
            rng = la.loop_range(bs, k)
            if d is None or w is None:
                ok = False
                parts.append("%s loop %d misses S_r 0.5" % (name, k))
                continue
            margin = (d - w) / rng
            ok = ok and margin > D_MARGIN
            parts.append("%s loop %d: %.4g - %.4g = %.3g %% of range %.4g"
                         % (name, k, d, w, 100 * margin, rng))
    return ok, "drainage - wetting psi_bar at S_r 0.5 (need > %g %%): " % (100 * D_MARGIN) + "; ".join(parts)


def check_e(a):
    runs = a.windows
    vals = []
    for run in runs:
        bs = run_branches(run)
        k = la.last_complete_loop(bs)
        vals.append([la.loop_values(bs, k, s) for s in E_S])
    ok, worst, parts = True, 0.0, []
    for i, s in enumerate(E_S):
        drain = [v[i][0] for v in vals]
        wet = [v[i][1] for v in vals]
        if None in drain or None in wet:
            return False, "a window run misses S_r %g" % s
        # drainage rises with the window, wetting falls: violation > 0 means out of order.
        for lo, hi in ((drain[0], drain[1]), (drain[1], drain[2]), (wet[1], wet[0]), (wet[2], wet[1])):
            v = (lo - hi) / max(abs(lo), abs(hi))
            worst = max(worst, v)
            ok = ok and v <= E_TOL
        parts.append("S_r %g drainage %.5g <= %.5g <= %.5g, wetting %.5g >= %.5g >= %.5g"
                     % (s, drain[0], drain[1], drain[2], wet[0], wet[1], wet[2]))
    return ok, ("; ".join(parts) + "; worst violation %.2g (relative, tolerance %g)" % (worst, E_TOL))


def check_f(a):
    bs = run_branches(a.dyn_homog)
    loops = la.complete_loops(bs)
    if len(loops) < 3 or loops[:3] != [1, 2, 3]:
        return False, "%s: needs loops 1-3, has %s" % (a.dyn_homog, loops)
    d12, d23 = la.loop_difference(bs, 1, 2), la.loop_difference(bs, 2, 3)
    rng = la.loop_range(bs, 3)
    ok = d23 < d12 and d23 < F_LIMIT * rng
    return ok, ("max |delta psi_bar| loops 1-2 %.4g, loops 2-3 %.4g = %.3g %% of range %.4g (limit %g %%)"
                % (d12, d23, 100 * d23 / rng, rng, 100 * F_LIMIT))


CHECKS = [
    ("a", "homogeneous fixed-angle loop < 1 % of 5-60", check_a),
    ("b", "boundary fixed-angle loop < 5 % of 5-60", check_b),
    ("c", "fixed-angle boundary loop shrinks at half strength", check_c),
    ("d", "5-60 drainage above wetting at S_r 0.5", check_d),
    ("e", "nested loops 0.4-0.6 / 0.2-0.8 / 0.1-0.9", check_e),
    ("f", "successive loops settle", check_f),
]


class Args:
    pass


def main(argv):
    if len(argv) not in (5, 8):
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    a = Args()
    a.fixed_homog, a.dyn_homog, a.fixed_boundary, a.dyn_boundary, a.fixed_boundary_half = argv[:5]
    a.windows = argv[5:] if len(argv) == 8 else None
    passed = failed = 0
    for tag, title, fn in CHECKS:
        if tag == "e" and a.windows is None:
            print("SKIP (%s) %s: no window runs given" % (tag, title))
            continue
        try:
            ok, detail = fn(a)
        except (la.LoopError, OSError, ValueError, KeyError, ZeroDivisionError) as exc:
            ok, detail = False, "error: %s" % exc
        print("%s (%s) %s: %s" % ("PASS" if ok else "FAIL", tag, title, detail))
        passed += ok
        failed += not ok
    print("%d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
