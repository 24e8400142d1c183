#!/usr/bin/python3
"""Solver study (issue 10, item 4): Newton and Krylov iterations, time per step and
preconditioner set-up for ILU, LU, GAMG, hypre and ASM at 2.5k and 20k grains.

    /usr/bin/python3 benchmarks/speed/solver_study.py [--sizes 2500,20000] [--steps 20] [--dt 10] [--tiny]
        [--tiled] [--merge] [--solvers ilu,gamg_reuse,...]

Every run is the default scene's sample and loading (boundary driving, theta 5-60) from
S = 0.5, at a fixed step (-dt_adapt 0 -dt_initial DT) for STEPS steps, so each solver does the
same steps. From -log_view: PCSetUp (set-up, summed over stages), KSPSolve and SNESSolve;
from summary.json: steps, Newton and GMRES iterations, transport stages. The 20k packing is
made once (about 150 s idle) and cached in --cache (-packing_cache_dir). With --tiled every
size above 2500 is the 2500-grain packing tiled k x k x k (-packing_tile; the size must be
2500 k^3, e.g. 160000 = 2500 x 4^3), as in the scaling study. --merge keeps the rows of the
CSV for the (grains, solver) pairs not run now.
CSV/PNG: benchmarks/results/solver_study.*
"""
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wpbench as wb  # noqa: E402

SOLVERS = {
    "ilu (default: GMRES + bjacobi ILU(0))": [],
    "lu_petsc": ["-flow_ksp_type", "preonly", "-flow_pc_type", "lu"],
    "lu_mumps": ["-flow_ksp_type", "preonly", "-flow_pc_type", "lu", "-flow_pc_factor_mat_solver_type", "mumps"],
    "gamg_reuse": ["-flow_pc_type", "gamg", "-flow_pc_gamg_reuse_interpolation", "true"],
    # unsmoothed aggregation: smoothed aggregation (PETSc's default) stalls on this J
    "gamg_plain": ["-flow_pc_type", "gamg", "-flow_pc_gamg_agg_nsmooths", "0"],
    "hypre": ["-flow_pc_type", "hypre", "-flow_pc_hypre_type", "boomeramg"],
    "asm": ["-flow_pc_type", "asm"],
}
COLUMNS = ["grains", "solver", "status", "steps", "newton_per_step", "krylov_per_newton", "pc_setup_s",
           "ksp_solve_s", "snes_solve_s", "transport_s", "transport_per_step_s", "us_per_cell_newton",
           "cpu_s", "wall_s", "load_avg", "cpu_per_step_est", "pc_setup_cpu_est", "note"]


def add_cpu_estimates(row):
    """PETSc's log times are wall clock; on a loaded machine they grow with the load. The
    run's CPU time apportioned by the same wall-clock shares is the load-robust estimate."""
    try:
        f = float(row["cpu_s"]) / float(row["wall_s"])
        row["cpu_per_step_est"] = f * float(row["transport_s"]) / float(row["steps"])
        row["pc_setup_cpu_est"] = f * float(row["pc_setup_s"])
    except (KeyError, ValueError, ZeroDivisionError, TypeError):
        pass
    return row


def log_event_time(log, event):
    """Sum over stages of the max time of a -log_view event line."""
    total = 0.0
    for m in re.finditer(r"^%s\s+(\d+)\s+\S+\s+([0-9.eE+-]+)" % re.escape(event), log, re.M):
        total += float(m.group(2))
    return total


def main():
    ap = wb.common_argparser(__doc__)
    ap.add_argument("--sizes", default="2500,20000")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--dt", type=float, default=10.0)
    ap.add_argument("--solvers", default=None, help="comma list (default all; ilu = the default)")
    ap.add_argument("--replot", action="store_true", help="only add the CPU estimates to the CSV and plot it")
    ap.add_argument("--tiled", action="store_true", help="sizes above 2500: the 2500-grain packing tiled k^3")
    ap.add_argument("--merge", action="store_true", help="keep the CSV's rows of pairs not run now")
    args = ap.parse_args()
    if args.replot:
        out = os.path.join(args.results, "solver_study.csv")
        rows = [add_cpu_estimates(r) for r in wb.read_csv(out)]
        for r in rows:
            for k in COLUMNS:
                if k not in ("solver", "note") and r.get(k, "") != "":
                    r[k] = float(r[k])
            r["status"] = int(r["status"])
            r["grains"] = int(r["grains"])
        wb.write_csv(out, rows, COLUMNS)
        plot(rows, os.path.join(args.results, "solver_study.png"))
        return
    cache = wb.cache_dir(args)
    sizes = [300] if args.tiny else [int(x) for x in args.sizes.split(",")]
    steps = 5 if args.tiny else args.steps
    solvers = args.solvers.split(",") if args.solvers else list(SOLVERS)
    # "ilu" names the default: the full name is long to type.
    solvers = [next(k for k in SOLVERS if k.startswith("ilu")) if v == "ilu" else v for v in solvers]
    for v in solvers:
        if v not in SOLVERS:
            raise SystemExit("unknown solver %r; known: ilu, %s" % (v, ", ".join(list(SOLVERS)[1:])))
    if args.tiny:
        solvers = [solvers[0], "lu_petsc"]
    rows = []
    for n in sizes:
        for name in solvers:
            sample = ["-packing_n", str(n)]
            if args.tiled and n > 2500:
                k = round((n / 2500.0) ** (1.0 / 3.0))
                if 2500 * k ** 3 != n:
                    raise SystemExit("--tiled: %d is not 2500 k^3" % n)
                sample = ["-packing_n", "2500", "-packing_tile", "%d,%d,%d" % (k, k, k)]
            opts = sample + ["-packing_cache_dir", cache, "-dt_adapt", "0", "-dt_initial", repr(args.dt),
                    "-dt_max", repr(max(args.dt, 50.0)), "-scan_max_time", repr(args.dt * (steps - 0.5)),
                    "-log_view"] + wb.QUIET + SOLVERS[name]
            if args.tiny:
                opts += ["-packing_aspect", "1,1,2.5"]
            d = os.path.join(args.work, "tiny" if args.tiny else "full", "solvers", "n%d_%s" % (n, name.split(" ")[0]))
            best = None
            for k in range(args.repeats):
                r = wb.run_wetpack(args.build, opts, d)
                if best is None or r["cpu"] < best["cpu"]:
                    best = r
                if r["status"] != 0:
                    break
            r = best
            s = r["summary"] or {}
            st = s.get("accepted_steps") or s.get("steps") or 0  # accepted_steps since 24 Dec
            newton = s.get("newton_iterations") or 0
            tr = wb.transport_seconds(s)
            row = {"grains": n, "solver": name, "status": r["status"], "steps": st,
                   "newton_per_step": newton / st if st else "", "krylov_per_newton":
                   (s.get("krylov_iterations") or 0) / newton if newton else "",
                   "pc_setup_s": log_event_time(r["log"], "PCSetUp"), "ksp_solve_s": log_event_time(r["log"], "KSPSolve"),
                   "snes_solve_s": log_event_time(r["log"], "SNESSolve"), "transport_s": tr,
                   "transport_per_step_s": tr / st if st else "",
                   "us_per_cell_newton": 1e6 * tr / (n * newton) if newton else "",
                   "cpu_s": r["cpu"], "wall_s": r["wall"], "load_avg": 0.5 * (r["load0"] + r["load1"])}
            if r["status"] != 0:
                last = [l for l in r["log"].splitlines() if l.startswith("wetpack: error")]
                row["note"] = (last[-1][:160] if last else "status %d" % r["status"]).replace(",", ";")
            add_cpu_estimates(row)
            print("%d %s: %s steps, %.2f Newton/step, %.1f GMRES/Newton, set-up %.2f s, transport %.2f s/step, %.1f s cpu"
                  % (n, name, st, row["newton_per_step"] or 0, row["krylov_per_newton"] or 0, row["pc_setup_s"],
                     row["transport_per_step_s"] or 0, r["cpu"]), flush=True)
            rows.append(row)
    name = "solver_study_tiny" if args.tiny else "solver_study"
    out = os.path.join(args.work if args.tiny else args.results, name + ".csv")
    if args.merge and not args.tiny and os.path.exists(out):
        done = {(r["grains"], r["solver"]) for r in rows}
        kept = []
        for r in wb.read_csv(out):
            if (int(r["grains"]), r["solver"]) in done:
                continue
            for k in COLUMNS:
                if k not in ("solver", "note") and r.get(k, "") != "":
                    r[k] = float(r[k])
            r["status"], r["grains"] = int(r["status"]), int(r["grains"])
            kept.append(r)
        rows = sorted(kept + rows, key=lambda r: (r["grains"], list(SOLVERS).index(r["solver"])
                                                  if r["solver"] in SOLVERS else 99))
    wb.write_csv(out, rows, COLUMNS)
    got = wb.check_csv(out, COLUMNS, len(rows))
    if args.tiny:
        if not all(r["status"] == "0" and int(r["steps"]) > 0 for r in got):
            raise SystemExit("check failed: a tiny solver run failed: %r" % got)
        print("tiny solver study: CSV sane")
        return
    plot(rows, os.path.join(args.results, name + ".png"))


def plot(rows, path):
    plt = wb.plt()
    sizes = sorted({r["grains"] for r in rows})
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    names = []
    for r in rows:
        if r["solver"] not in names:
            names.append(r["solver"])
    w = 0.8 / max(len(sizes), 1)
    for j, n in enumerate(sizes):
        per = [next((r for r in rows if r["grains"] == n and r["solver"] == s), None) for s in names]
        x = [i + j * w for i in range(len(names))]
        axes[0].bar(x, [(p.get("cpu_per_step_est") or 0) if p and p["status"] == 0 else 0 for p in per], w,
                    label="%d grains" % n)
        axes[1].bar(x, [(p.get("pc_setup_cpu_est") or 0) / max(p["steps"], 1) if p and p["status"] == 0 else 0
                        for p in per], w, label="%d grains" % n)
    for ax, t in zip(axes, ["transport CPU s per step (estimate)", "PCSetUp CPU s per step (estimate)"]):
        ax.set_xticks([i + 0.4 - w / 2 for i in range(len(names))])
        ax.set_xticklabels([s.split(" ")[0] for s in names], rotation=30, fontsize=8)
        ax.set_yscale("log")
        ax.set_title(t, fontsize=9)
        ax.legend(fontsize=7)
    loads = [r["load_avg"] for r in rows]
    fig.suptitle("solver study, fixed dt, same steps per solver; load average %.1f-%.1f on 2 cores"
                 % (min(loads), max(loads)), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print("wrote %s" % path)


if __name__ == "__main__":
    main()
