"""Tiled packings (-packing_tile, dem/tiling.hpp) on the 500-grain regression packing.

exact:   tiled 2,1,2 on one and two ranks: exactly nx*ny*nz times the
         grains, the same nominal porosity (to 1e-12), no overlap larger than the untiled
         one's, the structure factor at the tile wavevectors nx*ny*nz times the tile's own
         (the copies are exact), and the same grains at one and two ranks.
relaxed: tiled 2,1,1 with -packing_tile_relax 0.9: the same count and porosity, and S(k) at
         the tile wavevectors back near the untiled level (mean over 62 wavevectors below 1.5
         times the untiled one; exact copies give 2 times).
Usage: check_tiling.py exact|relaxed WETPACK CACHE_DIR WORK_DIR [MPIEXEC ...]
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks"))
from packing_checks import PackingRuns, contacts, porosity  # noqa: E402
from structure_factor import structure_factor, tile_wavevectors  # noqa: E402

mode = sys.argv[1]
runs = PackingRuns(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5:])
check, mpiexec, failures, work = runs.check, runs.mpiexec, runs.failures, runs.work


def run(name, extra, ranks=1):
    return runs.run(name, extra, ranks)[1:]


def max_overlap(box, xyz, r):
    return contacts(box, xyz, r)[1]


def mean_s(xyz, tile):
    return structure_factor(xyz, tile_wavevectors(tile)).mean()


box0, xyz0, r0 = run("base", [])
s0, ov0, phi0 = mean_s(xyz0, box0), max_overlap(box0, xyz0, r0), porosity(box0, r0)
print(f"untiled: {len(r0)} grains, porosity {phi0:.15f}, max overlap {ov0:.6g}, mean S(k) {s0:.5g}")

if mode == "exact":
    for tiles, ranks in (((2, 1, 2), 1), ((2, 1, 2), 2)):
        n_t = tiles[0] * tiles[1] * tiles[2]
        name = "tiled_%d%d%d_np%d" % (tiles + (ranks,))
        box, xyz, r = run(name, ["-packing_tile", ",".join(map(str, tiles))], ranks)
        check(len(r) == n_t * len(r0), f"{name}: {len(r)} grains = {n_t} x {len(r0)}")
        check(np.allclose(box, box0 * np.array(tiles), rtol=1e-14, atol=0), f"{name}: box {box} = tiles x {box0}")
        phi = porosity(box, r)
        check(abs(phi - phi0) <= 1e-12, f"{name}: porosity {phi:.15f} = untiled {phi0:.15f}")
        ov = max_overlap(box, xyz, r)
        check(ov <= ov0 * (1 + 1e-9), f"{name}: max overlap {ov:.6g} <= untiled {ov0:.6g}")
        s = mean_s(xyz, box0)
        check(abs(s / s0 - n_t) < 1e-6 * n_t, f"{name}: S(k_tile) {s:.5g} = {n_t} x untiled {s0:.5g}")
        if ranks == 2:
            one = np.loadtxt(os.path.join(work, "tiled_212_np1.csv"), delimiter=",", skiprows=2)
            two = np.loadtxt(os.path.join(work, name + ".csv"), delimiter=",", skiprows=2)
            key = lambda a: a[np.lexsort(a.T[::-1])]
            check(np.array_equal(key(one), key(two)), f"{name}: the same grains as on one rank")
else:
    box, xyz, r = run("relaxed_211", ["-packing_tile", "2,1,1", "-packing_tile_relax", "0.9"])
    check(len(r) == 2 * len(r0), f"relaxed: {len(r)} grains = 2 x {len(r0)}")
    phi = porosity(box, r)
    check(abs(phi - phi0) <= 1e-12, f"relaxed: porosity {phi:.15f} = untiled {phi0:.15f}")
    s = mean_s(xyz, box0)
    check(s < 1.5 * s0, f"relaxed: S(k_tile) {s:.5g} < 1.5 x untiled {s0:.5g} (exact copies: 2 x)")
    print(f"relaxed: max overlap {max_overlap(box, xyz, r):.6g} (untiled {ov0:.6g})")

print(f"{0 if failures else 1} passed, {len(failures)} failed")
sys.exit(1 if failures else 0)
