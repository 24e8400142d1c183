"""Shared by the packing regression checks (check_tiling.py, check_loose_packing.py): the
500-grain dry runs that export a packing, the pass/fail bookkeeping, porosity and contacts.
The processes are started with an argument vector (no shell)."""
import math
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks"))
from structure_factor import read_packing  # noqa: E402


class PackingRuns:
    """`wetpack -run dry` on the small regression sample (cache CACHE), outputs under WORK."""

    def __init__(self, wetpack, cache, work, mpiexec):
        self.wetpack, self.work, self.mpiexec = wetpack, work, list(mpiexec)
        self.small = ["-packing_n", "500", "-packing_aspect", "1,1,2.5", "-packing_cache_dir", cache,
                      "-quiet", "-overwrite", "-run", "dry"]
        self.failures = []
        os.makedirs(work, exist_ok=True)

    def check(self, ok, what):
        print(("ok   " if ok else "FAIL ") + what)
        if not ok:
            self.failures.append(what)

    def run(self, name, extra, ranks=1):
        """Exports the packing of one run: (csv path, box, centres, radii)."""
        csv = os.path.join(self.work, name + ".csv")
        if os.path.exists(csv):
            os.remove(csv)
        cmd = [self.wetpack] + self.small + ["-output_dir", os.path.join(self.work, name),
                                             "-packing_export", csv] + extra
        if ranks > 1:
            cmd = self.mpiexec + ["-n", str(ranks)] + cmd
        subprocess.run(cmd, check=True)
        box, xyz = read_packing(csv)
        r = np.loadtxt(csv, delimiter=",", skiprows=2, usecols=(3,), ndmin=1)
        return csv, box, xyz, r


def porosity(box, r):
    return 1.0 - (4.0 / 3.0 * math.pi * np.sum(r ** 3)) / np.prod(box)


def contacts(box, xyz, r):
    """(coordination, largest overlap) of a periodic packing from its centres and radii."""
    n_pairs, worst = 0, 0.0
    for i in range(len(xyz)):
        d = xyz[i + 1:] - xyz[i]
        d -= box * np.round(d / box)
        gap = np.sqrt((d * d).sum(axis=1)) - (r[i] + r[i + 1:])
        n_pairs += int((gap < 0).sum())
        if len(gap):
            worst = max(worst, -gap.min())
    return 2.0 * n_pairs / len(r), worst
