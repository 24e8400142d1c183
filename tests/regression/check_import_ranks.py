"""Packing files read in parallel (issue 11: each rank parses the lines that start in its 1/P of
the rows' bytes, geometry/packing.hpp read_rows_parallel) on the 500-grain regression sample:
  - the sample exported as wetpack CSV and as x y z r, each imported again at 1, 2 and 3 ranks
    (-run dry, no packing cache) and exported as CSV: at one rank count the same file byte for
    byte whatever format it was read from, and at one rank the sample's own export; at every
    rank count the same lines (each rank writes its own grains, so the order is the ranks');
  - the x y z r copy with blank and comment lines spread among its rows reads to the same
    grains (the lines are skipped wherever a rank's share begins);
  - the same for the sample as a LAMMPS dump, and for a dump of two snapshots whose first one
    lists other positions and its atoms in reverse order (the last snapshot is the packing).
Usage: check_import_ranks.py WETPACK CACHE_DIR WORK_DIR MPIEXEC ...
"""
import hashlib
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from packing_checks import PackingRuns  # noqa: E402

runs = PackingRuns(sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:])
check = runs.check
work = runs.work


def digest(path):
    with open(path, "rb") as f:
        return hashlib.md5(f.read()).hexdigest()


def lines(path):
    with open(path) as f:
        return sorted(f.read().splitlines())


csv0, box, *_ = runs.run("source", [])
xyzr = os.path.join(work, "source.xyzr")
if os.path.exists(xyzr):
    os.remove(xyzr)
# The same grains as x y z r (the last -packing_export given wins).
subprocess.run([runs.wetpack] + runs.small + ["-output_dir", os.path.join(work, "source_xyzr"),
                                              "-packing_export", xyzr], check=True)
box_opt = ["-packing_box", ",".join(repr(float(v)) for v in box)]
dump = os.path.join(work, "source.dump")
if os.path.exists(dump):
    os.remove(dump)
subprocess.run([runs.wetpack] + runs.small + ["-output_dir", os.path.join(work, "source_dump"),
                                              "-packing_export", dump], check=True)
# Two snapshots: the first with every atom moved by 0.25 in x and listed in reverse order.
two = os.path.join(work, "two.dump")
with open(dump) as f:
    dump_lines = f.read().splitlines()
k = dump_lines.index("ITEM: ATOMS id type x y z radius") + 1
first = dump_lines[:k]
for row in reversed(dump_lines[k:]):
    w = row.split()
    w[2] = repr(float(w[2]) + 0.25)
    first.append(" ".join(w))
with open(two, "w") as f:
    f.write("\n".join(first + dump_lines) + "\n")
# A copy with blank and comment lines among the rows (about one in seven).
spread = os.path.join(work, "spread.xyzr")
with open(xyzr) as src, open(spread, "w") as dst:
    for k, line in enumerate(src):
        dst.write(line)
        if k % 7 == 3:
            dst.write("\n" if k % 2 else "  # a comment among the rows\n")

exports = {}
for name, source, extra in [("csv", csv0, []), ("xyzr", xyzr, box_opt), ("spread", spread, box_opt),
                            ("dump", dump, []), ("two", two, [])]:
    for ranks in (1, 2, 3):
        if ranks > 1 and not runs.mpiexec:
            continue
        csv, *_ = runs.run(f"{name}_np{ranks}",
                           ["-packing_cache", "0", "-packing_file", source] + extra, ranks=ranks)
        exports[(name, ranks)] = csv
reference = lines(csv0)
for (name, ranks), csv in sorted(exports.items()):
    if ranks == 1:
        check(digest(csv) == digest(csv0), f"{name} read at 1 rank exports the sample's CSV byte for byte")
    else:
        check(digest(csv) == digest(exports[("csv", ranks)]),
              f"{name} read at {ranks} ranks exports the CSV-read export byte for byte")
        check(lines(csv) == reference, f"{name} read at {ranks} ranks exports the sample's lines")
check(len(exports) == 15 or not runs.mpiexec, f"{len(exports)} imports run")
print(f"{1 if not runs.failures else 0} passed, {1 if runs.failures else 0} failed")
sys.exit(1 if runs.failures else 0)
