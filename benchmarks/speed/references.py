#!/usr/bin/python3
"""Converged small-step references (issue 10, item 1).

    /usr/bin/python3 benchmarks/speed/references.py [--cases a,hom,bnd] [--levels K] [--tiny]

Per case a ladder of implicit runs, each halving the step control of the one before
(-dt_target_dS and -dt_max together): the change of the loop error between successive
levels shows whether the finest one is converged (< 0.1 %) or where it plateaus. The finest
level that finished is the case's reference (WORK/full/CASE/reference, a symbolic link), used
by work_precision.py. CSV: benchmarks/results/references.csv (tiny: references_tiny.csv),
PNG: references.png.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wpbench as wb  # noqa: E402

LADDER = [(0.004, 20.0), (0.002, 10.0), (0.001, 5.0), (0.0005, 2.5)]
TINY_LADDER = [(0.02, 50.0), (0.01, 25.0)]
COLUMNS = ["case", "level", "dt_target_dS", "dt_max", "status", "steps", "newton", "failed_solves",
           "cpu_s", "wall_s", "transport_s", "load_avg", "change_vs_previous", "error_vs_finest"]


def main():
    ap = wb.common_argparser(__doc__)
    ap.add_argument("--cases", default=None, help="comma list (default a,hom,bnd; tiny: hom)")
    ap.add_argument("--levels", type=int, default=3, help="levels of the ladder (default 3)")
    args = ap.parse_args()
    ladder = TINY_LADDER if args.tiny else LADDER[:args.levels]
    cache = wb.cache_dir(args)
    rows = []
    for case in (args.cases or ("hom" if args.tiny else "a,hom,bnd")).split(","):
        opts, window = wb.case_options(case, args.tiny)
        base = os.path.join(args.work, "tiny" if args.tiny else "full", case)
        dirs = []
        for k, (tds, dtm) in enumerate(ladder):
            d = os.path.join(base, "ref_L%d" % k)
            argv = opts + wb.QUIET + ["-packing_cache_dir", cache, "-dt_target_dS", repr(tds),
                                      "-dt_max", repr(dtm)]
            if args.force or not wb.finished(d):
                r = wb.run_wetpack(args.build, argv, d)
                print("%s L%d (dS %g, dt_max %g): status %d, %.1f s cpu, %.1f s wall, load %.1f"
                      % (case, k, tds, dtm, r["status"], r["cpu"], r["wall"], r["load0"]), flush=True)
                row = {"status": r["status"], "cpu_s": r["cpu"], "wall_s": r["wall"],
                       "load_avg": 0.5 * (r["load0"] + r["load1"])}
                s = r["summary"]
            else:  # reuse a finished run (its times from its own summary)
                s = wb.json.load(open(os.path.join(d, "summary.json")))
                row = {"status": 0, "cpu_s": float("nan"), "wall_s": s.get("wall_seconds"), "load_avg": float("nan")}
            row.update(case=case, level=k, dt_target_dS=tds, dt_max=dtm)
            if s:
                row.update(steps=s.get("steps"), newton=s.get("newton_iterations"),
                           failed_solves=s.get("failed_solves"), transport_s=wb.transport_seconds(s))
            if dirs:
                row["change_vs_previous"] = wb.loop_error(dirs[-1], d, window)
            if row["status"] == 0:
                dirs.append(d)
            rows.append(row)
        if dirs:
            finest = dirs[-1]
            for row in rows:
                if row["case"] == case and row["status"] == 0:
                    row["error_vs_finest"] = wb.loop_error(os.path.join(base, "ref_L%d" % row["level"]), finest, window)
            link = os.path.join(base, "reference")
            if os.path.islink(link):
                os.unlink(link)
            os.symlink(os.path.basename(finest), link)
            print("%s: reference %s" % (case, finest))
        if args.tiny and dirs:
            wb.self_error_check(dirs[-1])
    name = "references_tiny" if args.tiny else "references"
    out = os.path.join(args.results, name + ".csv")
    if args.tiny:
        out = os.path.join(args.work, name + ".csv")
    wb.write_csv(out, rows, COLUMNS)
    wb.check_csv(out, COLUMNS, 1)
    if not args.tiny:
        plot(rows, os.path.join(args.results, name + ".png"))


def plot(rows, path):
    plt = wb.plt()
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for case in sorted({r["case"] for r in rows}):
        pts = [(r["dt_target_dS"], r["change_vs_previous"]) for r in rows
               if r["case"] == case and isinstance(r.get("change_vs_previous"), float)]
        if pts:
            ax.loglog([p[0] * 2 for p in pts], [max(p[1], 1e-9) * 100 for p in pts], "o-", label=wb.CASE_TITLES[case])
    ax.axhline(0.1, color="grey", ls=":", label="0.1 %")
    ax.set_xlabel("-dt_target_dS of the coarser run of the pair (dt_max scaled with it)")
    ax.set_ylabel("loop error between the pair (%)")
    ax.set_title("References: change of the loop when the steps are halved", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print("wrote %s" % path)


if __name__ == "__main__":
    main()
