#!/usr/bin/python3
"""XDMF check of a run directory (issue 14): snapshots/series.xmf and every state_*.xmf parse
as XML; the series' times are unique and increasing; every grid has Polyvertex topology with
a connectivity DataItem of NumberOfElements x 1 integers; every HDF5 DataItem names a file
that exists and a dataset with the declared dimensions, number type and precision (read with
the wetpack_h5_describe helper in one process, no h5py needed). The same for the stage frames
(stages/series.xmf, one frame per row of stages/index.csv at its time, each frame's /cells/S
that of its cells table).

Usage: check_xdmf.py H5_DESCRIBE RUN_DIR
Exit status 0 when every check holds, 1 with one line per failure otherwise.
"""
import csv
import glob
import os
import subprocess
import sys
import xml.etree.ElementTree as ET


def grids(root):
    """Uniform grids of an XDMF tree (inside a temporal collection or not)."""
    return [g for g in root.iter("Grid") if g.get("GridType", "Uniform") == "Uniform"]


def describe(helper, pairs):
    """{(h5, dataset): None (missing/unreadable) or [rows, cols, ndims, kind, bytes]} for all
    pairs, from one run of the helper."""
    text = "".join(f"{h5}\t{ds}\n" for h5, ds in sorted(pairs))
    out = subprocess.run([helper], input=text, capture_output=True, text=True, timeout=120)
    shapes = {}
    for line in out.stdout.splitlines():
        h5, ds, result = line.split("\t")
        shapes[(h5, ds)] = None if result in ("missing", "unreadable") else result.split()
    return shapes


def check_items(shapes, items, failures):
    """items: (xmf, h5 path, dataset, dims, number type, precision) declared by DataItems."""
    for xmf, h5, ds, dims, ntype, prec in items:
        if not os.path.isfile(h5):
            failures.append(f"{xmf}: references missing file {h5}")
            continue
        s = shapes.get((h5, ds))
        if s is None:
            failures.append(f"{xmf}: {h5}:{ds} does not exist")
            continue
        rows, cols, ndims, kind, nbytes = int(s[0]), int(s[1]), int(s[2]), s[3], int(s[4])
        have = [rows] if ndims == 1 else [rows, cols]
        if dims != have:
            failures.append(f"{xmf}: {h5}:{ds} declared {dims}, holds {have}")
        if ntype != kind or prec != nbytes:
            failures.append(f"{xmf}: {h5}:{ds} declared {ntype}{prec}, holds {kind}{nbytes}")


def check_file(xmf, items, failures):
    """Checks one .xmf and appends its HDF5 references to items; returns the list of its
    grid times (None where a grid has none)."""
    try:
        root = ET.parse(xmf).getroot()
    except ET.ParseError as exc:
        failures.append(f"{xmf}: not well-formed XML ({exc})")
        return []
    base = os.path.dirname(xmf)
    times = []
    for g in grids(root):
        t = g.find("Time")
        times.append(float(t.get("Value")) if t is not None else None)
        topo = g.find("Topology")
        n = int(topo.get("NumberOfElements", "-1")) if topo is not None else -1
        conn = topo.find("DataItem") if topo is not None else None
        if topo is None or topo.get("TopologyType") != "Polyvertex" or conn is None:
            failures.append(f"{xmf}: grid without Polyvertex connectivity")
        elif conn.get("Dimensions").split() != [str(n), "1"] or conn.get("NumberType") != "Int":
            failures.append(f"{xmf}: connectivity is not {n} x 1 integers")
        for item in g.iter("DataItem"):
            if item.get("Format") != "HDF":
                continue
            h5, _, ds = item.text.strip().partition(":")
            dims = [int(d) for d in item.get("Dimensions").split()]
            if dims[0] != n:
                failures.append(f"{xmf}: {ds} has {dims[0]} rows for {n} grains")
            items.append((xmf, os.path.join(base, h5), ds, dims, item.get("NumberType"),
                          int(item.get("Precision"))))
    return times


def check_stage_frames(helper, run, items, failures):
    """The stage frames (stages/series.xmf, stages/frame_<label>.xmf): one per row of
    stages/index.csv, at its time, each a grid like the snapshots', and its /cells/S the cells
    table's S (written with 6 digits). Returns the number of frames."""
    index_path = os.path.join(run, "stages", "index.csv")
    if not os.path.isfile(index_path):
        return 0
    with open(index_path) as f:
        index = list(csv.DictReader(f))
    series = os.path.join(run, "stages", "series.xmf")
    if not index:
        return 0
    if not os.path.isfile(series):
        failures.append(f"{series}: missing, with {len(index)} stages in {index_path}")
        return 0
    times = check_file(series, items, failures)
    want = sorted(float(r["time"]) for r in index)
    if times != want:
        failures.append(f"{series}: times {times}, the stages' {want}")
    for r in index:
        xmf = os.path.join(run, "stages", f"frame_{r['label']}.xmf")
        if not os.path.isfile(xmf):
            failures.append(f"{xmf}: missing")
            continue
        if len(check_file(xmf, items, failures)) != 1:
            failures.append(f"{xmf}: expected one grid")
        h5 = os.path.join(run, "stages", f"frame_{r['label']}.h5")
        out = subprocess.run([helper, "--values", h5, "/cells/S"], capture_output=True, text=True,
                             timeout=120)
        S = [float(v) for v in out.stdout.partition("\t")[2].split()] if out.returncode == 0 else []
        with open(os.path.join(run, "stages", f"cells_{r['label']}.csv")) as f:
            table = [float(c["S"]) for c in csv.DictReader(f)]
        if len(S) != len(table) or any(abs(a - b) > 1e-5 * max(abs(b), 1e-3) for a, b in zip(S, table)):
            failures.append(f"{h5}: /cells/S is not the S of cells_{r['label']}.csv")
    return len(index)


def main():
    helper, run = sys.argv[1], sys.argv[2]
    failures, items = [], []
    series = os.path.join(run, "snapshots", "series.xmf")
    times = check_file(series, items, failures)
    if len(times) < 2:
        failures.append(f"{series}: {len(times)} frames; a run with turning points has more")
    if any(t is None for t in times):
        failures.append(f"{series}: a frame has no time")
    elif any(b <= a for a, b in zip(times, times[1:])):
        failures.append(f"{series}: times not unique and increasing: {times}")
    states = sorted(glob.glob(os.path.join(run, "snapshots", "state_*.xmf")))
    if not states:
        failures.append(f"{run}/snapshots: no state_*.xmf")
    for xmf in states:
        if len(check_file(xmf, items, failures)) != 1:
            failures.append(f"{xmf}: expected one grid")
    n_stages = check_stage_frames(helper, run, items, failures)
    check_items(describe(helper, {(i[1], i[2]) for i in items}), items, failures)
    for f in failures:
        print(f)
    print(f"check_xdmf: {len(times)} frames, {len(states)} state files, {n_stages} stage frames, "
          f"{len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
