#!/usr/bin/env python3
"""Stage profiles against a reference (README "Stage files inside the steps").

Usage: stage_profiles.py REF RUN [RUN ...] [--csv OUT.csv] [--max-rms X]

For every stage of RUN/stages/index.csv that REF also has (same label), the RMS and the largest
difference over the cells of S_i between RUN/stages/cells_<label>.csv and REF's, row by row
(the two runs must be of the same packing at the same rank count: the rows are the same cells,
checked by their z). Prints one line per stage with the S_r the run's stage holds, and the mean
RMS per run; with --csv also writes run,label,Sr,rms_S,max_S. With --max-rms X the exit status
is 1 when a stage's RMS exceeds X or a run has no stage in common with REF. Errors print one
line naming the file and exit with status 2.
"""
import argparse
import csv
import math
import os
import sys


class StageError(Exception):
    pass


def read_rows(path):
    try:
        with open(path, newline="") as f:
            return list(csv.DictReader(line for line in f if not line.startswith("#")))
    except OSError as exc:
        raise StageError(f"{path}: {exc.strerror}") from None


def cells(run, label):
    path = os.path.join(run, "stages", f"cells_{label}.csv")
    try:
        return [(float(r["z"]), float(r["S"])) for r in read_rows(path)]
    except (KeyError, ValueError):
        raise StageError(f"{path}: expected columns z,S,... with numbers") from None


def index(run):
    path = os.path.join(run, "stages", "index.csv")
    rows = read_rows(path)
    if rows and not {"label", "Sr"} <= set(rows[0]):
        raise StageError(f"{path}: expected columns label,...,Sr")
    return {r["label"]: r for r in rows}


def compare(ref, run):
    """[(label, Sr of run's stage, rms, max)] over the stages both have, in run's order."""
    ri = index(ref)
    out = []
    for label, row in index(run).items():
        if label not in ri:
            continue
        a, b = cells(run, label), cells(ref, label)
        if [z for z, _ in a] != [z for z, _ in b]:
            raise StageError(f"{run}: the cells of stage {label} are not those of {ref} "
                             "(another packing or rank count)")
        d = [x[1] - y[1] for x, y in zip(a, b)]
        out.append((label, float(row["Sr"]), math.sqrt(sum(v * v for v in d) / len(d)),
                    max(abs(v) for v in d)))
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("ref")
    p.add_argument("runs", nargs="+")
    p.add_argument("--csv", default="")
    p.add_argument("--max-rms", type=float, default=None)
    args = p.parse_args(argv)
    failed = False
    try:
        table = []
        for run in args.runs:
            rows = compare(args.ref, run)
            print(run)
            for label, sr, rms, mx in rows:
                print("  %-22s S_r %.4f  RMS of S %.4f  max %.3f" % (label, sr, rms, mx))
                table.append((run, label, sr, rms, mx))
            if rows:
                print("  mean RMS over %d stages %.4f" % (len(rows), sum(r[2] for r in rows) / len(rows)))
            else:
                print("  no stage in common with the reference")
                failed = args.max_rms is not None
            for label, _, rms, _ in rows:
                if args.max_rms is not None and not rms <= args.max_rms:
                    print("  FAIL: stage %s RMS %.4g above %g" % (label, rms, args.max_rms))
                    failed = True
        if args.csv:
            with open(args.csv, "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(["run", "label", "Sr", "rms_S", "max_S"])
                w.writerows(table)
    except StageError as exc:
        print(f"stage_profiles: error: {exc}", file=sys.stderr)
        return 2
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
