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
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from packing_checks import PackingRuns, contacts, porosity  # noqa: E402

runs = PackingRuns(sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:])
run, check, mpiexec = runs.run, runs.check, runs.mpiexec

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
print(f"{1 if not runs.failures else 0} passed, {1 if runs.failures else 0} failed")
sys.exit(1 if runs.failures else 0)
