#!/usr/bin/python3
"""The 20 000-grain target of issue 10: wall time per accepted step at unchanged loop error,
this build against a build of the old main (--base), in the same script run.

    /usr/bin/python3 benchmarks/speed/twenty_k.py --base OLD_BUILD [--build build]
        [--repeats 3] [--packing P.csv] [--new_opts "-dt_target_dSr 0"] [--base_opts ""]

The runs: one 20 000-grain packing, made by --build with the default box shape and exported
(-packing_export WORK/twenty_k/p20k.csv; --packing to give one), imported by both builds with
-packing_file; the default scene's boundary driving over its initial wetting,
    wetpack -options_file inputs/fig3b.opts -scene_run 0 -packing_file P -output_plots 0
            -scan_max_time 3000 -dt_target_dS 0.02 -dt_max 50
(each build with the inputs/fig3b.opts of its own source tree when BUILD/../inputs has one),
plus --new_opts for this build (default -dt_target_dSr 0: the old main has no sample limit) and
--base_opts for the old one. "Unchanged loop error" is the same step control for both: the two
take the same steps and their psi_bar agree to the solver tolerance (column max_dpsi_bar, the
largest |difference| on the common S_r range, against the base's fastest run).
Per run: wall seconds (the summary's), accepted steps, Newton and Krylov iterations, the PETSc
stages Bridges, Residual, Jacobian, Solve, microseconds per cell per Newton iteration, load
average; per build the minimum over --repeats; the ratio of this build's wall per accepted step
to the base's (target: <= 0.25).
--tiny (ctest): 300 grains, 300 time units, --base = this build with --new_opts and
-transport_jacobian_pattern all; checks the CSV and that psi_bar agrees within 1e-6 of its range.
CSV: RESULTS/twenty_k.csv (--tiny: WORK/twenty_k_tiny.csv).
"""
import csv
import math
import os
import shlex
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wpbench as wb  # noqa: E402

COLUMNS = ["side", "commit", "rep", "status", "accepted_steps", "newton", "krylov", "wall_s",
           "cpu_s", "transport_s", "bridges_s", "residual_s", "jacobian_s", "solve_s",
           "wall_per_step_s", "us_per_cell_newton", "newton_per_step", "krylov_per_newton",
           "peak_rss_MB", "max_dpsi_bar", "ratio_to_base", "load_avg", "options", "dir"]


def fig3b_of(build):
    """inputs/fig3b.opts of the build's own source tree, or this repository's."""
    own = os.path.normpath(os.path.join(build, "..", "inputs", "fig3b.opts"))
    return own if os.path.isfile(own) else os.path.join(wb.REPO, "inputs", "fig3b.opts")


def wetting(run_dir):
    """(S_r, psi_bar) of the first wetting branch of a run's retention.csv."""
    S, P = [], []
    with open(os.path.join(run_dir, "retention.csv")) as f:
        for r in csv.DictReader(line for line in f if not line.startswith("#")):
            if r["phase"] == "wetting" and int(r["cycle"]) == 0:
                S.append(float(r["Sr"]))
                P.append(float(r["psi_bar"]))
    return S, P


def accepted_steps(run_dir):
    """Accepted steps: the rows of retention.csv with dt > 0 (an old build's summary.json
    has no accepted_steps, and its `steps` counts the initial record too)."""
    with open(os.path.join(run_dir, "retention.csv")) as f:
        return sum(1 for r in csv.DictReader(line for line in f if not line.startswith("#"))
                   if float(r["dt"]) > 0)


def max_dpsi(run_dir, ref_dir):
    import numpy as np
    S, P = (np.array(v) for v in wetting(run_dir))
    S0, P0 = (np.array(v) for v in wetting(ref_dir))
    order = np.argsort(S0)
    lo, hi = max(S.min(), S0.min()), min(S.max(), S0.max())
    m = (S >= lo) & (S <= hi)
    return float(np.max(np.abs(P[m] - np.interp(S[m], S0[order], P0[order]))))


def make_packing(args, work):
    if args.packing:
        return args.packing
    path = os.path.join(work, "p300.csv" if args.tiny else "p20k.csv")
    if not os.path.isfile(path):
        size = wb.TINY_SAMPLE if args.tiny else ["-packing_n", "20000"]
        r = wb.run_wetpack(args.build, size + wb.QUIET + ["-run", "dry", "-packing_cache_dir",
                           wb.cache_dir(args), "-packing_export", path],
                           os.path.join(work, "export"))
        if r["status"] != 0 or not os.path.isfile(path):
            sys.exit("twenty_k.py: could not make the packing: %s" % r["log"].strip()[-400:])
    return path


def row_of(side, rep, r, opts, cells):
    s = r["summary"] or {}
    st = s.get("stage_wall_seconds") or {}
    acc = accepted_steps(r["dir"]) if r["status"] == 0 else 0
    newton = s.get("newton_iterations", 0)
    wall = s.get("wall_seconds", r["wall"])
    row = {"side": side, "commit": s.get("git_commit", ""), "rep": rep,
           "status": "ok" if r["status"] == 0 else "failed(%d)" % r["status"],
           "accepted_steps": acc, "newton": newton, "krylov": s.get("krylov_iterations", ""),
           "wall_s": wall, "cpu_s": r["cpu"], "transport_s": wb.transport_seconds(s),
           "load_avg": max(r["load0"], r["load1"]), "options": " ".join(opts), "dir": r["dir"]}
    for k in ("Bridges", "Residual", "Jacobian", "Solve"):
        row[k.lower() + "_s"] = st.get(k, 0.0)
    pk = (s.get("peak_memory_bytes") or {}).get("total")
    if pk:
        row["peak_rss_MB"] = pk / 2**20
    if acc and newton:
        row["wall_per_step_s"] = wall / acc
        row["us_per_cell_newton"] = 1e6 * row["transport_s"] / (cells * newton)
        row["newton_per_step"] = newton / acc
        row["krylov_per_newton"] = (s.get("krylov_iterations") or 0) / newton
    return row


def rescore(path, args):
    rows = wb.read_csv(path)
    work = os.path.join(args.work, "full", "twenty_k")
    for r in rows:
        r["dir"] = r.get("dir") or os.path.join(work, "%s-r%d" % (r["side"], int(r["rep"]) - 1))
        if r["status"] != "ok":
            continue
        r["accepted_steps"] = acc = accepted_steps(r["dir"])
        newton, wall = float(r["newton"]), float(r["wall_s"])
        r["wall_per_step_s"] = wall / acc
        r["newton_per_step"] = newton / acc
    finish(rows)
    wb.write_csv(path, rows, COLUMNS)


def finish(rows):
    """max |d psi_bar| against the base's fastest run and the ratio of wall per step."""
    ok = [r for r in rows if r["status"] == "ok"]
    best = {}
    for r in ok:
        if r["side"] not in best or float(r["wall_per_step_s"]) < float(best[r["side"]]["wall_per_step_s"]):
            best[r["side"]] = r
    if "base" not in best or "new" not in best:
        return best
    for r in ok:
        r["max_dpsi_bar"] = max_dpsi(r["dir"], best["base"]["dir"])
        r["ratio_to_base"] = float(r["wall_per_step_s"]) / float(best["base"]["wall_per_step_s"])
    b, n = best["base"], best["new"]
    print("wall per accepted step (min of repeats): base %.4f s, new %.4f s, ratio %.3f (target "
          "<= 0.25); max |d psi_bar| %.3g" % (float(b["wall_per_step_s"]),
                                              float(n["wall_per_step_s"]), n["ratio_to_base"],
                                              n["max_dpsi_bar"]))
    return best


def main():
    ap = wb.common_argparser(__doc__)
    ap.add_argument("--base", default=None, help="build directory of the old main")
    ap.add_argument("--packing", default=None, help="a packing CSV to use instead of making one")
    ap.add_argument("--new_opts", default="-dt_target_dSr 0")
    ap.add_argument("--base_opts", default="")
    ap.add_argument("--rescore", action="store_true",
                    help="recompute the step counts, per-step columns and ratios of the CSV's "
                         "rows from their run directories (no runs)")
    args = ap.parse_args()
    if args.rescore:
        rescore(os.path.join(args.results, "twenty_k.csv"), args)
        return
    work = os.path.join(args.work, "tiny" if args.tiny else "full", "twenty_k")
    os.makedirs(work, exist_ok=True)
    packing = make_packing(args, work)
    cells = 300 if args.tiny else 20000
    base_build = args.base or args.build
    new_opts = shlex.split(args.new_opts)  # an argument vector, never a shell
    base_opts = shlex.split(args.base_opts)
    if args.tiny:
        base_build, base_opts = args.build, new_opts + ["-transport_jacobian_pattern", "all"]
    t_end = "300" if args.tiny else "3000"
    rows = []
    for side, build, extra in (("base", base_build, base_opts), ("new", args.build, new_opts)):
        opts = ["-options_file", fig3b_of(build), "-scene_run", "0", "-packing_file", packing,
                "-output_plots", "0", "-quiet", "-overwrite", "-scan_max_time", t_end,
                "-dt_target_dS", "0.02", "-dt_max", "50"] + extra
        for k in range(args.repeats):
            r = wb.run_wetpack(build, opts, os.path.join(work, "%s-r%d" % (side, k)))
            row = row_of(side, k + 1, r, opts, cells)
            rows.append(row)
            print("%-4s rep %d: %s, %s accepted steps, %s Newton, wall %s s, %s s per step" % (
                side, k + 1, row["status"], row["accepted_steps"], row["newton"],
                wb.fmt(row["wall_s"]), wb.fmt(row.get("wall_per_step_s", ""))))
    best = finish(rows)
    path = os.path.join(args.work if args.tiny else args.results,
                        "twenty_k%s.csv" % ("_tiny" if args.tiny else ""))
    wb.write_csv(path, rows, COLUMNS)
    if args.tiny:
        wb.check_csv(path, COLUMNS, min_rows=2)
        if "new" not in best or "base" not in best:
            sys.exit("check failed: a tiny run failed")
        _, P = wetting(best["base"]["dir"])
        span = max(P) - min(P)
        if not (best["new"]["max_dpsi_bar"] <= 1e-6 * max(span, 1e-300)):
            sys.exit("check failed: psi_bar of the two patterns differs by %g (range %g)"
                     % (best["new"]["max_dpsi_bar"], span))
        print("tiny check passed")


if __name__ == "__main__":
    main()
