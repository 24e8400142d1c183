#!/usr/bin/python3
"""Stability map (issue 10, item 3): method x step size x driving strength -> outcome.

    /usr/bin/python3 benchmarks/speed/stability_map.py [--n 500] [--authors] [--tiny]

Each run starts at S = 0.5, wets to 0.55, drains to 0.45 and wets again (one loop) or stops at
a simulated-time cap. Outcomes, from the run's own outputs (exit status and run log,
retention.csv, and sign_changes.csv of the opt-in -diag_sign_changes):
  stable      none of the below
  oscillating a cell's dS changed sign in >= 3 successive steps (in >= 3 cells, or in >= 3
              steps of the run), or psi_bar along a branch went the wrong way by more than 1e-3
              of the branch's range
  isolated flips  the same criterion met by 1-2 cells in 1-2 steps only (a bridge forming or
              breaking next to them reverses their flow; not a numerical instability)
  left (0,1)  the explicit step left 0 < S < 1 (the run stops: "explicit scheme left")
  diverged    the implicit solve failed after all its step halvings
Implicit runs are at a fixed step (-dt_adapt 0; method "implicit" is the default time scheme,
BDF2, and "implicit-be" backward Euler) and, for comparison, adaptive. Per implicit
run the safeguards are counted from the run: failed solves (each one halves the step), the
Newton iterations per step, and line-search steps shorter than the full Newton step
(-flow_snes_linesearch_monitor, lambda < 0.9), and the pre-check's work from summary.json:
updates scaled to the fraction-to-boundary and cells chopped at S_rc (-transport_chop_air).
CSV benchmarks/results/stability_map.csv, PNG stability_map.png.
"""
import math
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wpbench as wb  # noqa: E402

COLUMNS = ["sample", "method", "dt", "driving", "strength", "outcome", "status", "steps", "t_end",
           "t_cap", "gershgorin_dt", "oscillating_cells_max", "oscillating_steps", "max_flip_run", "psi_backtrack_rel",
           "S_min", "S_max", "failed_solves", "newton_per_step", "newton_max", "ls_damped_steps",
           "precheck_scaled", "chopped_cells",
           "cpu_s", "wall_s", "load_avg"]

EXPLICIT_DT = [0.003, 0.01, 0.03, 0.1, 0.3, 1.0]
AUTHORS_EXPLICIT_DT = [0.002, 0.005, 0.01, 0.02]  # column2500.csv, authors' driving, t <= 2 x t_explicit
IMPLICIT_DT = [0.1, 1.0, 10.0, 100.0]
DRIVINGS = [("boundary", 0.00125), ("boundary", 0.005), ("boundary", 0.01), ("boundary", 0.04),
            ("homogeneous", 0.00025), ("homogeneous", 0.002)]


def psi_backtrack(retention):
    """Largest wrong-way move of psi_bar along a branch, relative to the branch's range
    (wetting: psi_bar must not rise; drainage: must not fall)."""
    rows = wb.read_csv(retention)
    worst = 0.0
    branch = []
    key = None
    for r in rows[1:] + [None]:
        k = None if r is None else (r["phase"], r["cycle"])
        if k != key and branch:
            ps = [float(x["psi_bar"]) for x in branch]
            rng = max(ps) - min(ps)
            sign = -1.0 if key[0] == "wetting" else 1.0  # expected direction of psi_bar
            extreme, back = ps[0], 0.0
            for p in ps:
                if sign * (p - extreme) >= 0:
                    extreme = p
                else:
                    back = max(back, abs(p - extreme))
            if rng > 0 and len(ps) > 2:
                worst = max(worst, back / rng)
            branch = []
        key = k
        if r is not None:
            branch.append(r)
    return worst


def classify(r, run_dir, method):
    log = r["log"]
    out = {"status": r["status"]}
    m = re.search(r"stability estimate at the start: dt < ([0-9.eE+-]+)", log)
    if m:
        out["gershgorin_dt"] = float(m.group(1))
    ret = os.path.join(run_dir, "retention.csv")
    if os.path.isfile(ret):
        rows = wb.read_csv(ret)
        out["steps"] = len(rows) - 1
        out["t_end"] = float(rows[-1]["time"])
        its = [int(x["snes_its"]) for x in rows[1:]]
        if method != "explicit" and its:
            out["newton_per_step"] = sum(its) / len(its)
            out["newton_max"] = max(its)
        out["psi_backtrack_rel"] = psi_backtrack(ret)
    sc = os.path.join(run_dir, "sign_changes.csv")
    if os.path.isfile(sc):
        rows = wb.read_csv(sc)
        if rows:
            out["oscillating_cells_max"] = max(int(x["oscillating_cells"]) for x in rows)
            out["oscillating_steps"] = sum(1 for x in rows if int(x["oscillating_cells"]) > 0)
            out["max_flip_run"] = max(int(x["max_flip_run"]) for x in rows)
            out["S_min"] = min(float(x["S_min"]) for x in rows)
            out["S_max"] = max(float(x["S_max"]) for x in rows)
    s = r["summary"]
    if s:
        out["failed_solves"] = s.get("failed_solves")
        pc = s.get("precheck")  # since the fifteenth session's build
        if pc and method != "explicit":
            out["precheck_scaled"] = pc.get("scaled_updates")
            out["chopped_cells"] = pc.get("chopped_cells")
    else:
        m = re.findall(r"the water solve failed", log)
        out["failed_solves"] = len(m) or ""
    # Line-search steps shorter than the full step (cp and bt monitors print the lambda used).
    lams = [float(x) for x in re.findall(r"(?:lambda|step)\s*=\s*([0-9.eE+-]+)", log)]
    # (bt prints a lambda only for a damped step, "Using full step" otherwise: no lambda is 0 damped)
    out["ls_damped_steps"] = sum(1 for x in lams if x < 0.9) if (lams or "Line search:" in log) else ""
    if "explicit scheme left" in log:
        out["outcome"] = "left 0<S<1"
    elif "the water solve failed" in log or (r["status"] != 0 and method != "explicit"):
        out["outcome"] = "diverged"
    elif r["status"] != 0:
        out["outcome"] = "failed (status %d)" % r["status"]
    elif (out.get("psi_backtrack_rel") or 0) > 1e-3 or (out.get("oscillating_cells_max") or 0) >= 3 or \
            (out.get("oscillating_steps") or 0) >= 3:
        out["outcome"] = "oscillating"
    elif (out.get("oscillating_cells_max") or 0) > 0:
        out["outcome"] = "isolated flips"  # 1-2 cells once (a bridge event next to them), not an instability
    else:
        out["outcome"] = "stable"
    return out


def collect(args):
    """Rows of the runs found on disk (a sweep that was stopped before it wrote its CSV): the
    status is read from the log (a finished run has summary.json), times from summary.json."""
    base = os.path.join(args.work, "full", "stability")
    rows = []
    samples = ["gen%d" % args.n] + (["column2500"] if args.authors else [])
    for sname in samples:
        plan = ([("explicit", dt, "boundary", 0.01) for dt in AUTHORS_EXPLICIT_DT] if sname == "column2500" else
                [(m, dt, drv, st) for drv, st in DRIVINGS for m, dt in
                 [("explicit", x) for x in EXPLICIT_DT] + [("implicit", x) for x in IMPLICIT_DT] +
                 [("implicit-be", x) for x in IMPLICIT_DT] + [("implicit-adaptive", 0.1)]])
        for method, dt, drv, st in plan:
            d = os.path.join(base, "%s_%s_dt%g_%s%g" % (sname, method, dt, drv, st))
            if not os.path.isfile(d + ".log"):
                continue
            log = open(d + ".log").read()
            done = os.path.isfile(os.path.join(d, "summary.json"))
            if not done and "wetpack: error" not in log:
                continue  # still running
            s = wb.json.load(open(os.path.join(d, "summary.json"))) if done else {}
            t_cap = (args.t_explicit * (2 if sname == "column2500" else 1) if method == "explicit" else
                     args.implicit_steps * (50.0 if method == "implicit-adaptive" else dt))
            rows.append({"sample": sname, "method": method, "dt": "adaptive" if method == "implicit-adaptive" else "%g" % dt,
                         "driving": drv, "strength": "%g" % st, "status": 0 if done else 1, "t_cap": t_cap,
                         "cpu_s": "nan", "wall_s": s.get("wall_seconds", "nan"), "load_avg": "nan"})
    return rows


def main():
    ap = wb.common_argparser(__doc__)
    ap.add_argument("--n", type=int, default=500, help="grains of the generated sample (aspect 1,1,2.5)")
    ap.add_argument("--authors", action="store_true",
                    help="also explicit at the authors' driving on ../shared/data/column2500.csv")
    ap.add_argument("--t_explicit", type=float, default=30.0, help="simulated-time cap of explicit runs")
    ap.add_argument("--implicit_steps", type=int, default=400, help="step cap of fixed-step implicit runs")
    ap.add_argument("--only_authors", action="store_true", help="only the runs on the authors' packing")
    ap.add_argument("--authors_dt", default=None, help="explicit steps on the authors' packing (default 0.002,0.005,0.01,0.02)")
    ap.add_argument("--reclassify", action="store_true", help="classify the runs of the existing CSV again, and plot")
    ap.add_argument("--only_adaptive", action="store_true",
                    help="run only the adaptive implicit points (the default step control) and replace "
                         "them in the existing CSV")
    args = ap.parse_args()
    if args.reclassify:
        out = os.path.join(args.results, "stability_map.csv")
        rows = []
        for row in (wb.read_csv(out) if os.path.isfile(out) else collect(args)):
            d = os.path.join(args.work, "full", "stability", "%s_%s_dt%s_%s%s" % (
                row["sample"], row["method"], "0.1" if row["dt"] == "adaptive" else row["dt"], row["driving"], row["strength"]))
            sp = os.path.join(d, "summary.json")
            if not os.path.isfile(d + ".log"):
                continue
            r = {"log": open(d + ".log").read(), "status": int(row["status"]),
                 "summary": wb.json.load(open(sp)) if os.path.isfile(sp) else None}
            for k in ("cpu_s", "wall_s", "load_avg", "t_cap", "strength"):
                row[k] = float(row[k])
            row.update(classify(r, d, row["method"]))
            rows.append(row)
        wb.write_csv(out, rows, COLUMNS)
        plot(rows, os.path.join(args.results, "stability_map.png"))
        return
    cache = wb.cache_dir(args)
    if args.tiny:
        samples = [("gen300", wb.TINY_SAMPLE)]
        plan = [("explicit", 0.01, "boundary", 0.01), ("explicit", 3.0, "boundary", 0.01),
                ("implicit", 2.0, "boundary", 0.01)]
        t_explicit, implicit_steps = 3.0, 200
    else:
        samples = [("gen%d" % args.n, ["-packing_n", str(args.n), "-packing_aspect", "1,1,2.5"])]
        plan = []
        for drv, st in DRIVINGS:
            plan += [("explicit", dt, drv, st) for dt in EXPLICIT_DT]
            plan += [("implicit", dt, drv, st) for dt in IMPLICIT_DT]
            plan += [("implicit-be", dt, drv, st) for dt in IMPLICIT_DT]
            plan += [("implicit-adaptive", 0.1, drv, st)]
        if args.only_adaptive:
            plan = [p for p in plan if p[0] == "implicit-adaptive"]
        t_explicit, implicit_steps = args.t_explicit, args.implicit_steps
    if args.authors and wb.authors_packing() and not args.tiny:
        samples.append(("column2500", ["-packing_file", wb.authors_packing()]))
        if args.only_authors:
            samples = samples[-1:]
    authors_dt = [float(x) for x in args.authors_dt.split(",")] if args.authors_dt else AUTHORS_EXPLICIT_DT
    if any(sn == "column2500" for sn, _ in samples):  # the authors' packing: explicit at the authors' driving only, longer
        plan_authors = [("explicit", dt, "boundary", 0.01) for dt in authors_dt]
    rows = []
    base = os.path.join(args.work, "tiny" if args.tiny else "full", "stability")
    for sname, sopts in samples:
        for method, dt, drv, st in (plan_authors if sname == "column2500" else plan):
            opts = sopts + ["-packing_cache_dir", cache, "-scan_s_min", "0.45", "-scan_s_max", "0.55",
                            "-scan_cycles", "1", "-diag_sign_changes", "-load_mode", drv] + wb.QUIET
            opts += ["-load_delta_p", repr(st)] if drv == "boundary" else ["-load_rate", repr(st)]
            if method == "explicit":
                t_cap = t_explicit * (2 if sname == "column2500" else 1)
                opts += ["-transport_scheme", "explicit", "-dt_initial", repr(dt), "-dt_max", repr(max(dt, 50.0))]
            elif method in ("implicit", "implicit-be"):
                t_cap = implicit_steps * dt
                opts += ["-dt_adapt", "0", "-dt_initial", repr(dt), "-dt_max", repr(max(dt, 50.0)),
                         "-scan_dt_after_turn", repr(max(dt, 0.1)), "-flow_snes_linesearch_monitor"]
                if method == "implicit-be":
                    opts += ["-transport_time_scheme", "be"]
            else:
                t_cap = implicit_steps * 50.0
                opts += ["-flow_snes_linesearch_monitor"]
            opts += ["-scan_max_time", repr(t_cap)]
            d = os.path.join(base, "%s_%s_dt%g_%s%g" % (sname, method, dt, drv, st))
            r = wb.run_wetpack(args.build, opts, d)
            row = {"sample": sname, "method": method, "dt": dt if method != "implicit-adaptive" else "adaptive",
                   "driving": drv, "strength": st, "t_cap": t_cap, "cpu_s": r["cpu"], "wall_s": r["wall"],
                   "load_avg": 0.5 * (r["load0"] + r["load1"])}
            row.update(classify(r, d, method))
            print("%s %s dt=%s %s %g: %s (%s steps, %.1f s cpu)" % (sname, method, row["dt"], drv, st,
                  row["outcome"], row.get("steps"), r["cpu"]), flush=True)
            rows.append(row)
            if args.tiny and method == "implicit":
                wb.self_error_check(d)
    name = "stability_map_tiny" if args.tiny else "stability_map"
    out = os.path.join(args.work if args.tiny else args.results, name + ".csv")
    if args.only_adaptive and os.path.isfile(out):
        new_keys = {(r["sample"], r["method"], r["driving"], float(r["strength"])) for r in rows}
        kept = [r for r in wb.read_csv(out)
                if (r["sample"], r["method"], r["driving"], float(r["strength"])) not in new_keys]
        for r in kept:
            for k in ("cpu_s", "wall_s", "load_avg", "t_cap", "strength"):
                r[k] = float(r[k])
        rows = kept + rows
    wb.write_csv(out, rows, COLUMNS)
    got = wb.check_csv(out, COLUMNS, len(rows))
    if args.tiny:
        outcomes = {(r["method"], r["dt"]): r["outcome"] for r in got}
        if outcomes.get(("explicit", "3")) not in ("left 0<S<1", "oscillating"):
            raise SystemExit("check failed: explicit dt = 3 should fail, got %r" % outcomes.get(("explicit", "3")))
        if outcomes.get(("explicit", "0.01")) != "stable":
            raise SystemExit("check failed: explicit dt = 0.01 should be stable, got %r" % outcomes.get(("explicit", "0.01")))
        print("tiny stability map: outcomes as expected")
    else:
        plot(rows, os.path.join(args.results, name + ".png"))


COLOURS = {"stable": "tab:green", "isolated flips": "yellowgreen", "oscillating": "tab:orange", "left 0<S<1": "tab:red", "diverged": "black"}


def plot(rows, path):
    plt = wb.plt()
    samples = sorted({r["sample"] for r in rows})
    fig, axes = plt.subplots(1, len(samples), figsize=(7.5 * len(samples), 4.6), squeeze=False)
    for ax, sname in zip(axes[0], samples):
        drivings = sorted({(r["driving"], r["strength"]) for r in rows if r["sample"] == sname})
        ylab = ["%s %g" % d for d in drivings]
        for r in rows:
            if r["sample"] != sname:
                continue
            y = drivings.index((r["driving"], r["strength"]))
            if r["method"] == "implicit-adaptive":
                x, mk, off = 300.0, "s", 0.25
            else:
                # side by side at each step: BDF2 just left of it, backward Euler just right
                mk, off, sx = {"explicit": ("o", -0.2, 1.0), "implicit": ("^", 0.15, 1 / 1.35),
                               "implicit-be": ("v", 0.15, 1.35)}[r["method"]]
                x = float(r["dt"]) * sx
            ax.scatter([x], [y + off], c=COLOURS.get(r["outcome"], "grey"), marker=mk, s=60, edgecolors="k")
        g = [r.get("gershgorin_dt") for r in rows if r["sample"] == sname and isinstance(r.get("gershgorin_dt"), float)]
        if g:
            ax.axvline(min(g), color="tab:red", ls=":", lw=1)
            ax.text(min(g), 0.01, "Gershgorin estimate at start: dt < %.3g " % min(g), color="tab:red",
                    fontsize=7, va="bottom", ha="right", transform=ax.get_xaxis_transform())
        ax.set_xscale("log")
        ax.set_ylim(-0.6, len(drivings) - 0.4)  # each driving's row centred on its label
        ax.set_yticks(range(len(drivings)))
        ax.set_yticklabels(ylab, fontsize=7)
        ax.set_xlabel("time step (circles: explicit; triangles up: implicit BDF2, down: backward Euler, fixed;\n"
                      "squares at right: adaptive)", fontsize=8)
        ax.set_title("stability map, sample %s" % sname, fontsize=9)
    handles = [plt.Line2D([], [], marker="o", ls="", color=c, markeredgecolor="k", label=k) for k, c in COLOURS.items()]
    axes[0][-1].legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print("wrote %s" % path)


if __name__ == "__main__":
    main()
