#!/usr/bin/python3
"""fit_hysteresis.py recovers known van Genuchten parameters from a synthetic 0.1-0.9 loop
(issue 13 part 4): each of alpha_d, n_d, alpha_w, n_w within 1 %, with S_res fixed, with
S_res bounded, and with a shared n; a scene layout with a 0.4-0.6 window gets a prediction
and a loop error; bad input is one line and exit status 2.

    check_fit_hysteresis.py WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "..", "..", "src", "plot", "fit_hysteresis.py")
sys.path.insert(0, os.path.dirname(SCRIPT))
import fit_hysteresis as fh  # noqa: E402


def write_loop(path, ad, nd, aw, nw, sr, s1=0.1, s2=0.9):
    os.makedirs(path, exist_ok=True)
    rows = ["time,phase,cycle,Sr,psi_bar"]
    t = 0.0
    for s in np.linspace(0.5, s2, 20):
        rows.append("%g,wetting,0,%.17g,%.17g" % (t, s, fh.vg_inverse(s, aw, nw, sr, 1.0)))
        t += 1
    for s in np.linspace(s2, s1, 60)[1:]:
        rows.append("%g,drainage,1,%.17g,%.17g" % (t, s, fh.vg_inverse(s, ad, nd, sr, 1.0)))
        t += 1
    for s in np.linspace(s1, s2, 60)[1:]:
        rows.append("%g,wetting,1,%.17g,%.17g" % (t, s, fh.vg_inverse(s, aw, nw, sr, 1.0)))
        t += 1
    with open(os.path.join(path, "retention.csv"), "w") as f:
        f.write("\n".join(rows) + "\n")


def run(args):
    return subprocess.run(["/usr/bin/python3", SCRIPT] + args, capture_output=True, text=True)


def close(a, b, tol=0.01):
    return abs(a / b - 1.0) <= tol


def main():
    work = sys.argv[1]
    shutil.rmtree(work, ignore_errors=True)
    fails = []
    truth = dict(alpha_d=0.18, n_d=3.2, alpha_w=0.42, n_w=2.6, S_res=0.04)
    write_loop(os.path.join(work, "a"), truth["alpha_d"], truth["n_d"], truth["alpha_w"], truth["n_w"], truth["S_res"])
    for extra, tag in ((["--s-res", "0.04"], "fixed"), (["--s-res-bounds", "0,0.08"], "bounded")):
        r = run([os.path.join(work, "a"), "--no-plot", "--out", os.path.join(work, "out_" + tag)] + extra)
        if r.returncode != 0:
            fails.append("%s: exit %d %s" % (tag, r.returncode, r.stderr))
            continue
        p = json.load(open(os.path.join(work, "out_" + tag, "hysteresis_fit.json")))
        for k in ("alpha_d", "n_d", "alpha_w", "n_w"):
            if not close(p[k], truth[k]):
                fails.append("%s: %s %.6g, expected %.6g" % (tag, k, p[k], truth[k]))
        if tag == "bounded" and "S_res_correlation" not in p:
            fails.append("bounded: no S_res correlation reported")
        txt = open(os.path.join(work, "out_" + tag, "hysteresis_fit.txt")).read()
        for name in ("alpha_d", "alpha_w", "n_d", "n_w", "S_l_min", "S_gr_max", "ALPHA", "LIQUID_RESIDUAL_SATURATION", "QsW", "AlphaW"):
            if name not in txt:
                fails.append("%s: %s missing from the parameter file" % (tag, name))
    # Shared n, scene layout with a 0.4-0.6 window predicted.
    scene = os.path.join(work, "scene")
    write_loop(os.path.join(scene, "w0.1-0.9_t5-60"), 0.2, 3.0, 0.5, 3.0, 0.0)
    write_loop(os.path.join(scene, "w0.4-0.6_t5-60"), 0.2, 3.0, 0.5, 3.0, 0.0, 0.4, 0.6)
    r = run([scene, "--shared-n", "--material", "dury_water"])
    if r.returncode != 0:
        fails.append("shared-n: exit %d %s" % (r.returncode, r.stderr))
    else:
        p = json.load(open(os.path.join(scene, "hysteresis_fit.json")))
        for k, v in (("alpha_d", 0.2), ("n_d", 3.0), ("alpha_w", 0.5), ("n_w", 3.0)):
            if not close(p[k], v):
                fails.append("shared-n: %s %.6g, expected %g" % (k, p[k], v))
        if "0.4-0.6" not in p["predictions"] or not np.isfinite(p["predictions"]["0.4-0.6"]["loop_error"]):
            fails.append("shared-n: no finite loop error for the 0.4-0.6 prediction")
        if not os.path.isfile(os.path.join(scene, "hysteresis_fit.png")):
            fails.append("no PNG")
        # SI: alpha [1/Pa] = alpha_bar d / gamma for Dury water (d 0.27 mm, gamma 0.07025).
        if not close(p["si"]["alpha_d_per_Pa"], p["alpha_d"] * 0.27e-3 / 0.07025, 1e-12):
            fails.append("SI conversion")
    for bad in (["--material", "nosuch"], ["--d-mean", "1e-3"]):
        r = run([os.path.join(work, "a")] + bad)
        lines = [l for l in r.stderr.splitlines() if l.strip()]
        if r.returncode != 2 or len(lines) != 1 or "Traceback" in r.stderr:
            fails.append("bad input %s: exit %d, stderr %r" % (bad, r.returncode, r.stderr))
    for f in fails:
        print("FAIL:", f)
    print("fit_hysteresis: %d failures" % len(fails))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
