#!/usr/bin/env python3
"""Disk and run errors that need a real run (issue 8, items 9 and 13).

Usage: io_errors.py CHECK WETPACK CACHE_DIR [MPIEXEC]
  enospc     the test-only hook WETPACK_TEST_ENOSPC_AFTER fills the "disk" during the second
             snapshot: exit status 1, one error line saying "No space left on device", no HDF5
             error stack, no temporary file left, and the first snapshot intact: a run restarts
             from it.
  export_np2 under mpiexec -n 2, rank 1 exports the packing to /dev/full and rank 0 to a
             regular file: both ranks stop with the same one-line error (no deadlock: the
             subprocess timeout fails the test), and rank 0's file is not left behind.
  reservoir  reservoir loading whose drainage suction settles the sample inside the window:
             the stall message names the equilibrium and the option to change.
Processes are started with argument vectors, never through a shell. Exits non-zero on failure.
"""
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile

TRACEBACK = re.compile(r"PETSC ERROR|HDF5-DIAG|Traceback \(most recent|Segmentation fault|"
                       r"terminate called|std::bad_alloc|core dumped", re.M)
ERROR_LINE = re.compile(r"^wetpack: (error|failure): (.*)$", re.M)


def small(cache, out):
    return ["-packing_n", "500", "-packing_aspect", "1,1,2.5", "-packing_cache_dir", cache, "-quiet",
            "-output_plots", "0", "-output_dir", out, "-output_stages", "0.5"]


def run(cmd, env=None, timeout=20):
    full_env = dict(os.environ)
    full_env.update(env or {})
    p = subprocess.run(cmd, env=full_env, stdin=subprocess.DEVNULL, capture_output=True, text=True,
                       timeout=timeout)
    return p.returncode, p.stdout + p.stderr


def one_error(output, pattern):
    """Error if the output has a traceback or not exactly one distinct error line matching."""
    if TRACEBACK.search(output):
        return "output shows a traceback"
    messages = {m.group(2) for m in ERROR_LINE.finditer(output)}
    if len(messages) != 1:
        return "%d distinct error lines (expected one)" % len(messages)
    if not re.search(pattern, messages.pop()):
        return "the error line does not match %r" % pattern
    return None


def check_enospc(wetpack, cache, tmp, _mpiexec):
    out = os.path.join(tmp, "out")
    args = small(cache, out) + ["-scan_s_min", "0.4", "-scan_s_max", "0.6", "-scan_cycles", "1"]
    # The geometry file, the stage frame of the initial state (S_r 0.5 = the stage) and the
    # first snapshot take about 45 dataset writes (with /grains/vertex and /restart); the 56th
    # is in the second snapshot (checked: 40 fails in the first, 50-60 in the second).
    rc, output = run([wetpack] + args, env={"WETPACK_TEST_ENOSPC_AFTER": "55"})
    errors = []
    if rc != 1:
        errors.append("exit status %d, expected 1" % rc)
    msg = one_error(output, r"state_000\d\.h5: .*No space left on device")
    if msg:
        errors.append(msg)
    snaps = os.path.join(out, "snapshots")
    if glob.glob(os.path.join(snaps, "*.tmp")):
        errors.append("temporary files left: " + " ".join(glob.glob(os.path.join(snaps, "*.tmp"))))
    first = os.path.join(snaps, "state_0000.h5")
    if not os.path.isfile(first):
        errors.append("the first snapshot is gone")
    else:
        rc2, output2 = run([wetpack] + small(cache, os.path.join(tmp, "restart")) +
                           ["-scan_s_min", "0.4", "-scan_s_max", "0.6", "-scan_cycles", "1",
                            "-initial_state", first, "-scan_max_time", "0"])
        if rc2 != 0:
            errors.append("restart from the first snapshot failed (%d): %s" % (rc2, output2[-300:]))
    return errors, output


def check_export_np2(wetpack, cache, tmp, mpiexec):
    out = os.path.join(tmp, "out")
    ok_csv = os.path.join(tmp, "rank0.csv")
    base = [wetpack] + small(cache, out) + ["-run", "dry"]
    cmd = [mpiexec, "--oversubscribe", "-n", "1"] + base + ["-packing_export", ok_csv] + \
          [":", "-n", "1"] + base + ["-packing_export", "/dev/full"]
    rc, output = run(cmd, timeout=20)
    errors = []
    if rc == 0:
        errors.append("exit status 0, expected a failure")
    msg = one_error(output, r"/dev/full: cannot write: No space left on device")
    if msg:
        errors.append(msg)
    left = glob.glob(ok_csv + "*")
    if left:
        errors.append("rank 0's export left behind: " + " ".join(left))
    return errors, output


def check_reservoir(wetpack, cache, tmp, _mpiexec):
    args = small(cache, os.path.join(tmp, "out")) + [
        "-scan_s_min", "0.45", "-scan_s_max", "0.55", "-scan_cycles", "1", "-load_mode", "reservoir",
        "-load_psi_dry", "0.09"]
    rc, output = run([wetpack] + args)
    errors = []
    if rc != 1:
        errors.append("exit status %d, expected 1" % rc)
    msg = one_error(output, r"reservoir loading: the sample came to equilibrium with the reservoir at "
                            r"S_r = 0\.4\d+ .*-load_psi_dry 0\.09\) before the turning point S_r = 0\.45; "
                            r"raise -load_psi_dry")
    if msg:
        errors.append(msg)
    return errors, output


def main():
    check, wetpack, cache = sys.argv[1], os.path.abspath(sys.argv[2]), os.path.abspath(sys.argv[3])
    mpiexec = sys.argv[4] if len(sys.argv) > 4 else "mpiexec"
    checks = {"enospc": check_enospc, "export_np2": check_export_np2, "reservoir": check_reservoir}
    tmp = tempfile.mkdtemp(prefix="wp_io_")
    try:
        try:
            errors, output = checks[check](wetpack, cache, tmp, mpiexec)
        except subprocess.TimeoutExpired as e:
            errors, output = ["timed out (deadlock?): " + " ".join(e.cmd)], ""
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if errors:
        print("FAIL %s: %s" % (check, "; ".join(errors)))
        for line in output.splitlines()[-15:]:
            print("  | " + line)
        sys.exit(1)
    print("ok   " + check)


if __name__ == "__main__":
    main()
