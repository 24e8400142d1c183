#!/usr/bin/python3
"""ParaView check (issue 14, label slow): every frame of RUN/snapshots/series.xmf loads in each
of ParaView's three XDMF readers (Xdmf3ReaderS, the default for .xmf, Xdmf3ReaderT and the
legacy XDMFReader) with one cell per grain and the point arrays radius and S.

Usage: check_paraview.py RUN_DIR N_GRAINS
Runs pvpython (no display needed: nothing is rendered); exit status 77 (ctest: skipped) when
pvpython is not installed, 1 with one line per failure.
"""
import os
import shutil
import subprocess
import sys



def main():
    run, n = sys.argv[1], sys.argv[2]
    pvpython = shutil.which("pvpython")
    if not pvpython:
        print("check_paraview: pvpython not found (apt-get install paraview python3-paraview); skipped")
        return 77
    series = os.path.join(run, "snapshots", "series.xmf")
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "pv_frames.py")
    out = subprocess.run([pvpython, "--no-mpi", script, series, n], capture_output=True, text=True,
                         timeout=120)
    lines = [ln for ln in out.stdout.splitlines() if ln.strip()]
    print("\n".join(lines))
    if out.returncode != 0:
        print(out.stderr[-2000:], file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
