#!/usr/bin/python3
"""Step-size history of a run (issue 13 part 3: the default scene with -water_area toroidal).

    plot_steps.py RUN_DIR OUT.png

Plots dt and Newton iterations per accepted step against time, with S_r, from retention.csv,
and prints steps, min/median dt, total Newton iterations and the run's area fallbacks line.
"""
import csv
import os
import statistics
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

run, out = sys.argv[1], sys.argv[2]
rows = list(csv.DictReader(l for l in open(os.path.join(run, "retention.csv")) if not l.startswith("#")))
t = [float(r["time"]) for r in rows]
dt = [float(r["dt"]) for r in rows]
its = [int(r["snes_its"]) for r in rows]
sr = [float(r["Sr"]) for r in rows]
fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
ax[0].semilogy(t, dt, ".-", ms=2, lw=0.7)
ax[0].set_ylabel("accepted dt")
ax[0].set_title("-water_area toroidal (C1 blend): step sizes, %d steps" % len(rows))
a2 = ax[1].twinx()
ax[1].plot(t, its, ".", ms=2, color="tab:gray")
ax[1].set_ylabel("Newton iterations")
a2.plot(t, sr, "-", color="tab:blue", lw=1)
a2.set_ylabel("S_r", color="tab:blue")
ax[1].set_xlabel("time")
fig.tight_layout()
fig.savefig(out, dpi=110)
print("steps %d, dt min %.4g median %.4g max %.4g, Newton iterations %d, final time %.1f" %
      (len(rows), min(dt[1:]), statistics.median(dt), max(dt), sum(its), t[-1]))
