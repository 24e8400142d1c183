#!/usr/bin/python3
"""How many grains a retention loop needs (issue 11, item 5).

    benchmarks/rve_study.py [--build build] [--plan 500:1-4,2500:1-3,20000:1-2]
    benchmarks/rve_study.py --tiny     # ctest: 300 grains, two seeds, short window

The 0.1-0.9 loop under homogeneous loading (θ 5-60°, one cycle) at several sizes and seeds.
Up to 4000 grains each sample is its own DEM packing (box 1 x 1 x 2.5); larger ones are the
2500-grain packing of that seed tiled and relaxed (-packing_tile_relax 0.9, which at 4000
grains lies within the seed-to-seed spread of untiled packings: benchmarks/tile_loop.py).
Per size: the spread (largest loop error between two seeds) and each sample's loop error
against every sample of the largest size (min, mean, max). Loop errors are the project's
(src/plot/loop_error.py). Writes benchmarks/results/rve_study.csv and rve_study.png.
Every run is started from an argument vector.
"""
import argparse
import itertools
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "speed"))
import wpbench  # noqa: E402

COLUMNS = ["grains", "seed", "how", "status", "cpu_s", "spread_at_size", "error_vs_largest_min",
           "error_vs_largest_mean", "error_vs_largest_max"]


def parse_plan(text):
    plan = []
    for item in text.split(","):
        n, seeds = item.split(":")
        lo, hi = (int(x) for x in seeds.split("-"))
        plan.append((int(n), list(range(lo, hi + 1))))
    return plan


def sample_options(n, seed):
    if n <= 4000:
        return ["-packing_n", str(n), "-packing_aspect", "1,1,2.5", "-seed", str(seed)], "DEM"
    t = round((n / 2500) ** (1.0 / 3.0))
    if t ** 3 * 2500 != n:
        raise SystemExit("sizes above 4000 must be 2500 k^3 (tiled): %d" % n)
    return (["-packing_n", "2500", "-packing_aspect", "1,1,2.5", "-seed", str(seed),
             "-packing_tile", "%d,%d,%d" % (t, t, t), "-packing_tile_relax", "0.9"],
            "2500 tiled %dx%dx%d, relaxed 0.9" % (t, t, t))


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    sizes = sorted({r["grains"] for r in rows})
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for r in rows:
        if r["grains"] != sizes[-1]:
            ax.loglog(r["grains"], 100 * r["error_vs_largest_mean"], "o", color="C0", alpha=0.6)
    sp = [(n, 100 * max(r["spread_at_size"] for r in rows if r["grains"] == n)) for n in sizes]
    ax.loglog([p[0] for p in sp], [p[1] for p in sp], "s-", color="C1",
              label="seed-to-seed spread at the size")
    ax.plot([], [], "o", color="C0", label="loop error against the largest size (mean)")
    ax.axhline(1.0, color="grey", ls="--", lw=0.8, label="1 %")
    ax.set_xlabel("grains N")
    ax.set_ylabel("loop error [%]")
    ax.set_title("how many grains a loop needs (0.1-0.9, homogeneous)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print("wrote %s" % path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(wpbench.REPO, "build"))
    ap.add_argument("--plan", default="500:1-4,2500:1-3,20000:1-2")
    ap.add_argument("--work", default=os.path.join(wpbench.REPO, "out", "bench_rve"))
    ap.add_argument("--cache", default=None)
    ap.add_argument("--results", default=wpbench.RESULTS)
    ap.add_argument("--tiny", action="store_true")
    a = ap.parse_args()
    plan = [(300, [1, 2])] if a.tiny else parse_plan(a.plan)
    window = ["-scan_s_min", "0.45", "-scan_s_max", "0.55"] if a.tiny else \
        ["-scan_s_min", "0.1", "-scan_s_max", "0.9"]
    common = ["-load_mode", "homogeneous", "-scan_cycles", "1",
              "-packing_cache_dir", a.cache or os.path.join(a.work, "packings")] + window + \
        wpbench.QUIET
    rows, dirs = [], {}
    for n, seeds in plan:
        for s in seeds:
            opts, how = sample_options(n, s)
            d = os.path.join(a.work, "n%d_seed%d" % (n, s))
            r = wpbench.run_wetpack(a.build, opts + common, d)
            dirs[(n, s)] = d
            rows.append({"grains": n, "seed": s, "how": how, "status": r["status"],
                         "cpu_s": r["cpu"]})
            print("N %d seed %d (%s): status %s, CPU %.1f s" % (n, s, how, r["status"], r["cpu"]),
                  flush=True)
    largest = max(n for n, _ in plan)
    top = [k for k in dirs if k[0] == largest]
    for n, seeds in plan:
        pairs = [(x, y) for x, y in itertools.permutations(seeds, 2)]
        spread = max((wpbench.loop_error(dirs[(n, x)], dirs[(n, y)]) for x, y in pairs),
                     default=float("nan"))
        for r in rows:
            if r["grains"] != n:
                continue
            r["spread_at_size"] = spread
            errs = [wpbench.loop_error(dirs[(n, r["seed"])], dirs[k]) for k in top
                    if k != (n, r["seed"])]
            r["error_vs_largest_min"] = min(errs)
            r["error_vs_largest_mean"] = sum(errs) / len(errs)
            r["error_vs_largest_max"] = max(errs)
            print("N %d seed %d: spread at this size %.3f %%, against the largest size %.3f-%.3f %%"
                  % (n, r["seed"], 100 * spread, 100 * min(errs), 100 * max(errs)))
    out = a.work if a.tiny else a.results
    path = os.path.join(out, "rve_study.csv")
    wpbench.write_csv(path, rows, COLUMNS)
    if a.tiny:
        got = wpbench.check_csv(path, COLUMNS, min_rows=2)
        if any(r["status"] != "0" for r in got):
            raise SystemExit("check failed: a run did not end normally")
        if wpbench.loop_error(dirs[(300, 1)], dirs[(300, 1)]) != 0.0:
            raise SystemExit("check failed: the loop error of a run against itself is not 0")
        if not rows[0]["spread_at_size"] > 0.0:
            raise SystemExit("check failed: two seeds gave the same loop")
        print("tiny rve check passed")
        return
    plot(rows, os.path.join(out, "rve_study.png"))


if __name__ == "__main__":
    main()
