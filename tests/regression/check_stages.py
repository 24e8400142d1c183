#!/usr/bin/env python3
"""Stage files inside the steps (-output_stages, README "Stage files"). RUN is a long-step run,
REF a small-step reference of the same loop, RUN_P the RUN at another rank count.
  - every row of RUN's stages/index.csv is at its stage's S_r (to 1e-8), its snapshot (the
    state at the end of the step that passed the stage) at a time of retention.csv and on the
    far side of the stage;
  - the stages LABELS are there, and each stage's cell saturations lie within MAX_RMS (RMS
    over the cells) of the reference's at the same stage;
  - with --ranks RUN_P: the same stages, their cells' (z, S, psi) those of RUN within 1e-6.
Usage: check_stages.py RUN REF MAX_RMS LABEL[,LABEL...] [--ranks RUN_P]"""
import csv
import math
import os
import sys


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(l for l in f if not l.startswith("#")))


def cells(run, label):
    return [(float(r["z"]), float(r["S"]), float(r["psi"]))
            for r in rows(os.path.join(run, "stages", f"cells_{label}.csv"))]


def main(argv):
    if len(argv) not in (5, 7) or (len(argv) == 7 and argv[5] != "--ranks"):
        print(__doc__)
        return 2
    run, ref, max_rms, labels = argv[1], argv[2], float(argv[3]), argv[4].split(",")
    failures = []
    index = rows(os.path.join(run, "stages", "index.csv"))
    times = {float(r["time"]) for r in rows(os.path.join(run, "retention.csv"))}
    for r in index:
        stage = float(r["label"].rsplit("_S", 1)[1])
        sense = 1.0 if r["phase"] == "wetting" else -1.0
        if not abs(float(r["Sr"]) - stage) < 1e-8:
            failures.append(f"{r['label']}: S_r {r['Sr']} is not the stage's")
        if float(r["snapshot_time"]) not in times:
            failures.append(f"{r['label']}: snapshot time {r['snapshot_time']} is no step's")
        if not sense * (float(r["snapshot_Sr"]) - stage) >= 0.0:
            failures.append(f"{r['label']}: snapshot S_r {r['snapshot_Sr']} before the stage")
        if not float(r["time"]) <= float(r["snapshot_time"]):
            failures.append(f"{r['label']}: stage time after its snapshot's")
    have = {r["label"] for r in index}
    have_ref = {r["label"] for r in rows(os.path.join(ref, "stages", "index.csv"))}
    for label in labels:
        if label not in have or label not in have_ref:
            failures.append(f"stage {label} missing (run: {label in have}, reference: {label in have_ref})")
            continue
        a, b = cells(run, label), cells(ref, label)
        if [c[0] for c in a] != [c[0] for c in b]:
            failures.append(f"{label}: the cells differ from the reference's")
            continue
        rms = math.sqrt(sum((x[1] - y[1]) ** 2 for x, y in zip(a, b)) / len(a))
        print("%-20s %d cells, RMS of S against the reference %.4f" % (label, len(a), rms))
        if not rms <= max_rms:
            failures.append(f"{label}: RMS of S against the reference {rms:.4g} > {max_rms}")
    if len(argv) == 7:
        other = argv[6]
        index_p = rows(os.path.join(other, "stages", "index.csv"))
        if [r["label"] for r in index_p] != [r["label"] for r in index]:
            failures.append(f"{other}: other stages than {run}'s")
        else:
            worst = 0.0
            for r in index:
                a, b = sorted(cells(run, r["label"])), sorted(cells(other, r["label"]))
                if len(a) != len(b):
                    failures.append(f"{r['label']}: {len(a)} against {len(b)} cells")
                    continue
                worst = max([worst] + [max(abs(x[k] - y[k]) for k in range(3)) for x, y in zip(a, b)])
            print("ranks: %d stages, largest difference of z, S, psi %.3g" % (len(index), worst))
            if not worst < 1e-6:
                failures.append(f"ranks: cells differ by {worst:.3g}")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
