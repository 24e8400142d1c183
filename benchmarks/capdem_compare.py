#!/usr/bin/python3
"""The capdem scene against the authors' code on its own packing (issue 13, part 1).

  benchmarks/capdem_compare.py SCENE_DIR [--out DIR]
  benchmarks/capdem_compare.py --run [--out DIR]     (runs the scene first: ~10-20 min)

SCENE_DIR is the output of `wetpack -options_file inputs/capdem.opts` (sub-directories
w0.1-0.9_t5-60, w0.4-0.6_t5-60 and w0.4-0.6_t45-45). Writes capdem_compare.csv (one row per
reference value: window, quantity, S_r, authors', wetpack's, relative difference) and
capdem_compare.png (the loops with the authors' points), and prints per window the RMS of
(simulated/authors' - 1) over the listed psi points, the branch durations and the loop areas.

The authors' numbers are those of issue 13 (their code as published, one thread, its packing,
dt 0.0030046, gravity 1e-8, boundary driving dp = 0.01). "First wetting" is read as the first
wetting branch 0.5 -> 0.9; its value at S_r 0.5 is its starting point, where the state jumps
from the uniform initial water (wetpack's psi_bar there is its initial transient), so that
point is tabulated but left out of the RMS, and said so.
"""
import argparse
import csv
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "study"))
import loop_area  # noqa: E402  (benchmarks/study/loop_area.py)

AUTHORS = {
    "w0.1-0.9_t5-60": {
        "drainage": {0.15: 32.1, 0.3: 16.2, 0.5: 9.49, 0.7: 6.33, 0.85: 4.47},
        "first_wetting": {0.5: 2.83, 0.7: 1.65, 0.85: 0.26},
        "duration_first_wetting": 950.0,
        "duration_drainage": 1108.0,
    },
    "w0.4-0.6_t5-60": {"wetting": {0.5: 2.96}, "drainage": {0.5: 8.59}, "area": 0.46},
    "w0.4-0.6_t45-45": {"area": 0.163},
}


def branch(rows, cycle, phase):
    return [(r["Sr"], r["psi_bar"], r["time"]) for r in rows if r["cycle"] == cycle and r["phase"] == phase]



def at(points, S):
    """psi_bar where the branch polyline first crosses S_r = S (linear between rows)."""
    for (s0, p0, _), (s1, p1, _) in zip(points, points[1:]):
        if (s0 - S) * (s1 - S) <= 0 and s0 != s1:
            return p0 + (p1 - p0) * (S - s0) / (s1 - s0)
    return float("nan")


def compare(scene):
    table, summary = [], {}
    for run, ref in AUTHORS.items():
        path = os.path.join(scene, run)
        rows = loop_area.read_run(path)
        errs = []
        first_wet, drain, wet = branch(rows, 0, "wetting"), branch(rows, 1, "drainage"), branch(rows, 1, "wetting")
        for key, pts in (("drainage", drain), ("first_wetting", first_wet), ("wetting", wet)):
            for S, a in ref.get(key, {}).items():
                v = at(pts, S)
                start = key == "first_wetting" and abs(S - pts[0][0]) < 1e-9
                table.append([run, key + (" (start point, not in RMS)" if start else ""), S, a, v, v / a - 1])
                if not start:
                    errs.append(v / a - 1)
        for key, pts in (("duration_first_wetting", first_wet), ("duration_drainage", drain)):
            if key in ref:
                d = pts[-1][2] - pts[0][2]
                table.append([run, key, "", ref[key], d, d / ref[key] - 1])
        if "area" in ref:
            a = loop_area.loop_area(rows)["area"]
            table.append([run, "loop_area", "", ref["area"], a, a / ref["area"] - 1])
        summary[run] = math.sqrt(sum(e * e for e in errs) / len(errs)) if errs else float("nan")
    return table, summary


def plot(scene, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.4))
    for ax, run in zip(axes, AUTHORS):
        rows = loop_area.read_run(os.path.join(scene, run))
        for (cycle, phase, style, label) in ((0, "wetting", ":", "first wetting"), (1, "drainage", "-", "drainage"),
                                             (1, "wetting", "--", "wetting")):
            pts = branch(rows, cycle, phase)
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], style, label="wetpack " + label)
        ref = AUTHORS[run]
        for key, marker in (("drainage", "v"), ("first_wetting", "^"), ("wetting", "^")):
            if key in ref:
                ax.plot(list(ref[key]), list(ref[key].values()), marker, color="k", ms=7,
                        label="authors' code, " + key.replace("_", " "))
        ax.set_title(run.replace("_t", ", theta ").replace("w", "window ", 1) + " deg")
        ax.set_xlabel("S_r")
        ax.set_ylabel("psi_bar = psi d / gamma")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_yscale("symlog", linthresh=1.0)
    fig.suptitle("capdem scene (limiters on) against the authors' code on its packing")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?", help="output directory of the capdem scene")
    ap.add_argument("--run", action="store_true", help="run the scene first (into OUT/capdem_scene)")
    ap.add_argument("--out", default=os.path.join(HERE, "results"), help="where the CSV and PNG go")
    ap.add_argument("--wetpack", default=os.path.join(HERE, "..", "build", "wetpack"))
    a = ap.parse_args()
    scene = a.scene
    if a.run:
        scene = os.path.join(a.out, "capdem_scene")
        subprocess.run([a.wetpack, "-options_file", os.path.join(HERE, "..", "inputs", "capdem.opts"), "-quiet",
                        "-output_plots", "0", "-output_dir", scene, "-overwrite"], check=True,
                       cwd=os.path.join(HERE, ".."))
    if not scene:
        ap.error("give SCENE_DIR or --run")
    try:
        table, summary = compare(scene)
    except (loop_area.LoopError, OSError, IndexError) as e:
        print("capdem_compare: error: %s" % e, file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)
    csv_path = os.path.join(a.out, "capdem_compare.csv")
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "quantity", "Sr", "authors", "wetpack", "relative_difference"])
        for r in table:
            w.writerow([r[0], r[1], r[2], r[3], "%.4g" % r[4], "%+.3f" % r[5]])
    png = os.path.join(a.out, "capdem_compare.png")
    plot(scene, png)
    for r in table:
        print("%-16s %-42s %5s authors %8.4g wetpack %8.4g  %+.3f" % tuple(r))
    for run, rms in summary.items():
        print("%s: RMS of (simulated/authors' - 1) over the psi points = %.3f" % (run, rms))
    print("wrote %s and %s" % (csv_path, png))
    return 0


if __name__ == "__main__":
    sys.exit(main())
