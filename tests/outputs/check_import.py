#!/usr/bin/python3
"""Packing import round trips (issue 14): the cached 500-grain packing exported as LAMMPS dump
(.dump) and plain x y z r (.xyzr) reads back (and is exported again as wetpack CSV) to the same
grains as the dump lists (positions, radii and box bit for bit); a LAMMPS dump with its box elsewhere ([-3, L-3) ...), its columns in another
order and an extra column reads back to the same grains up to rounding; refused inputs (a dump
without a box header, an x y z r file without -packing_box) end with exit status 2 and one
line naming the file, a dump with a missing atom row names its line.

Usage: check_import.py WETPACK WORK_DIR PACKING_OPTION...
(the PACKING_OPTIONs make or reuse the cached sample, as the regression fixture does).
Exit status 0 when every check holds, 1 with one line per failure.
"""
import os
import subprocess
import sys


def run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def read_csv_grains(path):
    """(box, sorted list of (x, y, z, r) floats) of a wetpack packing CSV."""
    box, grains = None, []
    with open(path) as fh:
        for line in fh:
            if line.startswith("# box"):
                box = [float(v) for v in line.split()[2:5]]
            elif line[0].isdigit() or line[0] == "-":
                grains.append(tuple(float(v) for v in line.split(",")))
    return box, sorted(grains)


def same(a, b, tol):
    return len(a) == len(b) and all(abs(p - q) <= tol for u, v in zip(a, b) for p, q in zip(u, v))


def read_dump_grains(path):
    """(box, sorted (x, y, z, r)) of a dump written by wetpack (box from 0, id type x y z radius)."""
    lines = open(path).read().splitlines()
    k = lines.index("ITEM: BOX BOUNDS pp pp pp")
    box = [float(lines[k + 1 + a].split()[1]) for a in range(3)]
    rows = lines[lines.index("ITEM: ATOMS id type x y z radius") + 1:]
    return box, sorted(tuple(float(v) for v in row.split()[2:6]) for row in rows)


def shifted_dump(src, dst, lo):
    """Rewrites a wetpack LAMMPS dump with the box moved to lo and columns reordered."""
    lines = open(src).read().splitlines()
    out, k = [], 0
    while k < len(lines):
        ln = lines[k]
        if ln.startswith("ITEM: BOX BOUNDS"):
            out.append(ln)
            for a in range(3):
                _, hi = lines[k + 1 + a].split()
                out.append(f"{lo[a]!r} {float(hi) + lo[a]!r}")
            k += 4
            continue
        if ln.startswith("ITEM: ATOMS"):
            out.append("ITEM: ATOMS id radius mass x y z type")
            for row in lines[k + 1:]:
                i, t, x, y, z, r = row.split()
                out.append(f"{i} {r} 1.0 {float(x) + lo[0]!r} {float(y) + lo[1]!r} {float(z) + lo[2]!r} {t}")
            break
        out.append(ln)
        k += 1
    open(dst, "w").write("\n".join(out) + "\n")


def expect_refusal(wp, work, args, needle, failures, what):
    r = run([wp, "-run", "dry", "-output_dir", os.path.join(work, "out_refused"), "-overwrite"] + args)
    err = [ln for ln in r.stderr.splitlines() if ln.strip()]
    if r.returncode != 2 or len(err) != 1 or needle not in err[0]:
        failures.append(f"{what}: exit {r.returncode}, stderr {err!r} (expected 2 and one line with {needle!r})")


def main():
    wp, work, packing = sys.argv[1], sys.argv[2], sys.argv[3:]
    os.makedirs(work, exist_ok=True)
    failures = []
    files = {ext: os.path.join(work, f"packing.{ext}") for ext in ("dump", "xyzr")}
    for ext, path in files.items():
        if os.path.exists(path):
            os.remove(path)
        r = run([wp, "-run", "dry"] + packing + ["-output_dir", os.path.join(work, f"out_{ext}"), "-overwrite",
                                                "-packing_export", path])
        if r.returncode != 0:
            failures.append(f"export {ext}: exit {r.returncode}: {r.stderr.strip()}")
    if failures:
        print("\n".join(failures))
        return 1
    box, ref = read_dump_grains(files["dump"])
    lo = [-3.0, 1.5, -20.25]
    shifted_dump(files["dump"], os.path.join(work, "shifted.dump"), lo)
    cases = [("dump", [files["dump"]], 0.0), ("xyzr", [files["xyzr"], "-packing_box", ",".join(map(repr, box))], 0.0),
             ("shifted", [os.path.join(work, "shifted.dump"), "-packing_file_format", "lammps"], 1e-9)]
    for name, args, tol in cases:
        back = os.path.join(work, f"back_{name.replace(' ', '_')}.csv")
        if os.path.exists(back):
            os.remove(back)
        r = run([wp, "-run", "dry", "-quiet", "-output_dir", os.path.join(work, "out_back"), "-overwrite",
                 "-packing_file", args[0]] + args[1:] + ["-packing_export", back])
        if r.returncode != 0:
            failures.append(f"import {name}: exit {r.returncode}: {r.stderr.strip()}")
            continue
        box2, grains = read_csv_grains(back)
        if not same(ref, grains, tol) or not same([box], [box2], tol):
            failures.append(f"import {name}: {len(grains)} grains / box {box2} differ from the {len(ref)} exported / {box}")
    nobox = os.path.join(work, "nobox.dump")
    text = open(files["dump"]).read().splitlines()
    k = text.index("ITEM: BOX BOUNDS pp pp pp")
    open(nobox, "w").write("\n".join(text[:k] + text[k + 4:]) + "\n")
    expect_refusal(wp, work, ["-packing_file", nobox], nobox, failures, "dump without box")
    expect_refusal(wp, work, ["-packing_file", files["xyzr"]], files["xyzr"], failures, "xyzr without -packing_box")
    short = os.path.join(work, "short.dump")
    open(short, "w").write("\n".join(text[:-1]) + "\n")
    expect_refusal(wp, work, ["-packing_file", short], f"{short}:{len(text) - 1}:", failures, "dump with a missing atom")
    for f in failures:
        print(f)
    print(f"check_import: {len(ref)} grains, {len(cases)} round trips, {len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
