#!/usr/bin/env python3
"""Time of the final state snapshot a stopped run writes (for the batch system's grace period).

Makes the default 2500-grain packing (cached in OUT/packings), tiles it 2x2x2 into a
20 000-grain periodic packing, starts a run on each, sends SIGTERM after the third step and
reads the write time of the final snapshot from run.log ("final snapshot (X s)"). Prints a
table: grains, ranks, snapshot seconds, snapshot MB, seconds and GB per million grains.
  benchmarks/stop_snapshot.py BUILD_DIR OUT_DIR [RANKS]
With RANKS > 1 the runs go through mpiexec and SIGUSR1 (which mpiexec forwards at once).
Processes are started with argument lists, never through a shell.
"""
import os
import re
import shutil
import signal
import subprocess
import sys
import time

build, out = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
ranks = int(sys.argv[3]) if len(sys.argv) > 3 else 1
wp = os.path.join(build, "wetpack")
os.makedirs(out, exist_ok=True)
env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")


def tile(src, dst, k=2):
    lines = open(src).read().splitlines()
    box = [float(v) for v in lines[0].split()[2:5]]
    rows = [l for l in lines[2:] if l.strip()]
    with open(dst, "w") as f:
        f.write("# box %.17g %.17g %.17g periodic xyz; %dx%dx%d tiling\nx,y,z,radius\n"
                % (k * box[0], k * box[1], k * box[2], k, k, k))
        for i in range(k):
            for j in range(k):
                for m in range(k):
                    for r in rows:
                        x, y, z, rad = (float(v) for v in r.split(","))
                        f.write("%.17g,%.17g,%.17g,%.17g\n" % (x + i * box[0], y + j * box[1], z + m * box[2], rad))


def stopped_run(packing, n):
    d = os.path.join(out, "run%d" % n)
    shutil.rmtree(d, ignore_errors=True)
    cmd = ([ "mpiexec", "--oversubscribe", "-n", str(ranks)] if ranks > 1 else []) + \
          [wp, "-packing_file", packing, "-quiet", "-output_plots", "0", "-output_dir", d]
    p = subprocess.Popen(cmd, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    csv = os.path.join(d, "retention.csv")
    while p.poll() is None and not (os.path.exists(csv) and sum(1 for _ in open(csv)) > 3):
        time.sleep(0.02)
    p.send_signal(signal.SIGUSR1 if ranks > 1 else signal.SIGTERM)
    p.wait()
    log = open(os.path.join(d, "run.log")).read()
    m = re.search(r"final snapshot \(([0-9.]+) s\) (\S+)", log)
    if p.returncode != 3 or not m:
        sys.exit("run on %d grains: exit status %d, no final snapshot in run.log" % (n, p.returncode))
    return float(m.group(1)), os.path.getsize(m.group(2)) / 1e6


p2500 = os.path.join(out, "packing2500.csv")
if not os.path.exists(p2500):
    subprocess.run([wp, "-run", "dry", "-packing_n", "2500", "-packing_cache_dir", os.path.join(out, "packings"),
                    "-packing_export", p2500, "-output_dir", os.path.join(out, "dry"), "-overwrite", "-quiet"],
                   env=env, check=True, stdout=subprocess.DEVNULL)
p20000 = os.path.join(out, "packing20000.csv")
tile(p2500, p20000)
print("| grains | ranks | final snapshot s | MB | s per 10^6 grains | GB per 10^6 grains |")
print("|---|---|---|---|---|---|")
for packing, n in ((p2500, 2500), (p20000, 20000)):
    s, mb = stopped_run(packing, n)
    print("| %d | %d | %.3f | %.1f | %.1f | %.2f |" % (n, ranks, s, mb, s / n * 1e6, mb / n * 1e3))
