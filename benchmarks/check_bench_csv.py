#!/usr/bin/python3
"""Checks a benchmark script's CSV (the ctest tiny modes of the shell benchmarks).

    check_bench_csv.py CSV --columns a,b,c [--rows N] [--positive a,b] [--hex a]
                           [--equal a=v] [--range a=lo:hi]

The header must hold the columns (in any order, more allowed), the table N rows (at least
one), every listed value be a positive number, a 16-digit hexadecimal checksum, equal to v,
or within [lo, hi]. With --tile-ratio, the structure-factor table of tile_structure.sh:
the exact copies' mean S is the tile count times the untiled one's (the copies add in phase
at the tile wavevectors: a closed form, to 1e-6), and relaxing brings it down to within 25 %
of an independent packing of the tiled size. Exits 1 with one line per failure.
"""
import argparse
import csv
import re
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv")
    ap.add_argument("--columns", required=True)
    ap.add_argument("--rows", type=int, default=None)
    ap.add_argument("--positive", default="")
    ap.add_argument("--hex", default="")
    ap.add_argument("--equal", action="append", default=[])
    ap.add_argument("--range", action="append", default=[])
    ap.add_argument("--tile-ratio", type=int, default=None)
    a = ap.parse_args()
    with open(a.csv) as f:
        reader = csv.DictReader(f)
        header = reader.fieldnames or []
        rows = list(reader)
    bad = []
    missing = [c for c in a.columns.split(",") if c not in header]
    if missing:
        bad.append(f"{a.csv}: missing columns {missing} (header {header})")
    if not rows or (a.rows is not None and len(rows) != a.rows):
        bad.append(f"{a.csv}: {len(rows)} rows, expected {a.rows if a.rows is not None else '>= 1'}")
    for r in rows if not missing else []:
        for c in filter(None, a.positive.split(",")):
            try:
                ok = float(r[c]) > 0
            except ValueError:
                ok = False
            if not ok:
                bad.append(f"{a.csv}: {c} = {r[c]!r} is not a positive number")
        for c in filter(None, a.hex.split(",")):
            if not re.fullmatch(r"[0-9a-f]{16}", r[c]):
                bad.append(f"{a.csv}: {c} = {r[c]!r} is not a 16-digit checksum")
        for e in a.equal:
            c, v = e.split("=", 1)
            if r[c] != v:
                bad.append(f"{a.csv}: {c} = {r[c]!r}, expected {v!r}")
        for e in a.range:
            c, span = e.split("=", 1)
            lo, hi = map(float, span.split(":"))
            if not lo <= float(r[c]) <= hi:
                bad.append(f"{a.csv}: {c} = {r[c]} outside [{lo}, {hi}]")
    if a.tile_ratio is not None and not bad:
        s = {r["packing"]: float(r["mean_S"]) for r in rows}
        untiled, exact = s.get("untiled"), s.get("exact copies")
        independent = s.get("independent at tiled size")
        relaxed = [v for k, v in s.items() if k.startswith("relaxed")]
        if None in (untiled, exact, independent) or not relaxed:
            bad.append(f"{a.csv}: rows untiled, exact copies, relaxed…, independent expected")
        else:
            if abs(exact - a.tile_ratio * untiled) > 1e-6 * exact:
                bad.append(f"{a.csv}: exact copies' S {exact} is not {a.tile_ratio} x {untiled}")
            for v in relaxed:
                if abs(v - independent) > 0.25 * independent:
                    bad.append(f"{a.csv}: relaxed S {v} not within 25 % of {independent}")
    for line in bad:
        print(line)
    if not bad:
        print(f"{a.csv}: {len(rows)} rows, checks passed")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
