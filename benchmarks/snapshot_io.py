#!/usr/bin/python3
"""Snapshot I/O (issue 11, item 3): bytes per grain of the state snapshots and their write
bandwidth, against the bandwidth `dd` measures on the same file system in the same script.

    /usr/bin/python3 benchmarks/snapshot_io.py --build BUILD [--work DIR] [--cache DIR]
        [--sizes 500,2500,4000,20000] [--ranks 1] [--dd-mb 256] [--out CSV] [--tiny]

Per size, one run of a short fixed-step homogeneous wetting (S_r 0.45 to 0.55, 25 steps of
dt = 2, a snapshot every 5 steps, 500 grains of aspect 1,1,2.5 or 2500 of it, tiled 2x2x2 for
4000 and 20000 grains). wetpack's run.log has one line per file written,
"# snapshot state_NNNN.h5: B bytes in T s" (T from creating the file to its rename, HDF5's
own writes through the page cache; no fsync; and the process CPU time C of it, "C s CPU")
and the same for each geometry_NNNN.h5. Before
the runs, `dd if=/dev/zero bs=1M count=--dd-mb` into --work three ways, the median of three
runs each: through the page cache (the path HDF5 takes), with conv=fdatasync (until on disk)
and with oflag=direct.
CSV columns: see COLUMNS; one row per size and file kind (state, geometry): the file count,
the median size, the largest bytes per grain, the median and shortest write time, the median
and best bandwidth, the three dd bandwidths, the median snapshot bandwidth over each and the
best over dd fdatasync, and the 1-minute load average after the run (on a shared machine the
wall time of a 10 ms write is mostly the scheduler's).
--tiny (ctest): 300 grains, 16 MB of dd; checks the CSV's columns, that every bandwidth is
positive and that no state snapshot exceeds 500 bytes per grain (timings are not checked).
"""
import argparse
import csv
import os
import re
import shutil
import statistics
import subprocess
import sys

COLUMNS = ["grains", "ranks", "kind", "files", "bytes_median", "bytes_per_grain_max",
           "write_s_median", "write_s_min", "MBps_median", "MBps_best", "dd_cache_MBps",
           "dd_fdatasync_MBps", "dd_direct_MBps", "ratio_cache", "ratio_fdatasync",
           "ratio_direct", "best_ratio_fdatasync", "cpu_s_median", "MBps_per_cpu_s", "loadavg"]
# grains -> (packing_n, tile per axis)
LAYOUT = {300: (300, 1), 500: (500, 1), 2500: (2500, 1), 4000: (500, 2), 20000: (2500, 2),
          160000: (2500, 4)}
LINE = re.compile(r"# (snapshot|geometry) (\S+\.h5): (\d+) bytes in ([0-9.eE+-]+) s "
                  r"\([0-9.]+ MB/s\), ([0-9.eE+-]+) s CPU")


def dd_MBps(path, mb, extra):
    """Bandwidth [MB/s] of dd writing `mb` MiB of zeros to `path` (removed afterwards)."""
    cmd = ["dd", "if=/dev/zero", "of=" + path, "bs=1M", "count=" + str(mb)] + extra
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    os.remove(path) if os.path.exists(path) else None
    m = re.search(r"(\d+) bytes .* copied, ([0-9.]+) s", out.stderr)
    if out.returncode != 0 or not m:
        print(f"snapshot_io: dd {' '.join(extra)} failed: {out.stderr.strip()}", file=sys.stderr)
        return float("nan")
    return 1e-6 * int(m.group(1)) / float(m.group(2))


def run_size(a, grains, outdir):
    """Runs wetpack for `grains`; returns {kind: [(bytes, seconds)]} from its run.log."""
    n, tile = LAYOUT[grains]
    args = [os.path.join(a.build, "wetpack"), "-packing_n", str(n), "-packing_aspect", "1,1,2.5",
            "-packing_tile", f"{tile},{tile},{tile}", "-packing_cache_dir", a.cache, "-quiet",
            "-overwrite", "-load_mode", "homogeneous", "-load_rate", "0.001", "-scan_s_min", "0.45",
            "-scan_s_max", "0.55", "-scan_cycles", "0", "-dt_initial", "2", "-dt_min", "2",
            "-dt_max", "2", "-output_plots", "0", "-output_snapshot_every", "5",
            "-output_stages", "0.5", "-output_dir", outdir]
    if a.ranks > 1:
        args = ["mpiexec", "-n", str(a.ranks), "--oversubscribe"] + args
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    out = subprocess.run(args, capture_output=True, text=True, env=env, timeout=3600)
    if out.returncode != 0:
        raise RuntimeError(f"wetpack ({grains} grains) failed: {out.stderr.strip()[-500:]}")
    files = {"state": [], "geometry": []}
    with open(os.path.join(outdir, "run.log")) as log:
        for line in log:
            m = LINE.match(line)
            if m:
                kind = "state" if m.group(1) == "snapshot" else "geometry"
                files[kind].append((int(m.group(3)), float(m.group(4)), float(m.group(5))))
    return files


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--build", required=True)
    p.add_argument("--work", default="/tmp/wetpack_snapshot_io")
    p.add_argument("--cache", default="")
    p.add_argument("--sizes", default="500,2500,4000,20000")
    p.add_argument("--ranks", type=int, default=1)
    p.add_argument("--dd-mb", type=int, default=256)
    p.add_argument("--out", default="")
    p.add_argument("--tiny", action="store_true")
    a = p.parse_args()
    if a.tiny:
        a.sizes, a.dd_mb = "300", 16
    sizes = [int(s) for s in a.sizes.split(",")]
    for s in sizes:
        if s not in LAYOUT:
            print(f"snapshot_io: --sizes: {s} is not one of {sorted(LAYOUT)}", file=sys.stderr)
            return 2
    os.makedirs(a.work, exist_ok=True)
    a.cache = a.cache or os.path.join(a.work, "packings")
    out_csv = a.out or (os.path.join(a.work, "snapshot_io.csv") if a.tiny else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "results", "snapshot_io.csv"))
    probe = os.path.join(a.work, "dd_probe.bin")
    # The median of three of each (the machine is shared: single runs scatter).
    dd = {k: statistics.median(dd_MBps(probe, a.dd_mb, extra) for _ in range(3))
          for k, extra in (("cache", []), ("fdatasync", ["conv=fdatasync"]),
                           ("direct", ["oflag=direct"]))}
    print(f"snapshot_io: dd {a.dd_mb} MiB into {a.work}: page cache {dd['cache']:.0f} MB/s, "
          f"fdatasync {dd['fdatasync']:.0f} MB/s, direct {dd['direct']:.0f} MB/s")
    rows = []
    for grains in sizes:
        outdir = os.path.join(a.work, f"run_{grains}")
        files = run_size(a, grains, outdir)
        load = os.getloadavg()[0]  # the machine may be shared: wall times depend on it
        for kind, got in files.items():
            if not got:
                continue
            rate = statistics.median(1e-6 * b / t if t > 0 else float("inf") for b, t, _ in got)
            row = {"grains": grains, "ranks": a.ranks, "kind": kind, "files": len(got),
                   "bytes_median": int(statistics.median(b for b, *_ in got)),
                   "bytes_per_grain_max": round(max(b for b, *_ in got) / grains, 1),
                   "write_s_median": statistics.median(t for _, t, _ in got),
                   "write_s_min": min(t for _, t, _ in got),
                   "MBps_median": round(rate, 1),
                   "MBps_best": round(max(1e-6 * b / t for b, t, _ in got if t > 0), 1),
                   "cpu_s_median": statistics.median(c for *_, c in got),
                   "MBps_per_cpu_s": round(statistics.median(
                       1e-6 * b / c if c > 0 else float("inf") for b, _, c in got), 1),
                   "loadavg": round(load, 2)}
            for k, v in dd.items():
                row[f"dd_{k}_MBps"] = round(v, 1)
                row[f"ratio_{k}"] = round(rate / v, 3) if v > 0 else float("nan")
            row["best_ratio_fdatasync"] = round(row["MBps_best"] / dd["fdatasync"], 3)
            rows.append(row)
            print(f"snapshot_io: {grains} grains, {len(got)} {kind} files: median "
                  f"{row['bytes_median']} B ({row['bytes_per_grain_max']} B/grain at most), "
                  f"{row['write_s_median']:.4f} s, {rate:.0f} MB/s = {row['ratio_fdatasync']:.2f} "
                  f"x dd fdatasync, {row['ratio_cache']:.2f} x dd page cache; best "
                  f"{row['MBps_best']:.0f} MB/s; load average {load:.1f}")
        if a.tiny:
            shutil.rmtree(outdir, ignore_errors=True)
    os.makedirs(os.path.dirname(out_csv), exist_ok=True)
    with open(out_csv, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    print(f"snapshot_io: {out_csv}")
    if a.tiny:
        with open(out_csv) as fh:
            r = csv.DictReader(fh)
            problems = [] if r.fieldnames == COLUMNS else [f"columns {r.fieldnames}"]
            got = list(r)
        kinds = {x["kind"] for x in got}
        if kinds != {"state", "geometry"}:
            problems.append(f"file kinds {sorted(kinds)}, expected state and geometry")
        for x in got:
            for c in ("MBps_median", "dd_cache_MBps", "dd_fdatasync_MBps", "dd_direct_MBps"):
                if not float(x[c]) > 0:
                    problems.append(f"{x['kind']}: {c} = {x[c]}")
            if x["kind"] == "state" and float(x["bytes_per_grain_max"]) > 500:
                problems.append(f"state snapshots of {x['grains']} grains: "
                                f"{x['bytes_per_grain_max']} bytes per grain, more than 500")
        for pr in problems:
            print(f"snapshot_io: FAIL: {pr}")
        return 1 if problems else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
