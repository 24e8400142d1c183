#!/usr/bin/env python3
"""Stopped runs and exact restart (issue: reliability and security, items 10 and 12).

Usage: restart_check.py MODE WETPACK CACHE FULL_DIR [WORK_DIR MPIEXEC]
  reference  the uninterrupted run (snapshots every 10 steps) into FULL_DIR
  kill9      a second run is killed with SIGKILL once its step-40 snapshot (mid-drainage)
             exists; the run restarted from that snapshot ends with the same last row of
             retention.csv, bit for bit, and repeats every row from the snapshot on (and every
             row of retention_curve.csv)
  sigterm    SIGTERM stops a run: exit status 3, one "stopped by SIGTERM" line naming the
             final snapshot and how to continue, run.log says so; continuing from it ends
             bit for bit where the uninterrupted run ends (with wall-time snapshots every
             0.05 s on the way, which change nothing). SIGUSR1 sent to one rank of a
             2-rank run stops both at the same step the same way (one reduction; status 3)
  ranks      the step-40 snapshot of the 1-rank run continued at 2 ranks ends within 1e-9
             (relative) of the uninterrupted run (solver tolerance; measured 1e-13)
  nan        WETPACK_TEST_FAULT (test-only) puts a NaN into the residual, Jacobian, bridge
             forces or solved state of grain 0's cell at step 5: once, the step is cut, a
             warning names the cell (and bridges) and the run goes on (no NaN in the output);
             persistently, exit status 1, the message names the cell and the diagnostic
             snapshot, which restarts.
Processes are started with argument lists, never through a shell.
"""
import csv
import os
import re
import shutil
import signal
import subprocess
import sys
import time

MODE, WP, CACHE, FULL = sys.argv[1:5]
WORK = sys.argv[5] if len(sys.argv) > 5 else None
MPIEXEC = sys.argv[6] if len(sys.argv) > 6 else "mpiexec"
ARGS = ["-packing_n", "500", "-packing_aspect", "1,1,2.5", "-packing_cache_dir", CACHE, "-quiet",
        "-output_plots", "0", "-scan_s_min", "0.45", "-scan_s_max", "0.55", "-scan_cycles", "1",
        "-output_snapshot_every", "10"]
MID = "state_0004.h5"  # step 40, in the middle of the drainage branch
TRACEBACK = re.compile(r"PETSC ERROR|HDF5-DIAG|Traceback|MPI_ABORT|Segmentation fault|terminate called")
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)
    return ok


def run(args, env=None, ranks=0):
    cmd = ([MPIEXEC, "--oversubscribe", "-n", str(ranks)] if ranks else []) + [WP] + ARGS + args
    e = dict(os.environ, **(env or {}))
    p = subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True, text=True, env=e, timeout=60)
    return p.returncode, p.stdout + p.stderr


def rows(d, name="retention.csv"):
    with open(os.path.join(d, name)) as f:
        return f.read().splitlines()[1:]


def fresh(name):
    d = os.path.join(WORK, name)
    shutil.rmtree(d, ignore_errors=True)
    return d


def last_rank_pid(parent):
    """The wetpack process with the highest pid among the children of `parent` (an MPI rank)."""
    pids = []
    for d in os.listdir("/proc"):
        try:
            with open("/proc/%s/stat" % d) as f:
                fields = f.read().rsplit(")", 1)[1].split()
            with open("/proc/%s/cmdline" % d, "rb") as f:
                exe = f.read().split(b"\0")[0]
        except (OSError, IndexError):
            continue
        if int(fields[1]) == parent and os.path.basename(exe) == b"wetpack":
            pids.append(int(d))
    return max(pids) if pids else None


def start_and_signal(out, sig, ready, ranks=0):
    """Starts a run into `out`, sends `sig` once ready(out) holds, returns (rc, output).
    With ranks, the signal goes to one rank only (the others learn of it at the step boundary)."""
    cmd = ([MPIEXEC, "--oversubscribe", "-n", str(ranks)] if ranks else []) + [WP] + ARGS + ["-output_dir", out]
    p = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    t0 = time.time()
    while p.poll() is None and not ready(out) and time.time() - t0 < 50:
        time.sleep(0.005)
    check(p.poll() is None, "the run ended before it could be signalled")
    if p.poll() is None:
        target = last_rank_pid(p.pid) if ranks else p.pid
        check(target is not None, "no rank process found under mpiexec")
        if target:
            os.kill(target, sig)
    output, _ = p.communicate(timeout=60)
    return p.returncode, output


def n_rows(out):
    try:
        with open(os.path.join(out, "retention.csv")) as f:
            return sum(1 for _ in f) - 1
    except OSError:
        return 0


def same_tail(restarted, what):
    """Every row of the restarted run equals the uninterrupted run's row at the same place."""
    a, b = rows(FULL), rows(restarted)
    check(len(b) >= 2 and a[-len(b):] == b, what + ": rows differ from the uninterrupted run's")
    check(b[-1] == a[-1], what + ": last row %r, uninterrupted %r" % (b[-1], a[-1]))
    # and so does the curve inside the steps (retention_curve.csv, on by default)
    a, b = rows(FULL, "retention_curve.csv"), rows(restarted, "retention_curve.csv")
    check(len(b) >= 2 and a[-len(b):] == b, what + ": retention_curve.csv differs from the uninterrupted run's")


def mode_reference():
    shutil.rmtree(FULL, ignore_errors=True)
    rc, out = run(["-output_dir", FULL])
    check(rc == 0, "reference run: exit status %d\n%s" % (rc, out))
    check(os.path.exists(os.path.join(FULL, "snapshots", MID)), "reference run: no " + MID)


def mode_kill9():
    b = fresh("killed")
    rc, _ = start_and_signal(b, signal.SIGKILL, lambda d: os.path.exists(os.path.join(d, "snapshots", MID)))
    check(rc == -signal.SIGKILL, "the run was not killed by SIGKILL (status %s)" % rc)
    c = fresh("continued")
    rc, out = run(["-output_dir", c, "-initial_state", os.path.join(b, "snapshots", MID)])
    check(rc == 0, "restart: exit status %d\n%s" % (rc, out))
    if rc == 0:
        same_tail(c, "kill -9 restart")


def check_stop(rc, out, out_dir, signame):
    check(rc == 3, "%s: exit status %s, expected 3\n%s" % (signame, rc, out))
    lines = [l for l in out.splitlines() if "stopped by" in l]
    check(len(lines) == 1, "%s: %d 'stopped by' lines" % (signame, len(lines)))
    check(not TRACEBACK.search(out), signame + ": traceback in the output")
    m = re.match(r"wetpack: stopped by %s at t = \S+ \(step \d+\); state saved in (\S+); continue with the same "
                 r"options and -initial_state (\S+) -output_dir " % signame, lines[0] if lines else "")
    if not check(m is not None and m.group(1) == m.group(2), "%s: message %r" % (signame, lines)):
        return None
    check(os.path.exists(m.group(1)), signame + ": final snapshot missing")
    log = open(os.path.join(out_dir, "run.log")).read()
    check("# stopped by " + signame in log, signame + ": run.log does not say the run was stopped")
    return m.group(1)


def mode_sigterm():
    d = fresh("stopped")
    rc, out = start_and_signal(d, signal.SIGTERM, lambda o: n_rows(o) >= 15)
    snap = check_stop(rc, out, d, "SIGTERM")
    if snap:
        # Continued with periodic wall-time snapshots too: they must not change the numbers.
        c = fresh("continued")
        rc, out = run(["-output_dir", c, "-initial_state", snap, "-output_snapshot_seconds", "0.05"])
        check(rc == 0, "continuing: exit status %d\n%s" % (rc, out))
        if rc == 0:
            same_tail(c, "SIGTERM restart")
            n_snap = len([f for f in os.listdir(os.path.join(c, "snapshots")) if f.endswith(".h5")])
            check(n_snap > len([f for f in os.listdir(os.path.join(FULL, "snapshots")) if f.endswith(".h5")]) // 2,
                  "-output_snapshot_seconds wrote only %d snapshots" % n_snap)
    u = fresh("usr1")
    rc, out = start_and_signal(u, signal.SIGUSR1, lambda o: n_rows(o) >= 15, ranks=2)
    check_stop(rc, out, u, "SIGUSR1")


def mode_ranks():
    c = fresh("two_ranks")
    rc, out = run(["-output_dir", c, "-initial_state", os.path.join(FULL, "snapshots", MID)], ranks=2)
    check(rc == 0, "2-rank restart: exit status %d\n%s" % (rc, out))
    if rc != 0:
        return
    a, b = rows(FULL)[-1].split(","), rows(c)[-1].split(",")
    for k in (0, 3, 4, 5, 7, 8):  # time, Sr, psi, psi_bar, water, inflow
        x, y = float(a[k]), float(b[k])
        check(abs(x - y) <= 1e-9 * max(1.0, abs(x)), "2-rank restart: column %d %r vs %r" % (k, b[k], a[k]))


def mode_nan():
    # The step control the faults at step 5 were placed for (the default 0.05/200 reaches
    # t = 0.3 in 4 steps).
    short = ["-scan_max_time", "0.3", "-dt_target_dS", "0.02", "-dt_max", "50"]
    for kind, names in (("nan_residual", r"residual in cells \(grain ids\) 0\b"),
                        ("nan_jacobian", r"Jacobian in cells \(grain ids\) 0\b"),
                        ("nan_bridge", r"residual in cells \(grain ids\) 0\b.*; bridges \(grain-id pairs\) 0-\d+"),
                        ("nan_state", r"state in cells \(grain ids\) 0\b")):
        d = fresh(kind)
        rc, out = run(["-output_dir", d] + short, env={"WETPACK_TEST_FAULT": kind + ":5"})
        check(rc == 0, "%s once: exit status %d\n%s" % (kind, rc, out))
        check(re.search(r"wetpack: warning: non-finite " + names + r".*the step was cut", out),
              "%s once: no warning naming the cell: %s" % (kind, out))
        values = [float(v) for r in rows(d) for v in r.split(",")[3:]] + [float(r.split(",")[0]) for r in rows(d)]
        check(all(v == v and abs(v) != float("inf") for v in values), kind + ": NaN reached retention.csv")
        check("(1 failed solves)" in open(os.path.join(d, "run.log")).read(), kind + ": not one failed solve")
    d = fresh("persistent")
    rc, out = run(["-output_dir", d, "-dt_max_retries", "3"] + short,
                  env={"WETPACK_TEST_FAULT": "nan_residual:5:all"})
    check(rc == 1, "persistent NaN: exit status %d, expected 1" % rc)
    m = re.search(r"wetpack: error: the water solve failed 4 times .*non-finite residual in cells \(grain ids\) 0\b"
                  r".*; state written to (\S+)$", out, re.M)
    check(m is not None, "persistent NaN: message %r" % out)
    check(not TRACEBACK.search(out), "persistent NaN: traceback")
    if m and check(os.path.exists(m.group(1)), "persistent NaN: no diagnostic snapshot"):
        rc, out = run(["-output_dir", fresh("after_nan"), "-initial_state", m.group(1), "-scan_max_time", "0.4"])
        check(rc == 0, "the diagnostic snapshot does not restart: %d\n%s" % (rc, out))


if WORK:
    os.makedirs(WORK, exist_ok=True)
{"reference": mode_reference, "kill9": mode_kill9, "sigterm": mode_sigterm, "ranks": mode_ranks,
 "nan": mode_nan}[MODE]()
print("%s: %s" % (MODE, "%d failed" % len(failures) if failures else "passed"))
sys.exit(1 if failures else 0)
