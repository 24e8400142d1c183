#!/usr/bin/python3
"""Fixed-step time convergence of the loop, and what slows it (README: the loop error falls
only about 1.3x per halving of a fixed step instead of 2x).

    /usr/bin/python3 benchmarks/speed/dt_convergence.py [--n 500] [--dts 8,4,2,1,0.5,0.25] [--tiny]

Homogeneous loading (dS_r/dt = 0.001), window 0.45-0.55, one loop, -dt_adapt 0 at each DT
(-scan_dt_after_turn 100: no cap after a turning point), for variants that switch off one
suspect at a time:
  dynamic   theta 5-60 (the default model): angles move and are clamped at 5 and 60 deg;
  free      theta 0-170: angles move but (almost) never reach a clamp in this window;
  fixed45   theta 45-45: no angle dynamics, no clamp;
  free-from-0.45  theta 0-170 starting at S = 0.45: the angles start at 0 and grow in the
            first wetting, so the lower clamp is reached only near the end of the drainage;
  mid-45    theta 0-170 starting at 45 deg (-water_theta_initial): no bridge reaches a clamp.
Per run the number of bridges whose angle sits on a clamp cannot be read from the outputs;
the variants separate the causes instead. Bridge counts at the end are in run.log.
Loop error (src/plot/loop_error.py) of DT against DT/2 and against the finest DT.
CSV/PNG: benchmarks/results/dt_convergence.*
"""
import math
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wpbench as wb  # noqa: E402

VARIANTS = {"dynamic 5-60": ["-water_theta_min", "5", "-water_theta_max", "60"],
            "free 0-170": ["-water_theta_min", "0", "-water_theta_max", "170"],
            "fixed 45": ["-water_theta_min", "45", "-water_theta_max", "45"],
            "free-from-0.45 0-170": ["-water_theta_min", "0", "-water_theta_max", "170", "-scan_s_initial", "0.45"],
            "mid-45 0-170": ["-water_theta_min", "0", "-water_theta_max", "170", "-water_theta_initial", "45"]}
COLUMNS = ["variant", "dt", "status", "steps", "bridges_end", "error_vs_half", "error_vs_finest",
           "ratio_vs_previous", "cpu_s", "load_avg"]


def main():
    ap = wb.common_argparser(__doc__)
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--dts", default="8,4,2,1,0.5,0.25")
    ap.add_argument("--variants", default=None)
    args = ap.parse_args()
    cache = wb.cache_dir(args)
    dts = [4.0, 2.0, 1.0] if args.tiny else [float(x) for x in args.dts.split(",")]
    names = args.variants.split(",") if args.variants else (["dynamic 5-60"] if args.tiny else list(VARIANTS))
    sample = wb.TINY_SAMPLE if args.tiny else ["-packing_n", str(args.n), "-packing_aspect", "1,1,2.5"]
    rows = []
    base = os.path.join(args.work, "tiny" if args.tiny else "full", "dtconv")
    for name in names:
        dirs = {}
        for dt in dts:
            d = os.path.join(base, "%s_dt%g" % (name.split(" ")[0], dt))  # dirs of earlier runs are reused
            opts = sample + ["-packing_cache_dir", cache, "-load_mode", "homogeneous", "-load_rate", "0.001",
                             "-scan_s_min", "0.45", "-scan_s_max", "0.55", "-scan_cycles", "1", "-dt_adapt", "0",
                             "-dt_initial", repr(dt), "-dt_max", repr(max(dt, 50.0)), "-scan_dt_after_turn", "100"]
            opts += wb.QUIET + VARIANTS[name]
            if args.force or not wb.finished(d):
                r = wb.run_wetpack(args.build, opts, d)
                cpu, load, status = r["cpu"], 0.5 * (r["load0"] + r["load1"]), r["status"]
            else:
                cpu, load, status = math.nan, math.nan, 0
            s = wb.json.load(open(os.path.join(d, "summary.json"))) if wb.finished(d) else {}
            log = open(os.path.join(d, "run.log")).read() if os.path.isfile(os.path.join(d, "run.log")) else ""
            m = re.search(r"bridges (\d+);", log)
            rows.append({"variant": name, "dt": dt, "status": status, "steps": s.get("steps"),
                         "bridges_end": int(m.group(1)) if m else "", "cpu_s": cpu, "load_avg": load})
            dirs[dt] = d
            print("%s dt %g: status %d, %s steps, %.1f s cpu" % (name, dt, status, s.get("steps"), cpu), flush=True)
        finest = dirs[min(dts)]
        prev = None
        for row in rows:
            if row["variant"] != name:
                continue
            dt = row["dt"]
            if dt / 2 in dirs:
                row["error_vs_half"] = wb.loop_error(dirs[dt], dirs[dt / 2], (0.45, 0.55))
                if prev is not None and isinstance(prev.get("error_vs_half"), float) and row["error_vs_half"] > 0:
                    row["ratio_vs_previous"] = prev["error_vs_half"] / row["error_vs_half"]
            if dt != min(dts):
                row["error_vs_finest"] = wb.loop_error(dirs[dt], finest, (0.45, 0.55))
            prev = row
    name = "dt_convergence_tiny" if args.tiny else "dt_convergence"
    out = os.path.join(args.work if args.tiny else args.results, name + ".csv")
    wb.write_csv(out, rows, COLUMNS)
    wb.check_csv(out, COLUMNS, len(rows))
    if args.tiny:
        wb.self_error_check(dirs[min(dts)])
        e = [r["error_vs_half"] for r in rows if isinstance(r.get("error_vs_half"), float)]
        if not e or not all(0 < x < 0.1 for x in e):
            raise SystemExit("check failed: errors between halvings %r" % e)
        print("tiny dt convergence: CSV sane")
        return
    plot(rows, os.path.join(args.results, name + ".png"))


def plot(rows, path):
    plt = wb.plt()
    fig, ax = plt.subplots(figsize=(6.2, 4.4))
    for name in dict.fromkeys(r["variant"] for r in rows):
        pts = [(r["dt"], r["error_vs_half"]) for r in rows if r["variant"] == name and isinstance(r.get("error_vs_half"), float)]
        if pts:
            ax.loglog([p[0] for p in pts], [100 * p[1] for p in pts], "o-", label=name + " (DT vs DT/2)")
    dts = sorted({r["dt"] for r in rows})
    if len(dts) > 1:
        ref = [r for r in rows if isinstance(r.get("error_vs_half"), float)]
        if ref:
            e0 = max(ref, key=lambda r: r["dt"])
            ax.loglog(dts, [100 * e0["error_vs_half"] * d / e0["dt"] for d in dts], "k:", label="first order")
    ax.set_xlabel("fixed step DT")
    ax.set_ylabel("loop error between DT and DT/2 (%)")
    ax.set_title("fixed-step convergence, homogeneous loading, window 0.45-0.55", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print("wrote %s" % path)


if __name__ == "__main__":
    main()
