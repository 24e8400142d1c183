#!/usr/bin/python3
"""The paper's scenes with another build (--base) and with this one, each with its own defaults
(issue 10: did a change of the defaults or of the solver cost accuracy or robustness anywhere?).

    /usr/bin/python3 benchmarks/speed/scenes_vs_base.py --base BASE_BUILD
        [--scenes fig3a,fig3c,fig4,fig5,fig6] [--tiny]

Per scene, one run per side of `wetpack -options_file inputs/SCENE.opts -output_plots 0`
(packing from the cache). Per run of the scene (one sub-directory per window and angle range):
accepted steps, Newton iterations and failed solves of each side, and the loop change, the loop
error (src/plot/loop_error.py) of the new loop against the base's; per scene the CPU time of each
side (wait4). No references: the loop change says how far the new defaults moved the loop, not
which side is closer to the converged one.
--tiny (ctest): fig4 on 300 grains, window 0.45-0.55, one loop, with this build on both sides;
checks the CSV and that the loop change is 0.
CSV: benchmarks/results/scenes_vs_base.csv (tiny: WORK/scenes_vs_base_tiny.csv).
"""
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wpbench as wb  # noqa: E402

COLUMNS = ["scene", "run", "base_steps", "new_steps", "base_newton", "new_newton",
           "base_failed", "new_failed", "loop_change_pct", "base_cpu_s", "new_cpu_s", "load_avg"]


def sub_runs(d):
    """The run directories of a scene's output (itself when it is a single run)."""
    if os.path.isfile(os.path.join(d, "summary.json")):
        return ["."]
    return sorted(s for s in os.listdir(d) if os.path.isfile(os.path.join(d, s, "summary.json")))


def summary(d):
    with open(os.path.join(d, "summary.json")) as f:
        return json.load(f)


def main():
    ap = wb.common_argparser(__doc__)
    ap.add_argument("--base", default=None, help="build directory of the other side (default: this build)")
    ap.add_argument("--scenes", default="fig3a,fig3c,fig4,fig5,fig6")
    args = ap.parse_args()
    scenes = ["fig4"] if args.tiny else args.scenes.split(",")
    base = args.base or args.build
    cache = wb.cache_dir(args)
    work = os.path.join(args.work, "tiny" if args.tiny else "full", "scenes")
    rows = []
    for scene in scenes:
        opts = ["-options_file", os.path.join(wb.REPO, "inputs", scene + ".opts")] + wb.QUIET + [
            "-packing_cache_dir", cache]
        if args.tiny:
            opts += wb.TINY_SAMPLE + ["-scene_windows", "0.45,0.55", "-scan_cycles", "1"]
        runs = {}
        for side, build in (("base", base), ("new", args.build)):
            runs[side] = wb.run_wetpack(build, opts, os.path.join(work, "%s-%s" % (scene, side)))
            print("%s %s: status %d, %.1f s CPU" % (scene, side, runs[side]["status"], runs[side]["cpu"]),
                  flush=True)
        if runs["base"]["status"] or runs["new"]["status"]:
            rows.append({"scene": scene, "run": "failed", "base_cpu_s": runs["base"]["cpu"],
                         "new_cpu_s": runs["new"]["cpu"]})
            continue
        for sub in sub_runs(runs["base"]["dir"]):
            a, b = os.path.join(runs["base"]["dir"], sub), os.path.join(runs["new"]["dir"], sub)
            sa, sb = summary(a), summary(b)
            err = wb.loop_error(b, a)
            rows.append({"scene": scene, "run": sub,
                         "base_steps": sa.get("accepted_steps", sa.get("steps")),
                         "new_steps": sb.get("accepted_steps", sb.get("steps")),
                         "base_newton": sa["newton_iterations"], "new_newton": sb["newton_iterations"],
                         "base_failed": sa["failed_solves"], "new_failed": sb["failed_solves"],
                         "loop_change_pct": 100.0 * err if not math.isnan(err) else err,
                         "base_cpu_s": runs["base"]["cpu"], "new_cpu_s": runs["new"]["cpu"],
                         "load_avg": max(runs["base"]["load1"], runs["new"]["load1"])})
    path = os.path.join(args.work if args.tiny else args.results,
                        "scenes_vs_base%s.csv" % ("_tiny" if args.tiny else ""))
    wb.write_csv(path, rows, COLUMNS)
    for r in rows:
        print("%-6s %-22s steps %s -> %s, Newton %s -> %s, failed %s -> %s, loop change %s %%"
              % (r["scene"], r["run"], r.get("base_steps"), r.get("new_steps"), r.get("base_newton"),
                 r.get("new_newton"), r.get("base_failed"), r.get("new_failed"),
                 wb.fmt(r.get("loop_change_pct", ""))))
    if args.tiny:
        wb.check_csv(path, COLUMNS, min_rows=1)
        bad = [r for r in rows if r["run"] == "failed" or not r["loop_change_pct"] == 0.0]
        if bad:
            raise SystemExit("check failed: %s" % bad)
        print("check passed: CSV columns, loop change 0 against itself")


if __name__ == "__main__":
    main()
