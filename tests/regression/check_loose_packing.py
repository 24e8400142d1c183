"""Loose packing protocol (-packing_protocol loose, dem/compaction.hpp) on the 500-grain
regression sample, against the dense (default) packing of the same seed:
  - the loose porosity is above the dense one by at least 0.03 and the coordination (pairs
    with a positive overlap, per grain) below it by at least 0.5;
  - the loose packing keeps the drawn radii: the same radii as the dense packing (the box is
    scaled instead), to 1e-12;
  - no overlap above 1 % of a diameter;
  - the same packing at one and two ranks (every exported line, to the last digit).
Usage: check_loose_packing.py WETPACK CACHE_DIR WORK_DIR [MPIEXEC ...]
"""
import math
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks"))
from structure_factor import read_packing  # noqa: E402

wetpack, cache, work = sys.argv[1:4]
mpiexec = sys.argv[4:]
SMALL = ["-packing_n", "500", "-packing_aspect", "1,1,2.5", "-packing_cache_dir", cache, "-quiet", "-overwrite",
         "-run", "dry"]
os.makedirs(work, exist_ok=True)
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def run(name, extra, ranks=1):
    csv = os.path.join(work, name + ".csv")
    if os.path.exists(csv):
        os.remove(csv)
    cmd = [wetpack] + SMALL + ["-output_dir", os.path.join(work, name), "-packing_export", csv] + extra
    if ranks > 1:
        cmd = mpiexec + ["-n", str(ranks)] + cmd
    subprocess.run(cmd, check=True)
    box, xyz = read_packing(csv)
    r = np.loadtxt(csv, delimiter=",", skiprows=2, usecols=(3,), ndmin=1)
    return csv, box, xyz, r


def contacts(box, xyz, r):
    """(coordination, largest overlap) from the exported centres and radii."""
    n_pairs, worst = 0, 0.0
    for i in range(len(xyz)):
        d = xyz[i + 1:] - xyz[i]
        d -= box * np.round(d / box)
        gap = np.sqrt((d * d).sum(axis=1)) - (r[i] + r[i + 1:])
        n_pairs += int((gap < 0).sum())
        if len(gap):
            worst = max(worst, -gap.min())
    return 2.0 * n_pairs / len(r), worst


def porosity(box, r):
    return 1.0 - (4.0 / 3.0 * math.pi * np.sum(r ** 3)) / np.prod(box)


_, box_d, xyz_d, r_d = run("dense", [])
csv_l, box_l, xyz_l, r_l = run("loose", ["-packing_protocol", "loose"])
phi_d, phi_l = porosity(box_d, r_d), porosity(box_l, r_l)
z_d, ov_d = contacts(box_d, xyz_d, r_d)
z_l, ov_l = contacts(box_l, xyz_l, r_l)
print(f"dense: porosity {phi_d:.4f}, coordination {z_d:.2f}; loose: porosity {phi_l:.4f}, "
      f"coordination {z_l:.2f}, largest overlap {ov_l:.2e}")
check(phi_l > phi_d + 0.03, f"loose porosity {phi_l:.4f} above dense {phi_d:.4f} + 0.03")
check(z_l < z_d - 0.5, f"loose coordination {z_l:.2f} below dense {z_d:.2f} - 0.5")
check(z_l > 3.0, f"loose packing holds contacts (coordination {z_l:.2f} > 3)")
check(ov_l < 0.01 * 2 * r_l.min(), f"largest loose overlap {ov_l:.2e} below 1 % of a diameter")
# Grains in the export are in id order on any rank count; the radii are the drawn ones.
check(len(r_l) == len(r_d) and np.allclose(np.sort(r_l), np.sort(r_d), rtol=1e-12, atol=0),
      "loose packing keeps the drawn radii")
if mpiexec:
    csv_2, *_ = run("loose_np2", ["-packing_protocol", "loose", "-packing_cache", "0"], ranks=2)
    # Each rank writes its own grains: the same lines, in another order.
    with open(csv_l) as a, open(csv_2) as b:
        same = sorted(a.read().splitlines()) == sorted(b.read().splitlines())
    check(same, "loose packing identical (every line) at 1 and 2 ranks")
print(f"{1 if not failures else 0} passed, {1 if failures else 0} failed")
sys.exit(1 if failures else 0)
