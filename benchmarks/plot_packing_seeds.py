"""Chart of benchmarks/packing_seeds.sh's CSV: DEM steps per seed and size, quenched packings
marked, failures (none expected) in red."""
import csv
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1])))
sizes = sorted({int(r["grains"]) for r in rows})
fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
for n in sizes:
    sel = [r for r in rows if int(r["grains"]) == n]
    seeds = [int(r["seed"]) for r in sel]
    steps = [float(r["dem_steps"] or "nan") for r in sel]
    secs = [float(r["packing_seconds"] or "nan") for r in sel]
    line, = axes[0].plot(seeds, steps, "o-", label=f"N = {n}")
    axes[1].plot(seeds, secs, "o-", color=line.get_color(), label=f"N = {n}")
    for r, s in zip(sel, steps):
        if r["status"] != "ok":
            axes[0].plot(int(r["seed"]), s if s == s else 0, "x", color="red", ms=10)
        elif int(r["quenches"] or 0) > 0:
            axes[0].plot(int(r["seed"]), s, "s", mfc="none", color="k", ms=10)
axes[0].set_xlabel("seed")
axes[0].set_ylabel("DEM steps (growth + relaxation)")
axes[0].set_title("squares: quenched; red x: failed", fontsize=9)
axes[1].set_xlabel("seed")
axes[1].set_ylabel("packing wall time [s]")
loads = [float(r["load1"]) for r in rows]
axes[1].set_title(f"load average {min(loads):.1f}-{max(loads):.1f} on 2 cores", fontsize=9)
for a in axes:
    a.legend(fontsize=8)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
