#!/usr/bin/python3
"""Tiled against untiled samples on the water loop (issue 11, item 2's second check).

    benchmarks/tile_loop.py [--build build] [--base 500] [--tiles 2,2,2] [--seeds 1,2,3]
    benchmarks/tile_loop.py --tiny     # ctest: 300 grains, tiles 1,1,1 (plumbing), short window

The 0.1-0.9 loop under homogeneous loading (θ 5-60°, one cycle) of a BASE-grain packing tiled
TILES (exact copies, and relaxed with -packing_tile_relax 0.9) is compared with untiled packings
of the same size and shape made with several seeds. The seed-to-seed spread is the largest
loop error between two untiled samples; a tiled sample passes when its loop error against
every untiled one lies within that spread. Loop errors are the project's
(src/plot/loop_error.py). Every run is started from an argument vector.
Writes benchmarks/results/tile_loop.csv (or, with --tiny, into the work directory).
"""
import argparse
import itertools
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "speed"))
import wpbench  # noqa: E402  (shared run/CSV helpers of the benchmarks)

COLUMNS = ["sample", "kind", "grains", "seed", "status", "cpu_s", "loop_error_min",
           "loop_error_max", "spread"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(wpbench.REPO, "build"))
    ap.add_argument("--base", type=int, default=500)
    ap.add_argument("--tiles", default="2,2,2")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--work", default=os.path.join(wpbench.REPO, "out", "bench_tile_loop"))
    ap.add_argument("--results", default=wpbench.RESULTS)
    ap.add_argument("--cache", default=None, help="packing cache (default WORK/packings)")
    ap.add_argument("--tiny", action="store_true")
    a = ap.parse_args()
    base = 300 if a.tiny else a.base
    # Tiny: one tile, so "tiled exact" is the seed-1 packing itself (loop error 0 against it).
    tiles = [1, 1, 1] if a.tiny else [int(t) for t in a.tiles.split(",")]
    seeds = [1, 2] if a.tiny else [int(s) for s in a.seeds.split(",")]
    n = base * tiles[0] * tiles[1] * tiles[2]
    window = ["-scan_s_min", "0.45", "-scan_s_max", "0.55"] if a.tiny else \
        ["-scan_s_min", "0.1", "-scan_s_max", "0.9"]
    # The tile's shape 1 x 1 x 2.5; the untiled sample has the tiled one's shape.
    aspect = [1.0 * tiles[0], 1.0 * tiles[1], 2.5 * tiles[2]]
    common = ["-load_mode", "homogeneous", "-scan_cycles", "1",
              "-packing_cache_dir", a.cache or os.path.join(a.work, "packings")] + window + \
        wpbench.QUIET
    runs = []
    for s in seeds:
        runs.append(("untiled seed %d" % s, "untiled", s,
                     ["-packing_n", str(n), "-packing_aspect", ",".join("%g" % x for x in aspect),
                      "-seed", str(s)]))
    tile_opt = ["-packing_n", str(base), "-packing_aspect", "1,1,2.5", "-seed", str(seeds[0]),
                "-packing_tile", ",".join(map(str, tiles))]
    runs.append(("tiled exact", "tiled", seeds[0], tile_opt))
    runs.append(("tiled relaxed 0.9", "tiled", seeds[0], tile_opt + ["-packing_tile_relax", "0.9"]))
    rows, dirs = [], {}
    for name, kind, seed, opts in runs:
        d = os.path.join(a.work, name.replace(" ", "_"))
        r = wpbench.run_wetpack(a.build, opts + common, d)
        dirs[name] = d
        rows.append({"sample": name, "kind": kind, "grains": n, "seed": seed,
                     "status": r["status"], "cpu_s": r["cpu"]})
        print("%s: status %s, CPU %.1f s" % (name, r["status"], r["cpu"]), flush=True)
    untiled = [r["sample"] for r in rows if r["kind"] == "untiled"]
    spread = max(wpbench.loop_error(dirs[x], dirs[y]) for x, y in itertools.permutations(untiled, 2))
    for r in rows:
        others = [u for u in untiled if u != r["sample"]]
        errs = [wpbench.loop_error(dirs[r["sample"]], dirs[u]) for u in others]
        r["loop_error_min"], r["loop_error_max"] = min(errs), max(errs)
        r["spread"] = spread
        print("%s: loop error against the untiled samples %.3f-%.3f %% (spread %.3f %%)" %
              (r["sample"], 100 * min(errs), 100 * max(errs), 100 * spread))
    out = a.work if a.tiny else a.results
    path = os.path.join(out, "tile_loop.csv")
    wpbench.write_csv(path, rows, COLUMNS)
    if a.tiny:
        got = wpbench.check_csv(path, COLUMNS, min_rows=len(runs))
        if any(r["status"] != "0" for r in got):
            raise SystemExit("check failed: a run did not end normally")
        # A run against itself has loop error 0: the comparison is the project's own.
        if wpbench.loop_error(dirs[untiled[0]], dirs[untiled[0]]) != 0.0:
            raise SystemExit("check failed: the loop error of a run against itself is not 0")
        if not spread > 0.0:
            raise SystemExit("check failed: two seeds gave the same loop (spread 0)")
        if wpbench.loop_error(dirs["tiled exact"], dirs[untiled[0]]) != 0.0:
            raise SystemExit("check failed: one exact tile is not its own packing's loop")
        print("tiny tile-loop check passed")


if __name__ == "__main__":
    main()
