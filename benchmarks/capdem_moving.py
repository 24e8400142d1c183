#!/usr/bin/python3
"""Moving-grain runs of the authors' setting against their published numbers (issue 13).

  benchmarks/capdem_moving.py LABEL=DIR[,DIR2] ... [--capdem-history FILE] [--out DIR]

Each LABEL=DIR is a wetpack run of the 0.1-0.9 window (README "The authors' contact law"):
DIR holds the first wetting (`-scan_cycles 0`), DIR2, when given, its drainage continued from
the turning snapshot (`-scan_cycles 1 -initial_state DIR/snapshots/state_NNNN.h5`). Prints
and writes capdem_moving.csv: per run psi_bar and the time at the first-wetting points S_r
0.6, 0.7, 0.8, 0.85 and the drainage points 0.85, 0.7, 0.5, 0.3, 0.15, the branch durations,
the number of row-to-row rises of psi_bar above 0.05 along the first wetting, and the
RMS of (simulated/authors' - 1) over the seven psi points of issue 13 (first wetting
0.7 and 0.85, drainage 0.85 to 0.15; S_r 0.5 of the first wetting is its starting transient
and left out, as benchmarks/capdem_compare.py does). With --h5-describe and --packing also the grain displacement at
S_r 0.7 (median, 99th percentile, largest; from the run's stage frame against the packing
file). Writes capdem_moving.png: psi_bar
against S_r and S_r against time, with the authors' points and, with --capdem-history, the
first wetting of the authors' code run here (its `ahistory` file: time in column 1, S in 7,
psi/gamma in 8).
"""
import argparse
import csv
import math
import os
import sys

# The authors' code as published (issue 13): first wetting 0.5 -> 0.9 in 950 time units (947
# measured here from their run), drainage 0.9 -> 0.1 in 1108; psi/gamma at these S_r. The
# first-wetting values at 0.6 and 0.8 come from their code run here (one thread, as
# published), README "The authors' code, run here".
FIRST_WETTING = {0.6: 3.42, 0.7: 1.653, 0.8: 0.605, 0.85: 0.257}
DRAINAGE = {0.85: 4.47, 0.7: 6.33, 0.5: 9.49, 0.3: 16.2, 0.15: 32.1}
RMS_WETTING = (0.7, 0.85)  # the first-wetting points (0.5 is the starting transient)
DURATION = {"first_wetting": 947.0, "drainage": 1108.0}


def read_rows(path):
    with open(os.path.join(path, "retention.csv")) as f:
        return [{"time": float(r["time"]), "phase": r["phase"], "cycle": int(r["cycle"]),
                 "Sr": float(r["Sr"]), "psi_bar": float(r["psi_bar"])} for r in csv.DictReader(f)]


def first_crossing(points, S, upward):
    """(time, psi_bar) where S_r first passes S (linear between rows), or None."""
    for a, b in zip(points, points[1:]):
        if (a["Sr"] < S <= b["Sr"]) if upward else (a["Sr"] > S >= b["Sr"]):
            w = (S - a["Sr"]) / (b["Sr"] - a["Sr"])
            return a["time"] + w * (b["time"] - a["time"]), a["psi_bar"] + w * (b["psi_bar"] - a["psi_bar"])
    return None


def branches(dirs):
    rows = read_rows(dirs[0])
    wet = [r for r in rows if r["phase"] == "wetting" and r["cycle"] == 0]
    dry = []
    if len(dirs) > 1:
        later = read_rows(dirs[1])
        cyc = min((r["cycle"] for r in later if r["phase"] == "drainage"), default=None)
        dry = [r for r in later if r["phase"] == "drainage" and r["cycle"] == cyc]
    return wet, dry


def evaluate(wet, dry):
    out = {"first_wetting": {}, "drainage": {}}
    for S in FIRST_WETTING:
        out["first_wetting"][S] = first_crossing(wet, S, True)
    for S in DRAINAGE:
        out["drainage"][S] = first_crossing(dry, S, False) if dry else None
    dur = {}
    if wet:
        end = first_crossing(wet, 0.9 - 1e-6, True)
        dur["first_wetting"] = (end[0] - wet[0]["time"]) if end else None
    if dry:
        end = first_crossing(dry, 0.1 + 1e-6, False)
        dur["drainage"] = (end[0] - dry[0]["time"]) if end else None
    # Row-to-row rises of psi_bar above 0.05 along the first wetting (README: one per
    # re-tessellation on -mech_retess_fraction).
    dur["jumps"] = sum(1 for a, b in zip(wet, wet[1:]) if b["psi_bar"] - a["psi_bar"] > 0.05)
    errs = [out["first_wetting"][S][1] / FIRST_WETTING[S] - 1.0 for S in RMS_WETTING
            if out["first_wetting"][S]]
    errs += [out["drainage"][S][1] / DRAINAGE[S] - 1.0 for S in DRAINAGE if out["drainage"][S]]
    n = len(RMS_WETTING) + len(DRAINAGE)
    rms = math.sqrt(sum(e * e for e in errs) / len(errs)) if len(errs) == n else None
    return out, dur, rms


def displacement_at_07(run, describe, packing):
    """median, 99th percentile and largest |x - x_packing| of the grains in RUN's stage frame at
    S_r 0.7 (runs with -mech_settle false start from the packing file), minimum image in the
    packing's periodic box, or None without that frame."""
    import subprocess
    import numpy as np
    frame = os.path.join(run, "stages", "frame_wetting_c0_S0.70.h5")
    if not os.path.isfile(frame):
        return None

    def values(dataset):
        out = subprocess.run([describe, "--values", frame, dataset], check=True, capture_output=True,
                             text=True).stdout
        return out.split("\t", 1)[1].split()
    ids = np.array(values("/grains/id"), dtype=int)
    x = np.array(values("/mech/position"), dtype=float).reshape(-1, 3)
    with open(packing) as f:
        head = f.readline().split()
    box = np.array([float(v) for v in head[head.index("box") + 1:head.index("box") + 4]])
    p = np.loadtxt(packing, delimiter=",", skiprows=2)[:, :3]
    d = x - p[ids]
    d -= box * np.round(d / box)
    n = np.linalg.norm(d, axis=1)
    return float(np.median(n)), float(np.percentile(n, 99)), float(n.max())


def read_history(path):
    t, S, psi = [], [], []
    with open(path) as f:
        for line in f:
            v = line.split()
            if len(v) >= 8:
                t.append(float(v[0]))
                S.append(float(v[6]))
                psi.append(float(v[7]))
    return t, S, psi


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="LABEL=DIR[,DIR2]")
    ap.add_argument("--capdem-history", help="the authors' code's ahistory of the same window")
    ap.add_argument("--out", default=".", help="directory of capdem_moving.csv and .png")
    ap.add_argument("--h5-describe", help="wetpack_h5_describe (build/tests/outputs/): with --packing, "
                    "the grain displacement at S_r 0.7 of each run's stage frame")
    ap.add_argument("--packing", help="the packing file the runs started from (its '# box Lx Ly Lz' line)")
    a = ap.parse_args(argv)
    runs = []
    for spec in a.runs:
        if "=" not in spec:
            sys.exit(f"capdem_moving.py: '{spec}' is not LABEL=DIR[,DIR2]")
        label, dirs = spec.split("=", 1)
        dirs = dirs.split(",")
        for d in dirs:
            if not os.path.isfile(os.path.join(d, "retention.csv")):
                sys.exit(f"capdem_moving.py: {d}: no retention.csv")
        disp = displacement_at_07(dirs[0], a.h5_describe, a.packing) if a.h5_describe and a.packing else None
        runs.append((label, *branches(dirs), disp))
    os.makedirs(a.out, exist_ok=True)
    table = os.path.join(a.out, "capdem_moving.csv")
    with open(table, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "branch", "Sr", "time", "psi_bar", "authors_psi", "relative"])
        for label, wet, dry, disp in runs:
            out, dur, rms = evaluate(wet, dry)
            line = [label]
            for br, ref in (("first_wetting", FIRST_WETTING), ("drainage", DRAINAGE)):
                for S, v in out[br].items():
                    if v is None:
                        w.writerow([label, br, S, "", "", ref[S], ""])
                        continue
                    w.writerow([label, br, S, f"{v[0]:.1f}", f"{v[1]:.4g}", ref[S], f"{v[1] / ref[S] - 1:+.4f}"])
                    line.append(f"{br[0]}{S}: {v[1]:.3g} at t {v[0]:.0f}")
            jumps = dur.pop("jumps")
            w.writerow([label, "psi_jumps_first_wetting", "", "", jumps, "", ""])
            line.append(f"{jumps} psi jumps > 0.05")
            for br, d in dur.items():
                if d is not None:
                    w.writerow([label, "duration_" + br, "", f"{d:.1f}", "", DURATION[br], f"{d / DURATION[br] - 1:+.4f}"])
                    line.append(f"{br} {d:.0f} ({d / DURATION[br] - 1:+.0%})")
            if disp is not None:
                for name, v in zip(("median", "p99", "max"), disp):
                    w.writerow([label, f"displacement_S0.7_{name}", 0.7, "", f"{v:.4f}", "", ""])
                line.append("displacement at 0.7 (median / 99th percentile / max) %.3f / %.3f / %.3f d" % disp)
            if rms is not None:
                w.writerow([label, "rms", "", "", f"{rms:.4f}", "", ""])
                line.append(f"RMS {rms:.3f}")
            print("; ".join(line))
    print(f"wrote {table}")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax1, ax3, ax2) = plt.subplots(1, 3, figsize=(17, 5))
    if a.capdem_history:
        t, S, psi = read_history(a.capdem_history)
        for ax in (ax1, ax3):
            ax.plot(S, psi, color="k", lw=1.5, zorder=5, label="authors' code, run here (first wetting)")
        ax2.plot(t, S, color="k", lw=1.5, zorder=5, label="authors' code, run here")
    for ax in (ax1, ax3):
        ax.plot(list(FIRST_WETTING), list(FIRST_WETTING.values()), "^", color="k", mfc="w", mew=1.5, ms=8, zorder=6, label="authors: first wetting")
        ax.plot(list(DRAINAGE), list(DRAINAGE.values()), "v", color="k", mfc="w", mew=1.5, ms=8, zorder=6, label="authors: drainage")
    colors = ["tab:blue", "tab:orange", "tab:green", "tab:purple", "tab:brown", "tab:cyan"]
    for n, (label, wet, dry, _) in enumerate(runs):
        line, = ax1.plot([r["Sr"] for r in wet], [r["psi_bar"] for r in wet], lw=1.2, label=label,
                         color=colors[n % len(colors)])
        ax3.plot([r["Sr"] for r in wet], [r["psi_bar"] for r in wet], lw=1.2, color=line.get_color(), label=label)
        t0 = wet[0]["time"] if wet else 0.0
        ax2.plot([r["time"] - t0 for r in wet], [r["Sr"] for r in wet], lw=1.2, color=line.get_color(), label=label)
        if dry:
            ax1.plot([r["Sr"] for r in dry], [r["psi_bar"] for r in dry], lw=1.2, color=line.get_color(), ls="--")
            ax2.plot([r["time"] - t0 for r in dry], [r["Sr"] for r in dry], lw=1.2, color=line.get_color(), ls="--")
    ax2.axvline(DURATION["first_wetting"], color="k", lw=0.6, ls=":")
    ax2.axvline(DURATION["first_wetting"] + DURATION["drainage"], color="k", lw=0.6, ls=":")
    ax1.set_xlabel("S_r")
    ax1.set_ylabel("psi_bar / gamma")
    ax1.set_ylim(-1.5, 35)
    ax1.set_title("retention: first wetting (solid), drainage (dashed)")
    ax1.legend(fontsize=7, loc="upper right")
    ax3.set_xlim(0.55, 0.91)
    ax3.set_ylim(-1.0, 4.5)
    ax3.axhline(0.0, color="k", lw=0.5)
    ax3.set_xlabel("S_r")
    ax3.set_ylabel("psi_bar / gamma")
    ax3.set_title("the first wetting, enlarged")
    ax2.set_xlabel("time since the run's start (dotted: the authors' branch ends)")
    ax2.set_ylabel("S_r")
    ax2.set_title("saturation against time")
    ax2.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    png = os.path.join(a.out, "capdem_moving.png")
    fig.savefig(png, dpi=110)
    print(f"wrote {png}")


if __name__ == "__main__":
    main(sys.argv[1:])
