#!/usr/bin/python3
"""Scaling study (issue 11, item 4): cost and memory against the number of grains.

    benchmarks/scaling.py [--build build] [--sizes 2500,20000,160000] [--steps 8] [--ranks 1,2]
    benchmarks/scaling.py --tiny          # ctest: 300 and 600 grains, 1 and 2 ranks, < 20 s

Each size is the default 2500-grain packing (cached) tiled k×k×k (-packing_tile; 300 grains
in tiny mode), so the set-up is the one README recommends for large samples. Each run loads
the sample homogeneously (-load_mode homogeneous) with a fixed step (-dt_adapt 0) for a few
steps, so the cost per Newton iteration is measured at the same Δt at every size. Per run:
set-up (packing = cache read + tiling, tessellation; from run.log), the transport stages
(PETSc log stages Bridges, Residual, Jacobian, Solve, from summary.json) per Newton iteration,
Newton and Krylov iterations, peak resident memory (summary.json's peak_memory_bytes: each
rank's getrusage maximum, summed and the largest) and PETSc's own memory by object type (-log_view's "Memory usage" table: matrices, vectors, preconditioner, Krylov solver).
The fitted growth exponent of each cost with N is the least-squares slope in log–log.
Writes benchmarks/results/scaling.csv and scaling.png (or, with --tiny, a scratch directory).
Every run is started from an argument vector; nothing passes through a shell.
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "speed"))
import wpbench  # noqa: E402  (shared run/CSV helpers of the benchmarks)

COLUMNS = ["grains", "ranks", "tiles", "status", "wall_s", "cpu_s", "load",
           "packing_s", "tessellation_s", "transport_s", "steps", "newton", "krylov",
           "us_per_cell_newton", "krylov_per_newton", "peak_rss_mb", "bytes_per_grain",
           "marginal_bytes_per_grain", "transport_cpu_s", "halo"]


def run_one(build, base, tiles, ranks, steps, dt, cache, out):
    args = ["-packing_n", str(base), "-packing_tile", "%d,%d,%d" % tiles,
            "-packing_cache_dir", cache, "-load_mode", "homogeneous", "-dt_adapt", "0",
            "-dt_initial", repr(dt), "-scan_max_time", repr(steps * dt * (1 + 1e-9)),
            "-log_view"] + wpbench.QUIET
    if base != 2500:
        args += ["-packing_aspect", "1,1,2.5"]
    exe = os.path.join(build, "wetpack")
    argv = [exe] + args + ["-output_dir", out]
    if ranks > 1:
        argv = ["mpiexec", "--oversubscribe", "-n", str(ranks)] + argv
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    la = wpbench.load_average()
    t0 = time.perf_counter()
    with open(out.rstrip("/") + ".log", "w") as log:
        p = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=env)
        _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    rc = os.waitstatus_to_exitcode(status)
    with open(out.rstrip("/") + ".log") as f:
        text = f.read()
    rss_total = rss_max = ru.ru_maxrss * 1024.0  # a lone child's; summary.json has the ranks'
    row = {"ranks": ranks, "tiles": "x".join(map(str, tiles)), "status": rc, "wall_s": wall,
           "cpu_s": ru.ru_utime + ru.ru_stime, "load": la, "peak_rss_mb": rss_max / 2**20}
    m = re.search(r"sample of (\d+) grains.*packing ([0-9.]+) s, tessellation ([0-9.]+) s", text)
    if m:
        row.update(grains=int(m.group(1)), packing_s=float(m.group(2)),
                   tessellation_s=float(m.group(3)))
    m = re.search(r"tessellation ghost halo ([0-9.]+)", text)
    if m:
        row["halo"] = float(m.group(1))
    summary = None
    if os.path.isfile(os.path.join(out, "summary.json")):
        with open(os.path.join(out, "summary.json")) as f:
            summary = json.load(f)
    if summary and summary.get("peak_memory_bytes"):
        rss_total = summary["peak_memory_bytes"]["total"]
        rss_max = summary["peak_memory_bytes"]["max_rank"]
        row["peak_rss_mb"] = rss_max / 2**20
    if summary:
        row.update(steps=summary.get("accepted_steps", summary.get("steps")), newton=summary.get("newton_iterations"),
                   krylov=summary.get("krylov_iterations"),
                   transport_s=wpbench.transport_seconds(summary))
        n, it = row.get("grains", 0), row["newton"] or 0
        if n and it:
            row["us_per_cell_newton"] = 1e6 * row["transport_s"] / (n * it) * ranks
            row["krylov_per_newton"] = row["krylov"] / it
        if n:
            row["bytes_per_grain"] = rss_total / n
    if isinstance(row.get("transport_s"), float) and wall > 0:
        # On a loaded machine wall time overstates the work: the transport's share of the
        # run's CPU time (user + system of all ranks) is the load-independent estimate.
        row["transport_cpu_s"] = row["transport_s"] * row["cpu_s"] / wall
    return row


def slope(rows, key):
    """Least-squares slope of log(key) against log(grains) over the one-rank rows."""
    pts = [(math.log(r["grains"]), math.log(r[key])) for r in rows
           if r.get("ranks") == 1 and isinstance(r.get(key), (int, float)) and r[key] > 0
           and r.get("grains")]
    if len(pts) < 2:
        return math.nan
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx > 0 else math.nan


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    one = sorted([r for r in rows if r.get("ranks") == 1 and r.get("grains")],
                 key=lambda r: r["grains"])
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for key, label in (("packing_s", "packing (cache + tiling)"),
                       ("tessellation_s", "tessellation"), ("transport_s", "transport stages"),
                       ("wall_s", "whole run (wall)")):
        xs = [r["grains"] for r in one if isinstance(r.get(key), float) and r[key] > 0]
        ys = [r[key] for r in one if isinstance(r.get(key), float) and r[key] > 0]
        if xs:
            k = slope(one, key)
            fit = "slope %.2f" % k if math.isfinite(k) else "no fit (too few nonzero times)"
            ax[0].loglog(xs, ys, "o-", label="%s, %s" % (label, fit))
    ax[0].set_xlabel("grains N")
    ax[0].set_ylabel("seconds (one rank)")
    ax[0].set_title("cost against N (fixed-step homogeneous loading)")
    ax[0].legend(fontsize=8)
    ax[0].grid(True, which="both", alpha=0.3)
    xs = [r["grains"] for r in one]
    ax[1].semilogx(xs, [r.get("bytes_per_grain", math.nan) / 1e3 for r in one], "o-",
                   label="peak RSS per grain")
    marg = [(r["grains"], r["marginal_bytes_per_grain"] / 1e3) for r in one
            if isinstance(r.get("marginal_bytes_per_grain"), float)]
    if marg:
        ax[1].semilogx([m[0] for m in marg], [m[1] for m in marg], "^--",
                       label="peak RSS per added grain (from the next smaller size)")
    ax[1].semilogx(xs, [r.get("us_per_cell_newton", math.nan) for r in one], "s-",
                   label="µs per cell per Newton iteration")
    ax[1].axhline(9.0, color="grey", ls="--", lw=0.8, label="target 9 kB per grain")
    ax[1].set_xlabel("grains N")
    ax[1].set_title("memory (kB/grain) and Newton cost (µs/cell)")
    ax[1].legend(fontsize=8)
    ax[1].grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print("wrote %s" % path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(wpbench.REPO, "build"))
    ap.add_argument("--sizes", default="2500,20000,160000")
    ap.add_argument("--ranks", default="1", help="rank counts at the largest size, e.g. 1,2")
    ap.add_argument("--steps", type=int, default=8)
    ap.add_argument("--dt", type=float, default=2.0)
    ap.add_argument("--out", default=os.path.join(wpbench.REPO, "out", "bench_scaling"))
    ap.add_argument("--results", default=wpbench.RESULTS)
    ap.add_argument("--cache", default=None, help="packing cache (default OUT/packings)")
    ap.add_argument("--tiny", action="store_true")
    ap.add_argument("--merge", default=None,
                    help="comma list of earlier scaling.csv files: their rows of (grains, ranks) "
                         "not run now are kept (first file wins), e.g. a 1.28M run made alone")
    a = ap.parse_args()
    base = 300 if a.tiny else 2500
    sizes = [300, 600] if a.tiny else [int(s) for s in a.sizes.split(",")]
    strong = [1, 2] if a.tiny else [int(r) for r in a.ranks.split(",")]
    steps = 3 if a.tiny else a.steps
    cache = a.cache or os.path.join(a.out, "packings")
    os.makedirs(cache, exist_ok=True)
    os.makedirs(a.out, exist_ok=True)
    rows = []
    for n in sizes:
        t = n // base
        if t * base != n:
            raise SystemExit("size %d is not a multiple of the %d-grain tile" % (n, base))
        k = round(t ** (1.0 / 3.0))
        tiles = (k, k, k) if k ** 3 == t else (t, 1, 1)
        for ranks in (strong if n == sizes[-1] else [1]):
            out = os.path.join(a.out, "n%d_np%d" % (n, ranks))
            r = run_one(a.build, base, tiles, ranks, steps, a.dt, cache, out)
            print("N %s ranks %d: status %s, wall %.1f s, transport %s s, %s µs/cell/Newton, "
                  "%s B/grain" % (r.get("grains"), ranks, r["status"], r["wall_s"],
                                  wpbench.fmt(r.get("transport_s")),
                                  wpbench.fmt(r.get("us_per_cell_newton")),
                                  wpbench.fmt(r.get("bytes_per_grain"))), flush=True)
            rows.append(r)
    for path in (a.merge.split(",") if a.merge else []):
        have = {(r.get("grains"), r["ranks"]) for r in rows}
        for r in wpbench.check_csv(path, COLUMNS, min_rows=1):
            row = {}
            for k in COLUMNS:
                v = r.get(k, "")
                try:
                    row[k] = int(v) if k in ("grains", "ranks", "status", "steps", "newton",
                                             "krylov") else float(v)
                except ValueError:
                    row[k] = v if v != "" else None
            if (row["grains"], row["ranks"]) not in have:
                row["marginal_bytes_per_grain"] = None
                rows.append(row)
                have.add((row["grains"], row["ranks"]))
        print("merged rows of %s" % path)
    rows.sort(key=lambda r: (r.get("grains") or 0, r["ranks"]))
    # Memory per added grain (the fixed part of a process, PETSc, MPI and HDF5, cancels).
    one = sorted([r for r in rows if r["ranks"] == 1 and r.get("bytes_per_grain")],
                 key=lambda r: r["grains"])
    for lo, hi in zip(one, one[1:]):
        hi["marginal_bytes_per_grain"] = ((hi["bytes_per_grain"] * hi["grains"] -
                                           lo["bytes_per_grain"] * lo["grains"]) /
                                          (hi["grains"] - lo["grains"]))
    results = a.out if a.tiny else a.results
    csv_path = os.path.join(results, "scaling.csv")
    wpbench.write_csv(csv_path, rows, COLUMNS)
    for key in ("tessellation_s", "transport_s", "bytes_per_grain", "us_per_cell_newton"):
        print("growth exponent of %s with N: %.3f" % (key, slope(rows, key)))
    plot(rows, os.path.join(results, "scaling.png"))
    if a.tiny:
        got = wpbench.check_csv(csv_path, COLUMNS, min_rows=3)
        bad = [r for r in got if r["status"] != "0"]
        if bad:
            raise SystemExit("check failed: a run did not end normally: %s" % bad[0])
        g = {(int(r["grains"]), int(r["ranks"])): r for r in got}
        if (600, 1) not in g or (600, 2) not in g or (300, 1) not in g:
            raise SystemExit("check failed: sizes/ranks missing: %s" % sorted(g))
        # The tiled sample has exactly twice the grains; one and two ranks do the same steps.
        if g[(600, 1)]["steps"] != g[(600, 2)]["steps"]:
            raise SystemExit("check failed: 1 and 2 ranks took different step counts")
        print("tiny scaling check passed")


if __name__ == "__main__":
    main()
