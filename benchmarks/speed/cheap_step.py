#!/usr/bin/python3
"""The cheap hydraulic step (issue 10, item 5): the same runs with a build of the old main
(--base) and with this build, side by side, and a check that their retention curves are the
same bit for bit (the step got cheaper, not different).

    /usr/bin/python3 benchmarks/speed/cheap_step.py --base BASE_BUILD [--cases explicit,limits,a,bnd]
        [--repeats 3] [--callgrind] [--tiny]

Cases (wpbench.case_options):
  explicit  case a's options, forward Euler at dt = 0.003 (the issue's probe) for 3 and for 6
            time units (1000 and 2000 steps); the cost of one step is the difference of the
            two runs' CPU times over the difference of their steps (set-up cancels out), and
            the transport stages' time per step of the longer run;
  a         case a, implicit, defaults (window 0.4-0.6, one loop);
  bnd       the default scene (fig3b 0.1-0.9, two loops);
  limits    the issue's own probe: inputs/capdem.opts (the authors' limiters on) on its
            0.4-0.6 window (-scene_run 1), forward Euler at dt = 0.003 for 3 and 6 time units,
            as `explicit`, on ../shared/data/column2500.csv (a packing the build makes and
            exports when it is absent, or with --tiny).
Per run: CPU time of the whole run (wait4), the PETSc stages Bridges, Residual, Jacobian and
Solve (summary.json), steps, Newton and Krylov iterations, load average. The minimum over
--repeats is kept. --callgrind adds load-independent instruction counts per step (valgrind
--tool=callgrind collecting only inside FlowProblem::try_step / try_explicit_step / accept and
FlowDiagnostics::sample_state; 100 explicit steps, the implicit steps of the first 20 time
units, about 8).
--tiny (ctest): 300 grains, the explicit and implicit tiny runs with --base = this build and
-transport_jacobian product against the default (direct) assembly, both on J's default pattern;
checks the CSV and that the retention curves are identical.
CSV/PNG: benchmarks/results/cheap_step.* (the commit column is what the build's summary.json
names: the commit the build was configured at, "unknown" for a build outside git).
"""
import filecmp
import json
import math
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wpbench as wb  # noqa: E402

COLUMNS = ["case", "side", "commit", "status", "steps", "newton", "krylov", "cpu_s", "wall_s",
           "transport_s", "bridges_s", "residual_s", "jacobian_s", "solve_s", "ms_per_step",
           "cpu_ms_per_step", "Ir_per_step", "identical_to_base", "loop_error_pct", "load_avg"]
STAGES = ("Bridges", "Residual", "Jacobian", "Solve")


def explicit_options(base_opts, t):
    return base_opts + ["-transport_scheme", "explicit", "-dt_initial", "0.003", "-dt_max",
                        "0.003", "-scan_max_time", str(t)]


def limits_options(args, work):
    """inputs/capdem.opts on its 0.4-0.6 window, on the authors' packing or (absent, or
    --tiny) on a packing this build makes and exports first."""
    packing = None if args.tiny else wb.authors_packing()
    if packing is None:
        packing = os.path.join(work, "limits-packing.csv")
        if not os.path.isfile(packing):
            size = wb.TINY_SAMPLE if args.tiny else []
            r = wb.run_wetpack(args.build, size + wb.QUIET + ["-scan_max_time", "0",
                               "-packing_export", packing], os.path.join(work, "limits-export"))
            if r["status"] != 0 or not os.path.isfile(packing):
                sys.exit("cheap_step.py: could not export a packing (%s)" % r["log"].strip())
    return ["-options_file", os.path.join(wb.REPO, "inputs", "capdem.opts"), "-scene_run", "1",
            "-packing_file", packing]


def best_run(build, args, out_dir, repeats):
    """Runs `repeats` times; returns the run with the least CPU time (its directory kept)."""
    best = None
    for k in range(repeats):
        d = out_dir if k == 0 else out_dir + ".r%d" % k
        r = wb.run_wetpack(build, args, d)
        if r["status"] != 0:
            return r
        if best is None or r["cpu"] < best["cpu"]:
            best = r
    return best


def row_of(case, side, r):
    s = r["summary"] or {}
    st = s.get("stage_wall_seconds") or {}
    row = {"case": case, "side": side, "commit": s.get("git_commit", ""),
           "status": "ok" if r["status"] == 0 else "failed(%d)" % r["status"],
           "steps": s.get("steps", ""), "newton": s.get("newton_iterations", ""),
           "krylov": s.get("krylov_iterations", ""), "cpu_s": r["cpu"], "wall_s": r["wall"],
           "transport_s": wb.transport_seconds(s), "load_avg": max(r["load0"], r["load1"])}
    for k in STAGES:
        row[k.lower() + "_s"] = st.get(k, 0.0)
    if s.get("steps"):
        row["ms_per_step"] = 1e3 * row["transport_s"] / s["steps"]
    return row


def retention(d):
    """retention.csv files of a run directory (a scene writes one per run)."""
    out = []
    for root, _, files in os.walk(d):
        out += [os.path.join(root, f) for f in files if f == "retention.csv"]
    return sorted(os.path.relpath(p, d) for p in out)


def identical(d_base, d_new):
    a, b = retention(d_base), retention(d_new)
    return bool(a) and a == b and all(
        filecmp.cmp(os.path.join(d_base, p), os.path.join(d_new, p), shallow=False) for p in a)


def callgrind_ir(build, args, out_dir):
    """Instructions executed inside the step functions (callgrind), and the run's steps."""
    exe = os.path.join(build, "wetpack")
    os.makedirs(out_dir, exist_ok=True)
    cg = os.path.join(out_dir, "callgrind.out")
    toggles = ["wetpack::transport::FlowProblem::try_step*",
               "wetpack::transport::FlowProblem::try_explicit_step*",
               "wetpack::transport::FlowProblem::accept*",
               "wetpack::transport::FlowDiagnostics::sample_state*"]
    argv = (["valgrind", "--tool=callgrind", "--collect-atstart=no", "--callgrind-out-file=" + cg]
            + ["--toggle-collect=" + t for t in toggles] + [exe] + list(args)
            + ["-output_dir", os.path.join(out_dir, "run")])
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    with open(os.path.join(out_dir, "valgrind.log"), "w") as log:
        st = subprocess.call(argv, stdout=log, stderr=subprocess.STDOUT, env=env)
    if st != 0 or not os.path.isfile(cg):
        return math.nan, 0
    ir = math.nan
    with open(cg) as f:
        for line in f:
            m = re.match(r"(summary|totals):\s+(\d+)", line)
            if m:
                ir = float(m.group(2))
    with open(os.path.join(out_dir, "run", "summary.json")) as f:
        steps = json.load(f).get("steps", 0)
    return ir, steps


def main():
    ap = wb.common_argparser(__doc__)
    ap.add_argument("--base", default=None,
                    help="build directory of the old main (default: this build, i.e. a self-check)")
    ap.add_argument("--cases", default="explicit,limits,a,bnd")
    ap.add_argument("--callgrind", action="store_true")
    ap.add_argument("--merge", action="store_true", help="keep rows of other cases in the CSV")
    ap.add_argument("--plot_only", action="store_true", help="redraw the PNG from the CSV")
    args = ap.parse_args()
    if args.plot_only:
        plot(wb.read_csv(os.path.join(args.results, "cheap_step.csv")),
             os.path.join(args.results, "cheap_step.png"))
        return
    base_build = args.base or args.build
    cache = wb.cache_dir(args)
    work = os.path.join(args.work, "tiny" if args.tiny else "full", "cheap_step")
    sides = [("base", base_build, []), ("new", args.build, [])]
    if args.tiny:  # no old build in ctest: the product form against the default assembly
        # (both on J's default pattern: the direct assembly is bit for bit the product's)
        sides = [("base", args.build, ["-transport_jacobian", "product"]), ("new", args.build, [])]
    rows = []
    for case in args.cases.split(","):
        if case == "limits":
            opts = limits_options(args, work)
        else:
            opts, _ = wb.case_options("a" if case == "explicit" else case, args.tiny)
        opts = opts + wb.QUIET + ["-packing_cache_dir", cache]
        # Both sides read the packing from the cache (a base build older than 24 Dec made a
        # fresh packing that differed from its cached copy at round-off). A run of no time
        # puts it there first.
        wb.run_wetpack(args.build, opts + ["-scan_max_time", "0"],
                       os.path.join(work, "%s-warm-cache" % case))
        if case in ("explicit", "limits"):
            t1, t2 = (0.3, 0.6) if args.tiny else (3, 6)
            runs = {}
            for side, build, extra in sides:
                for t in (t1, t2):
                    d = os.path.join(work, "%s-%s-t%g" % (case, side, t))
                    runs[side, t] = best_run(build, explicit_options(opts, t) + extra, d,
                                             args.repeats)
                row = row_of(case, side, runs[side, t2])
                s1, s2 = runs[side, t1]["summary"] or {}, runs[side, t2]["summary"] or {}
                if s1.get("steps") and s2.get("steps") and s2["steps"] > s1["steps"]:
                    row["cpu_ms_per_step"] = 1e3 * (runs[side, t2]["cpu"] - runs[side, t1]["cpu"]) / (
                        s2["steps"] - s1["steps"])
                rows.append(row)
            same = identical(runs["base", t2]["dir"], runs["new", t2]["dir"])
        else:
            runs = {}
            ref = wb.reference_dir(args.work, case, args.tiny)
            for side, build, extra in sides:
                d = os.path.join(work, "%s-%s" % (case, side))
                runs[side] = best_run(build, opts + extra, d, args.repeats)
                rows.append(row_of(case, side, runs[side]))
                # Against the case's reference (references.py), when there is one.
                if os.path.isdir(ref) and runs[side]["status"] == 0:
                    rows[-1]["loop_error_pct"] = 100.0 * wb.loop_error(
                        runs[side]["dir"], ref, wb.case_options(case, args.tiny)[1])
            same = identical(runs["base"]["dir"], runs["new"]["dir"])
        for r in rows:
            if r["case"] == case:
                r["identical_to_base"] = "yes" if same else "NO"
        if args.callgrind and not args.tiny:
            cg_opts = explicit_options(opts, 0.3) if case in ("explicit", "limits") else opts + [
                "-scan_max_time", "20"]
            for side, build, extra in sides:
                ir, steps = callgrind_ir(build, cg_opts + extra,
                                         os.path.join(work, "callgrind-%s-%s" % (case, side)))
                for r in rows:
                    if r["case"] == case and r["side"] == side and steps:
                        r["Ir_per_step"] = ir / steps
    # The tiny mode's CSV stays in the work directory (not the source tree's results).
    path = os.path.join(args.work if args.tiny else args.results,
                        "cheap_step%s.csv" % ("_tiny" if args.tiny else ""))
    if args.merge and os.path.isfile(path):
        done = {r["case"] for r in rows}
        rows = [r for r in wb.read_csv(path) if r["case"] not in done] + rows
    wb.write_csv(path, rows, COLUMNS)
    for r in rows:
        print("%-9s %-4s steps %-6s transport %8s s  %8s ms/step  cpu/step %8s ms  Ir/step %10s  "
              "identical %s" % (r["case"], r["side"], r["steps"], wb.fmt(r["transport_s"]),
                                wb.fmt(r.get("ms_per_step", "")), wb.fmt(r.get("cpu_ms_per_step", "")),
                                wb.fmt(r.get("Ir_per_step", "")), r.get("identical_to_base", "")))
    if args.tiny:
        wb.check_csv(path, COLUMNS, min_rows=2)
        bad = [r["case"] for r in rows if r.get("identical_to_base") != "yes"]
        if bad:
            raise SystemExit("check failed: retention differs between the two sides in %s" % bad)
        for r in rows:
            if r["status"] != "ok":
                raise SystemExit("check failed: a run failed: %s" % r)
        print("tiny check passed")
        return
    plot(rows, os.path.join(args.results, "cheap_step.png"))


def plot(rows, path):
    plt = wb.plt()
    cases = []
    for r in rows:
        if r["case"] not in cases:
            cases.append(r["case"])
    fig, axes = plt.subplots(1, len(cases), figsize=(4 * len(cases), 4), squeeze=False)
    colors = {"Bridges": "#4c72b0", "Residual": "#55a868", "Jacobian": "#c44e52", "Solve": "#8172b2"}
    for ax, case in zip(axes[0], cases):
        rs = [r for r in rows if r["case"] == case]
        for x, r in enumerate(rs):
            bottom = 0.0
            for k in STAGES:
                v = float(r[k.lower() + "_s"] or 0.0)
                ax.bar(x, v, bottom=bottom, color=colors[k], label=k if x == 0 else None)
                bottom += v
            extra = "\nCPU %.1f s" % float(r["cpu_s"])
            if r.get("cpu_ms_per_step") not in (None, ""):
                extra = "\n%.2f ms/step (CPU)" % float(r["cpu_ms_per_step"])
            if r.get("Ir_per_step") not in (None, ""):
                extra += "\n%.1f M instr./step" % (float(r["Ir_per_step"]) / 1e6)
            ax.text(x, bottom, "%.1f s%s" % (bottom, extra), ha="center", va="bottom", fontsize=8)
        ax.set_xticks(range(len(rs)))
        ax.set_xticklabels([r["side"] for r in rs], fontsize=8)
        title = "%s (identical: %s)" % (case, rs[0].get("identical_to_base", ""))
        errs = [r.get("loop_error_pct", "") for r in rs]
        if all(e not in ("", None) for e in errs):  # against the case's reference
            title += "\nloop error " + " / ".join("%.3g %%" % float(e) for e in errs)
        ax.set_title(title, fontsize=9)
        ax.set_ylabel("transport stages, wall [s] (min of repeats)")
        top = max(sum(float(r[k.lower() + "_s"] or 0.0) for k in STAGES) for r in rs)
        ax.set_ylim(0.0, 1.45 * top if top > 0 else 1.0)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print("wrote %s" % path)


if __name__ == "__main__":
    main()
