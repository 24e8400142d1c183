#!/usr/bin/env python3
"""No shell, and -overwrite removes only what wetpack wrote (issue: reliability, defects 1-2).

1. A two-run scene (so both the per-run plots and the scene plot are made) with an output
   directory whose name is a shell injection: the run succeeds, the PNGs exist inside that
   directory (the plotting script got the name as one argument), and nothing was executed
   (no PWNED file anywhere under the working directory).
2. A user's file put into that wetpack directory survives a rerun with -overwrite, while
   wetpack's own files are replaced (a file wetpack no longer writes would not linger).
Usage: check_no_shell.py WETPACK CACHE_DIR
"""
import os
import subprocess
import sys
import tempfile

wetpack, cache = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


with tempfile.TemporaryDirectory(prefix="wp_shell_") as tmp:
    name = "x';touch PWNED;'$(touch PWNED2)`touch PWNED3`"
    out = os.path.join(tmp, name)
    cmd = [wetpack, "-packing_n", "500", "-packing_aspect", "1,1,2.5", "-packing_cache_dir", cache, "-quiet",
           "-scene_windows", "0.48,0.52,0.49,0.51", "-scan_cycles", "0", "-output_dir", out]
    p = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, timeout=120)
    check(p.returncode == 0, "run with an injection-like -output_dir exits 0 (rc %d: %s)" % (p.returncode, p.stderr.strip()[-300:]))
    pwned = [os.path.join(d, f) for d, _, fs in os.walk(tmp) for f in fs if f.startswith("PWNED")]
    pwned += [f for f in os.listdir(os.getcwd()) if f.startswith("PWNED")]
    check(not pwned, "nothing was executed (no PWNED file): %s" % pwned)
    have_mpl = subprocess.run(["/usr/bin/python3", "-c", "import matplotlib"], capture_output=True).returncode == 0
    if have_mpl:
        check(os.path.isfile(os.path.join(out, "loops.png")), "scene plot written inside the directory")
        check(os.path.isfile(os.path.join(out, "w0.48-0.52_t5-60", "loop.png")), "run plot written inside the run directory")
    manifest = open(os.path.join(out, "wetpack-manifest.txt")).read().splitlines()
    check("scene.log" in manifest and "w0.48-0.52_t5-60/" in manifest, "the scene manifest lists scene.log and its runs")

    # 2. -overwrite keeps a user's files.
    user = os.path.join(out, "w0.48-0.52_t5-60", "my_notes.txt")
    with open(user, "w") as f:
        f.write("mine\n")
    stale = os.path.join(out, "w0.48-0.52_t5-60", "snapshots", "state_0001.h5")
    with open(stale, "wb") as f:  # a stand-in that only a rewrite replaces by HDF5 again
        f.write(b"stale")
    p = subprocess.run(cmd + ["-overwrite", "-output_plots", "0"], cwd=tmp, capture_output=True, text=True, timeout=120)
    check(p.returncode == 0, "rerun with -overwrite exits 0 (rc %d: %s)" % (p.returncode, p.stderr.strip()[-300:]))
    check(os.path.isfile(user), "a user's file in a wetpack run directory survives -overwrite")
    check(not os.path.exists(os.path.join(out, "loops.png")), "wetpack's old scene plot was removed (not written with -output_plots 0)")
    with open(stale, "rb") as f:
        check(f.read(8) == b"\x89HDF\r\n\x1a\n", "wetpack's snapshots were written anew")

print("%d passed, %d failed" % (0 if failures else 1, 1 if failures else 0))
sys.exit(1 if failures else 0)
