#!/usr/bin/python3
"""Frozen against quasistatic grains on the fig3b 0.1-0.9 loop (issue: coupled mechanics).

    benchmarks/mech_compare.py [--wetpack build/wetpack] [--out benchmarks/results/mech_fig3b]
                               [--extra "-packing_n 500 ..."]

Runs `wetpack -options_file inputs/fig3b.opts -scene_run 0` twice, with -mech_mode frozen and
-mech_mode quasistatic (each in its own directory under --out), then prints and writes
mech_compare.csv (loop error of the quasistatic loop against the frozen one, largest
displacements, DEM steps, wall time of each run) and mech_compare.png (both loops, and p_eff,
p_cap against S_r). The processes are started with an argument vector (no shell).
"""
import argparse
import csv
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "src", "plot"))
import loop_error  # noqa: E402


def run(wetpack, mode, out, extra):
    argv = [wetpack, "-options_file", os.path.join(HERE, "..", "inputs", "fig3b.opts"), "-scene_run", "0",
            "-mech_mode", mode, "-output_dir", os.path.join(out, mode), "-overwrite", "-quiet",
            "-output_plots", "0"] + extra
    t0 = time.time()
    subprocess.run(argv, check=True)
    return time.time() - t0


def rows(path):
    with open(os.path.join(path, "retention.csv")) as f:
        return list(csv.DictReader(f))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wetpack", default=os.path.join(HERE, "..", "build", "wetpack"))
    ap.add_argument("--out", default=os.path.join(HERE, "results", "mech_fig3b"))
    ap.add_argument("--extra", default="", help="more wetpack options, split on blanks")
    ap.add_argument("--skip-runs", action="store_true", help="only analyse existing run directories")
    a = ap.parse_args()
    extra = a.extra.split()
    os.makedirs(a.out, exist_ok=True)
    wall = {}
    for mode in ("frozen", "quasistatic"):
        wall[mode] = float("nan") if a.skip_runs else run(a.wetpack, mode, a.out, extra)
    fz, qs = (os.path.join(a.out, m) for m in ("frozen", "quasistatic"))
    err = loop_error.loop_error(loop_error.read_records(qs), loop_error.read_records(fz))
    q = rows(qs)
    res = dict(loop_error=err,
               max_displacement_d=max(float(r["max_displacement"]) for r in q),
               max_displacement_skeleton_d=max(float(r["max_displacement_skeleton"]) for r in q),
               dem_steps=sum(int(float(r["dem_steps"])) for r in q),
               steps=len(q) - 1, wall_frozen_s=wall["frozen"], wall_quasistatic_s=wall["quasistatic"])
    with open(os.path.join(a.out, "mech_compare.csv"), "w") as f:
        w = csv.DictWriter(f, fieldnames=list(res))
        w.writeheader()
        w.writerow(res)
    for k, v in res.items():
        print(f"{k}: {v:.6g}" if isinstance(v, float) else f"{k}: {v}")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("no matplotlib: no PNG")
        return 0
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for path, label, style in ((fz, "frozen", "-"), (qs, "quasistatic", "--")):
        t = rows(path)
        ax[0].plot([float(r["Sr"]) for r in t], [float(r["psi_bar"]) for r in t], style, label=label, lw=1)
    ax[0].set_xlabel("S_r")
    ax[0].set_ylabel("psi_bar")
    ax[0].set_title(f"fig3b 0.1-0.9: loop error {100 * err:.2f} %")
    ax[0].legend()
    S = [float(r["Sr"]) for r in q]
    ax[1].plot(S, [float(r["p_eff"]) for r in q], label="p_eff (contacts)", lw=1)
    ax[1].plot(S, [float(r["p_cap"]) for r in q], label="p_cap", lw=1)
    ax[1].plot(S, [float(r["p_net"]) for r in q], label="p_net = p_eff - p_cap - p_air", lw=1)
    ax[1].set_xlabel("S_r")
    ax[1].set_ylabel("mean stress (compression positive)")
    ax[1].set_title("quasistatic grains")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    png = os.path.join(a.out, "mech_compare.png")
    fig.savefig(png, dpi=110)
    print("wrote", png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
