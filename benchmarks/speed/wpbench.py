"""Shared helpers of the speed-against-accuracy benchmarks (issue 10, items 1-4).

Every wetpack run is started from an argument vector (no shell). Each run is timed twice:
wall clock and the CPU time of the child (user + system, from wait4), because this machine
is shared and the wall time of a run grows with the load while its CPU time hardly does.
The loop error is the project's own (src/plot/loop_error.py), imported, never redefined.
"""
import csv
import json
import math
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, "src", "plot"))
import loop_error as _le  # noqa: E402  (the project's loop error)

RESULTS = os.path.join(REPO, "benchmarks", "results")
PYTHON = "/usr/bin/python3"
AUTHORS_PACKING = os.path.join(REPO, "..", "shared", "data", "column2500.csv")

# The common options of every benchmark run: quiet, no plots, cached packing.
QUIET = ["-quiet", "-output_plots", "0", "-overwrite"]

# Tiny mode: a few hundred grains, a short window (a ctest case each, < 20 s).
TINY_SAMPLE = ["-packing_n", "300", "-packing_aspect", "1,1,2.5"]


def load_average():
    try:
        return os.getloadavg()[0]
    except OSError:
        return math.nan


def authors_packing():
    """The authors' packing (../shared/data/column2500.csv) or None when it is absent."""
    p = os.path.normpath(AUTHORS_PACKING)
    return p if os.path.isfile(p) else None


def run_wetpack(build, args, out_dir, log_path=None, timeout=None):
    """Run build/wetpack with args and -output_dir out_dir. Returns a dict with status,
    wall and cpu seconds, load average before/after and the summary (None if missing)."""
    exe = os.path.join(build, "wetpack")
    argv = [exe] + list(args) + ["-output_dir", out_dir]
    os.makedirs(os.path.dirname(os.path.abspath(out_dir)), exist_ok=True)
    log_path = log_path or (os.path.abspath(out_dir).rstrip("/") + ".log")
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    la0 = load_average()
    t0 = time.perf_counter()
    with open(log_path, "w") as log:
        p = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=env)
        try:
            _, status, ru = os.wait4(p.pid, 0)
            p.returncode = os.waitstatus_to_exitcode(status)
        except KeyboardInterrupt:
            p.kill()
            raise
    wall = time.perf_counter() - t0
    summary = None
    sp = os.path.join(out_dir, "summary.json")
    if os.path.isfile(sp):
        try:
            with open(sp) as f:
                summary = json.load(f)
        except (OSError, ValueError):
            summary = None
    with open(log_path) as f:
        log_text = f.read()
    return {"status": p.returncode, "wall": wall, "cpu": ru.ru_utime + ru.ru_stime,
            "load0": la0, "load1": load_average(), "summary": summary, "log": log_text,
            "dir": out_dir, "argv": argv}


def transport_seconds(summary):
    """Stages Bridges + Residual + Jacobian + Solve of a run (wall seconds, PETSc log stages)."""
    if not summary:
        return math.nan
    st = summary.get("stage_wall_seconds") or {}
    return sum(st.get(k, 0.0) for k in ("Bridges", "Residual", "Jacobian", "Solve"))


def loop_error(run_dir, ref_dir, window=None, curve=False):
    """The project's loop error (src/plot/loop_error.py) of run_dir against ref_dir (the
    reference's rows, retention.csv). curve: the run's retention_curve.csv (its steps and the
    points inside them, README "The retention curve between steps") when it has one."""
    try:
        run = _le.read_curve(run_dir) if curve else _le.read_records(run_dir)
        ref = _le.read_records(ref_dir)
    except (OSError, KeyError, ValueError):
        return math.nan
    if window:
        return _le.loop_error(run, ref, window[0], window[1])
    return _le.loop_error(run, ref)


def finished(run_dir):
    """True when run_dir holds a run that ended normally (summary.json with stop_reason)."""
    sp = os.path.join(run_dir, "summary.json")
    if not os.path.isfile(sp):
        return False
    try:
        with open(sp) as f:
            return bool(json.load(f).get("stop_reason"))
    except (OSError, ValueError):
        return False


def write_csv(path, rows, columns):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: fmt(r.get(k, "")) for k in columns})
    print("wrote %s" % path)


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def fmt(v):
    if isinstance(v, float):
        return "%.6g" % v
    return v


def check_csv(path, columns, min_rows=1):
    """Tiny-mode check: the CSV exists, has these columns and min_rows rows."""
    rows = read_csv(path)
    missing = [c for c in columns if c not in (rows[0].keys() if rows else [])]
    if missing or len(rows) < min_rows:
        raise SystemExit("check failed: %s: missing columns %s or fewer than %d rows"
                         % (path, missing, min_rows))
    return rows


def self_error_check(run_dir):
    """Tiny-mode check: the loop error of a run against itself is exactly 0."""
    e = loop_error(run_dir, run_dir)
    if e != 0.0:
        raise SystemExit("check failed: loop error of %s against itself is %r, not 0" % (run_dir, e))
    print("self loop error of %s: 0" % run_dir)


def common_argparser(description):
    import argparse
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--build", default=os.path.join(REPO, "build"), help="build directory (default build/)")
    ap.add_argument("--work", default="/tmp/wetpack-bench", help="directory of the runs")
    ap.add_argument("--cache", default=None, help="packing cache directory (default WORK/packings)")
    ap.add_argument("--results", default=RESULTS, help="where CSV and PNG go (default benchmarks/results)")
    ap.add_argument("--tiny", action="store_true", help="a few hundred grains, short window (ctest)")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats per point (minimum taken)")
    ap.add_argument("--force", action="store_true", help="rerun runs whose directory holds a finished run")
    return ap


def cache_dir(args):
    d = args.cache or os.path.join(args.work, "packings")
    os.makedirs(d, exist_ok=True)
    return d


def plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as p
    return p


# ---------------------------------------------------------------------------------------------
# The cases of the issue. Each is a list of wetpack options (no output directory) and the
# scanning window of its loop error.
def case_options(case, tiny=False):
    """Options of a benchmark case:
    a    window 0.4-0.6, one loop, the authors' driving (inputs/capdem.opts) on
         ../shared/data/column2500.csv (a generated 2500-grain packing when it is absent);
    bnd  the default scene (inputs/fig3b.opts, its 0.1-0.9 run: 2500 grains, theta 5-60, two loops);
    hom  the same under homogeneous loading (-load_mode homogeneous, default rate).
    tiny: 300 grains, window 0.45-0.55, one loop (a ctest case)."""
    if case == "a":
        opts = ["-water_s_rc", "0.95", "-water_angle_driver", "pair", "-bridge_rupture", "authors",
                "-bridge_formation_gap", "0.2", "-load_mode", "boundary", "-load_delta_p", "0.01",
                "-scan_s_min", "0.4", "-scan_s_max", "0.6", "-scan_cycles", "1"]
        if tiny:
            opts += TINY_SAMPLE + ["-scan_s_min", "0.45", "-scan_s_max", "0.55"]
        elif authors_packing():
            opts += ["-packing_file", authors_packing()]
        return opts, ((0.45, 0.55) if tiny else (0.4, 0.6))
    if case in ("bnd", "hom"):
        opts = ["-options_file", os.path.join(REPO, "inputs", "fig3b.opts"), "-scene_run", "0"]
        if case == "hom":
            opts += ["-load_mode", "homogeneous"]
        if tiny:
            # fig3b.opts sets -scene_windows, which decides the window of a scene run
            opts += TINY_SAMPLE + ["-scene_windows", "0.45,0.55", "-scan_cycles", "1"]
        return opts, ((0.45, 0.55) if tiny else (0.1, 0.9))
    raise ValueError("unknown case %r" % case)


CASE_TITLES = {"a": "window 0.4-0.6, one loop, authors' driving (capdem) on column2500.csv",
               "bnd": "default scene (fig3b 0.1-0.9, two loops, boundary driving)",
               "hom": "default scene under homogeneous loading"}


def reference_dir(work, case, tiny=False):
    return os.path.join(work, "tiny" if tiny else "full", case, "reference")
