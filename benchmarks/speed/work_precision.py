#!/usr/bin/python3
"""Work-precision charts (issue 10, item 2).

    /usr/bin/python3 benchmarks/speed/work_precision.py --case a|hom|bnd [--variants LIST]
        [--settings LIST] [--repeats 3] [--time cpu|wall] [--tiny]

Loop error (src/plot/loop_error.py) against the case's reference (made by references.py,
WORK/full/CASE/reference) on x, time on y, log-log, one line per method, points from sweeping
the step control. Each point is run --repeats times and the minimum time is kept (the loop
error is the same in every repeat: the runs are deterministic).
  case a    explicit forward Euler at the time steps of --explicit_dt (up to and past its
            stability limit) against the implicit step over its step control: BDF2 (the
            default since 24 Dec) and backward Euler (variant be);
  hom, bnd  implicit variants, one factor at a time around the default, each at the step
            controls of --settings; explicit placed from its measured cost per simulated time
            unit at a stable step (--explicit_dt, a short run of --explicit_time), marked
            extrapolated (its loop error is not measured).
Times: 'cpu' is the run's user + system CPU time (wait4), 'wall' the wall clock; the CSV
holds both, and the transport stages' wall seconds from summary.json. The load average at
each run is in the CSV and on the chart. CSV/PNG: benchmarks/results/work_precision_CASE.*
"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wpbench as wb  # noqa: E402

VARIANTS = {
    # analytic J, GMRES + block-Jacobi ILU(0) kept across iterations by -transport_pc_reuse 2,
    # bt line search (the defaults since issue 10's item 5)
    "default": [],
    "old_solver": ["-flow_snes_linesearch_type", "cp", "-transport_pc_reuse", "0"],  # before them
    "fd_color": ["-flow_snes_fd_color"],
    "mf_operator": ["-flow_snes_mf_operator"],
    "lu_petsc": ["-flow_ksp_type", "preonly", "-flow_pc_type", "lu"],
    "lu_mumps": ["-flow_ksp_type", "preonly", "-flow_pc_type", "lu", "-flow_pc_factor_mat_solver_type", "mumps"],
    "gamg_reuse": ["-flow_pc_type", "gamg", "-flow_pc_gamg_reuse_interpolation", "true"],
    # unsmoothed aggregation: smoothed aggregation (PETSc's default) stalls on the default scene
    "gamg_plain": ["-flow_pc_type", "gamg", "-flow_pc_gamg_agg_nsmooths", "0"],
    "hypre": ["-flow_pc_type", "hypre", "-flow_pc_hypre_type", "boomeramg"],
    "asm": ["-flow_pc_type", "asm"],
    "pc_rebuild": ["-transport_pc_reuse", "0"],
    "lag_pc2": ["-transport_pc_reuse", "0", "-flow_snes_lag_preconditioner", "2"],
    "lag_jac2": ["-flow_snes_lag_jacobian", "2"],
    "ew": ["-flow_snes_ksp_ew"],
    "ls_cp": ["-flow_snes_linesearch_type", "cp"],
    "pc_faces": ["-transport_pc_matrix", "faces"],  # ILU(0) of J's face-graph entries alone
    # 24 Dec: the unknown and the sample step limit, one at a time
    "volume": ["-transport_unknown", "volume"],  # the water volume as the unknown everywhere
    "no_dSr": ["-dt_target_dSr", "0"],  # the cell limit alone
    # 24 Dec, fourteenth session: the time scheme and the sample limit of the BDF2 default
    "be": ["-transport_time_scheme", "be"],  # backward Euler (the default before)
    "dSr03": ["-dt_target_dSr", "0.03"],  # the sample limit of backward Euler's default
    # fifteenth session: Newton's update stopped just past S_rc (the default since) or not
    "no_chop": ["-transport_chop_air", "0"],
    # seventeenth session: without the curve inside the steps (on by default since), scored on
    # its rows as every run was before
    "no_curve": ["-output_curve_dSr", "0"],
    # the sample limit of the sixteenth session's default (at 0.1/500: those defaults)
    "dSr035": ["-dt_target_dSr", "0.035"],
}
# Case a's lines: the implicit step with each time scheme.
METHODS_A = {"default": "implicit (BDF2, default)", "be": "implicit (backward Euler)"}
DEFAULT = "default"
# Default first (with the default -dt_target_dSr: 0.035 with BDF2 since the fourteenth session,
# 0.03 with backward Euler before; 0.05/200 without it on 23 Dec, 0.02/50 before issue 10).
# Since the seventeenth session the default is 0.3/2000 without the sample limit (the curve
# inside the steps carries the accuracy; 0.5/5000 fails solves on the default scene); 0.1/500
# with the sample limit 0.035 before (variant dSr035 at 0.1/500).
SETTINGS_B = [(0.3, 2000.0), (0.2, 1000.0), (0.1, 500.0)]
SETTINGS_A = [(0.005, 5.0), (0.01, 20.0), (0.02, 50.0), (0.05, 200.0), (0.1, 500.0), (0.2, 1000.0),
              (0.3, 1000.0)]
# Forward Euler completes case a's loop at 0.001 and leaves 0 < S < 1 from 0.0015 on.
EXPLICIT_DT_A = [0.001, 0.0015, 0.002, 0.005, 0.01, 0.02]
COLUMNS = ["case", "method", "dt_target_dS", "dt_max", "dt_explicit", "status", "loop_error", "loop_error_rows",
           "cpu_s", "wall_s", "transport_s", "repeats", "steps", "newton", "krylov", "failed_solves",
           "t_end", "extrapolated", "load_avg", "run_dir", "note"]


def parse_settings(text):
    out = []
    if text == "none":  # explicit points only
        return out
    for item in text.split(","):
        a, b = item.split("/")
        out.append((float(a), float(b)))
    return out


def merge_repeat(best, r):
    """The minimum times of the repeats of one point so far (best: None before the first)."""
    load = 0.5 * (r["load0"] + r["load1"])
    if best is None:
        best = dict(r)
        best["transport"] = wb.transport_seconds(r["summary"])
        best["loads"] = []
    else:
        best["cpu"] = min(best["cpu"], r["cpu"])
        best["wall"] = min(best["wall"], r["wall"])
        best["transport"] = min(best["transport"], wb.transport_seconds(r["summary"]))
    best["loads"].append(load)
    best["load"] = sum(best["loads"]) / len(best["loads"])
    best["repeats"] = len(best["loads"])
    return best


def timed(args, opts, d, repeats):
    """Run repeats times into d (the first run's directory is kept); min of the times."""
    best = None
    for k in range(repeats):
        best = merge_repeat(best, wb.run_wetpack(args.build, opts, d if k == 0 else d + "_rep"))
        if best["status"] != 0:
            break  # a failed run is not repeated
    return best


def timed_interleaved(args, points, repeats):
    """points: (key, opts, directory). Round k runs every point once, in order, so a drift of
    the machine's speed during the sweep falls on every point alike; min of the rounds."""
    best = {}
    for k in range(repeats):
        for key, opts, d in points:
            if key in best and best[key]["status"] != 0:
                continue  # a failed run is not repeated
            best[key] = merge_repeat(best.get(key), wb.run_wetpack(args.build, opts, d if k == 0 else d + "_rep"))
    return best


def row_of(case, method, r, ref, window, **kw):
    s = r["summary"] or {}
    row = {"case": case, "method": method, "status": r["status"], "cpu_s": r["cpu"], "wall_s": r["wall"],
           "transport_s": r["transport"], "repeats": r["repeats"], "load_avg": r["load"],
           "steps": s.get("steps"), "newton": s.get("newton_iterations"), "krylov": s.get("krylov_iterations"),
           "failed_solves": s.get("failed_solves"), "t_end": (s.get("final") or {}).get("time"),
           "extrapolated": 0, "run_dir": r["dir"]}
    ok = r["status"] == 0 and wb.finished(ref)
    # The run's curve (retention_curve.csv, on by default since the seventeenth session) and its
    # rows alone (what loop_error was before; the same where the run has no curve).
    row["loop_error"] = wb.loop_error(r["dir"], ref, window, curve=True) if ok else math.nan
    row["loop_error_rows"] = wb.loop_error(r["dir"], ref, window) if ok else math.nan
    if r["status"] != 0:
        if not s:  # a run stopped by an error writes no summary.json: steps and end time from retention.csv
            ret = os.path.join(r["dir"], "retention.csv")
            recs = wb.read_csv(ret) if os.path.isfile(ret) else []
            if len(recs) > 1:
                row["steps"] = len(recs) - 1
                row["t_end"] = float(recs[-1]["time"])
        last = [l for l in r["log"].splitlines() if l.startswith("wetpack: error")]
        row["note"] = (last[-1][:160] if last else "status %d" % r["status"]).replace(",", ";")
    row.update(kw)
    return row


def row_key(r):
    """(method, step control): numbers compared by value, so a row read back from the CSV
    (500.0) replaces the new run's (500) instead of standing beside it."""
    def num(v):
        try:
            return "%g" % float(v)
        except (TypeError, ValueError):
            return str(v)
    return (r["method"],) + tuple(num(r.get(k, "")) for k in ("dt_target_dS", "dt_max", "dt_explicit"))


def typed(r):
    """A CSV row with its numbers as numbers (for merging and plotting)."""
    out = {}
    for k, v in r.items():
        if k in ("case", "method", "note", "run_dir") or v == "":
            out[k] = v
        else:
            try:
                out[k] = float(v)
            except ValueError:
                out[k] = v
    for k in ("status", "extrapolated", "repeats"):
        if isinstance(out.get(k), float):
            out[k] = int(out[k])
    for k in ("dt_target_dS", "dt_max", "dt_explicit"):
        if isinstance(out.get(k), float):
            out[k] = wb.fmt(out[k])
    return out


def main():
    ap = wb.common_argparser(__doc__)
    ap.add_argument("--case", required=True, choices=["a", "hom", "bnd"])
    ap.add_argument("--variants", default=None, help="comma list of variant names (default: all) (none: explicit points only, case a)")
    ap.add_argument("--settings", default=None, help="step controls dS/dt_max,... (e.g. 0.02/50,0.05/200)")
    ap.add_argument("--explicit_dt", default=None, help="case a: explicit steps; hom/bnd: the stable step (none: no explicit run)")
    ap.add_argument("--explicit_time", type=float, default=20.0, help="hom/bnd: simulated time of the explicit cost run")
    ap.add_argument("--explicit_total", default=None, help="simulated time to scale explicit to (default: the reference's)")
    ap.add_argument("--time", default="cpu", choices=["cpu", "wall"], help="y axis of the chart")
    ap.add_argument("--reference", default=None, help="reference run directory (default WORK/full/CASE/reference)")
    ap.add_argument("--defer_errors", action="store_true",
                    help="run while the reference is still running; --rescore later fills the loop errors")
    ap.add_argument("--fresh", action="store_true", help="do not merge with the rows of an existing CSV")
    ap.add_argument("--interleave", action="store_true",
                    help="repeat in rounds over all points (each round runs every point once), not point by point")
    ap.add_argument("--rescore", action="store_true",
                    help="only recompute the loop errors of the existing CSV against the reference, and plot")
    args = ap.parse_args()
    cache = wb.cache_dir(args)
    case = args.case
    opts0, window = wb.case_options(case, args.tiny)
    opts0 = opts0 + wb.QUIET + ["-packing_cache_dir", cache]
    base = os.path.join(args.work, "tiny" if args.tiny else "full", case, "wp")
    if args.tiny:  # its own small reference, one fine run
        ref = os.path.join(base, "reference")
        if args.force or not wb.finished(ref):
            wb.run_wetpack(args.build, opts0 + ["-dt_target_dS", "0.005", "-dt_max", "10"], ref)
        variants = args.variants.split(",") if args.variants else [DEFAULT, "lu_petsc"]
        settings = [(0.02, 50.0), (0.1, 1000.0)]
        explicit_dt = [0.01, 3.0] if case == "a" else [0.01]
        args.explicit_time = 2.0
    else:
        ref = args.reference or wb.reference_dir(args.work, case)
        if not wb.finished(ref) and not args.defer_errors:
            raise SystemExit("no reference run in %s: run benchmarks/speed/references.py --cases %s first" % (ref, case))
        variants = ([] if args.variants == "none" else args.variants.split(",")) if args.variants else (
            list(METHODS_A) if case == "a" else list(VARIANTS))
        settings = parse_settings(args.settings) if args.settings else (SETTINGS_A if case == "a" else SETTINGS_B)
        explicit_dt = ([] if args.explicit_dt == "none" else [float(x) for x in args.explicit_dt.split(",")]) if (
            args.explicit_dt) else (EXPLICIT_DT_A if case == "a" else [0.03])
    for v in variants:
        if v not in VARIANTS:
            raise SystemExit("unknown variant %r; known: %s" % (v, ", ".join(VARIANTS)))
    name = "work_precision_%s%s" % (case, "_tiny" if args.tiny else "")
    out = os.path.join(args.work if args.tiny else args.results, name + ".csv")
    old = [] if (args.fresh or args.tiny or not os.path.isfile(out)) else [typed(r) for r in wb.read_csv(out)]
    if args.rescore:
        for r in old:
            if r.get("run_dir") and r["status"] == 0:
                r["loop_error"] = wb.loop_error(r["run_dir"], ref, window, curve=True)
                r["loop_error_rows"] = wb.loop_error(r["run_dir"], ref, window)
        wb.write_csv(out, old, COLUMNS)
        plot(old, os.path.join(args.results, name + ".png"), case, args.time)
        return
    rows = []
    points = [((v, tds, dtm), opts0 + VARIANTS[v] + ["-dt_target_dS", repr(tds), "-dt_max", repr(dtm)],
               os.path.join(base, "%s_dS%g_max%g" % (v, tds, dtm))) for v in variants for tds, dtm in settings]
    interleaved = timed_interleaved(args, points, args.repeats) if args.interleave else {}
    for (v, tds, dtm), popts, d in points:
        r = interleaved[(v, tds, dtm)] if args.interleave else timed(args, popts, d, args.repeats)
        row = row_of(case, METHODS_A.get(v, v) if case == "a" else v, r, ref, window,
                     dt_target_dS=tds, dt_max=dtm)
        print("%s | %s | dS %g dt_max %g: error %.3g %%, %.1f s cpu, %.1f s wall (min of %d), load %.1f"
              % (case, v, tds, dtm, 100 * row["loop_error"], row["cpu_s"], row["wall_s"], row["repeats"],
                 row["load_avg"]), flush=True)
        rows.append(row)
        if not args.tiny:
            wb.write_csv(out + ".partial", rows, COLUMNS)
    if case == "a":
        for dt in explicit_dt:
            d = os.path.join(base, "explicit_dt%g" % dt)
            r = timed(args, opts0 + ["-transport_scheme", "explicit", "-dt_initial", repr(dt),
                                     "-dt_max", repr(max(dt, 50.0))], d, args.repeats)
            row = row_of(case, "explicit (forward Euler)", r, ref, window, dt_explicit=dt)
            print("%s | explicit dt %g: status %d, error %.3g %%, %.1f s cpu" % (case, dt, r["status"],
                  100 * row["loop_error"], row["cpu_s"]), flush=True)
            rows.append(row)
    elif explicit_dt:
        # Explicit placed by its cost per simulated time unit at a stable step.
        dt = explicit_dt[0]
        d = os.path.join(base, "explicit_cost_dt%g" % dt)
        r = timed(args, opts0 + ["-transport_scheme", "explicit", "-dt_initial", repr(dt), "-dt_max",
                                 repr(max(dt, 50.0)), "-scan_max_time", repr(args.explicit_time)], d, args.repeats)
        s = r["summary"] or {}
        t_run = (s.get("final") or {}).get("time") or math.nan
        t_ref = (wb.json.load(open(os.path.join(ref, "summary.json")))["final"]["time"] if wb.finished(ref)
                 else float(args.explicit_total or "nan"))
        per = {"cpu_s": r["cpu"] / t_run, "wall_s": r["wall"] / t_run, "transport_s": r["transport"] / t_run}
        row = {"case": case, "method": "explicit (extrapolated)", "dt_explicit": dt, "status": r["status"],
               "loop_error": math.nan, "repeats": r["repeats"], "load_avg": r["load"], "extrapolated": 1,
               "t_end": t_ref, "steps": int(round(t_ref / dt)),
               "note": "cost of %.4g time units (%s steps) scaled to the reference's %.6g; loop error not measured"
                       % (t_run, s.get("steps"), t_ref)}
        for k, v in per.items():
            row[k] = v * t_ref
        print("%s | explicit dt %g: %.3g s cpu per time unit -> %.0f s cpu extrapolated" % (case, dt, per["cpu_s"], row["cpu_s"]))
        rows.append(row)
    keys = {row_key(r) for r in rows}
    rows = [r for r in old if row_key(r) not in keys] + rows
    wb.write_csv(out, rows, COLUMNS)
    wb.check_csv(out, COLUMNS, len(rows))
    if args.tiny:
        wb.self_error_check(ref)
        errs = [float(x["loop_error"]) for x in wb.read_csv(out) if x["method"] in (DEFAULT, METHODS_A[DEFAULT]) and x["loop_error"] not in ("", "nan")]
        if not errs or not all(0 <= e < 0.5 for e in errs):
            raise SystemExit("check failed: default loop errors %r not in [0, 0.5)" % errs)
        print("tiny work-precision: CSV and loop errors sane")
    plot(rows, os.path.join(args.work if args.tiny else args.results, name + ".png"), case, args.time)


def label_short_log_axes(ax):
    """A log axis spanning two decades or less gets plain labels at 1, 2, 3 and 5 x 10^k (the
    default labels only the powers of ten, which leaves such an axis with one or two labels)."""
    from matplotlib.ticker import FuncFormatter

    def tick(v, _pos):
        if v <= 0:
            return ""
        m = v / 10 ** math.floor(math.log10(v) + 1e-9)
        return "%g" % v if any(abs(m - k) < 1e-6 for k in (1, 2, 3, 5)) else ""

    for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        if min(lim) > 0 and math.log10(max(lim) / min(lim)) <= 2:
            axis.set_major_formatter(FuncFormatter(tick))
            axis.set_minor_formatter(FuncFormatter(tick))


def plot(rows, path, case, which):
    plt = wb.plt()
    key = "cpu_s" if which == "cpu" else "wall_s"
    fig, ax = plt.subplots(figsize=(7.2, 5.0))
    methods = []
    for r in rows:
        if r["method"] not in methods:
            methods.append(r["method"])
    # The default first (solid, thick, first in the legend), whatever order the merge left.
    methods.sort(key=lambda m: m not in (DEFAULT, METHODS_A[DEFAULT]))
    finite = [r["loop_error"] for r in rows if isinstance(r["loop_error"], float) and math.isfinite(r["loop_error"])
              and r["loop_error"] > 0]
    emin = min(finite) if finite else 1e-4
    markers = "os^vD<>phX*P"
    # One colour per method (the default cycle has 10, the chart up to 15 methods).
    colours = plt.get_cmap("tab20").colors
    for k, m in enumerate(methods):
        pts = sorted((r["loop_error"], r[key]) for r in rows if r["method"] == m and r["status"] == 0
                     and isinstance(r["loop_error"], float) and math.isfinite(r["loop_error"]))
        if pts:
            ax.plot([max(p[0], 1e-7) * 100 for p in pts], [p[1] for p in pts], marker=markers[k % len(markers)],
                    color=colours[(2 * k) % 20 if k < 10 else (2 * k + 1) % 20],
                    ls="-" if m == methods[0] else "--", lw=2.2 if "default" in m else 1.0, label=m)
        fails = [r for r in rows if r["method"] == m and r["status"] != 0]
        for r in fails:
            ax.annotate("%s dt %s: failed at t = %.3g" % (m, r.get("dt_explicit") or r.get("dt_max"), float(r.get("t_end") or 0)),
                        xy=(0.02, 0.04 + 0.05 * fails.index(r)), xycoords="axes fraction", fontsize=7, color="tab:red")
        ex = [r for r in rows if r["method"] == m and r.get("extrapolated")]
        for r in ex:
            ax.plot([emin * 100], [r[key]], marker="*", ms=14, color="tab:red", ls="")
            ax.annotate("explicit dt %s, extrapolated\n(error not measured)" % r["dt_explicit"], (emin * 100, r[key]),
                        fontsize=7, color="tab:red", xytext=(5, -18), textcoords="offset points")
    ax.axvline(1.0, color="grey", ls=":", lw=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("loop error against the reference (%)")
    ax.set_ylabel("%s time of the run (s, min of repeats)" % ("CPU" if which == "cpu" else "wall"))
    loads = [r["load_avg"] for r in rows if isinstance(r.get("load_avg"), float)]
    reps = sorted({int(r["repeats"]) for r in rows if r.get("repeats") not in (None, "")})
    ax.set_title("%s\nload average %.1f-%.1f on 2 cores; repeats per point: %s" % (
        wb.CASE_TITLES[case], min(loads), max(loads), ",".join(map(str, reps))), fontsize=9)
    ax.legend(fontsize=6.5, loc="upper right")
    ax.grid(True, which="both", alpha=0.3)
    label_short_log_axes(ax)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print("wrote %s" % path)


if __name__ == "__main__":
    main()
