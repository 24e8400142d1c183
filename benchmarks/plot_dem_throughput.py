"""Bar chart of benchmarks/dem_throughput.sh's CSV: particle-steps/s per core (CPU time) for
the whole compaction protocol and the dense frictional phase, per build and grain count."""
import csv
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1])))
labels = [f"{r['build']} N={r['grains']}" for r in rows]
x = range(len(rows))
fig, ax = plt.subplots(figsize=(7, 4))
w = 0.38
ax.bar([k - w / 2 for k in x], [float(r["protocol_cpu"]) for r in rows], w, label="whole protocol (CPU)")
ax.bar([k + w / 2 for k in x], [float(r["dense_cpu"]) for r in rows], w, label="dense frictional phase (CPU)")
ax.axhline(1e7, color="k", ls="--", lw=1, label="target 1e7")
ax.set_xticks(list(x))
ax.set_xticklabels(labels, rotation=20)
ax.set_ylabel("particle-steps / s per core")
loads = sorted(float(r["load1"]) for r in rows)
span = f"{loads[0]:.2f}" if loads[0] == loads[-1] else f"{loads[0]:.2f}–{loads[-1]:.2f}"
ax.set_title(f"DEM throughput (one core; load average {span})")
top = max(max(float(r["protocol_cpu"]), float(r["dense_cpu"])) for r in rows)
ax.set_ylim(0, 1.3 * max(top, 1e7))  # room for the legend above the bars
ax.legend(fontsize=8, ncol=3, loc="upper center")
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
