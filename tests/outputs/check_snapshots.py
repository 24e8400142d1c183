#!/usr/bin/python3
"""Snapshot layout check (issue 11, item 3) of a run directory: the static geometry is written
once per tessellation (snapshots/geometry_NNNN.h5) and every state_NNNN.h5 names it (root
attribute "geometry") instead of holding it.

Checks, for RUN/snapshots:
- every state names a geometry file that exists; with --frozen there is exactly one geometry
  file and every state names it; with --moving there are at least two (a re-tessellating run
  wrote a new one) and each state names the newest geometry written before it (run.log order);
- no dataset of a geometry file other than the key /grains/id is in a state file, and the
  state's /grains/id equals its geometry's, row for row;
- in the last state of the first and of the newest geometry, S = V_w / V_void (geometry's /cells/void_volume) per
  cell, and sum V_w / sum V_void is the S_r of the retention.csv row at the state's time;
- every state file is at most --max-bytes-per-grain bytes per grain (default 500).
With --compare OLD_RUN (manual use): every dataset a state file of OLD_RUN (same name) has
in common with the new state or its geometry holds the same values.

Usage: check_snapshots.py H5_DESCRIBE RUN_DIR (--frozen | --moving) [--max-bytes-per-grain B]
       [--compare OLD_RUN]
Exit status 0 when every check holds, 1 with one line per failure otherwise.
"""
import argparse
import csv
import glob
import os
import re
import subprocess
import sys


def listing(helper, files):
    """{file: ({dataset: (shape fields, stored bytes)}, {attribute: value})} from one helper run."""
    out = subprocess.run([helper, "--list"] + files, capture_output=True, text=True, timeout=120)
    if out.returncode != 0:
        raise RuntimeError(f"{helper} --list failed: {out.stderr.strip()}")
    result = {f: ({}, {}) for f in files}
    for line in out.stdout.splitlines():
        parts = line.split("\t")
        if parts[1] == "/" and parts[2] == "attributes":
            attrs = dict(a.split("=", 1) for a in parts[3].split() if "=" in a)
            result[parts[0]][1].update(attrs)
        else:
            result[parts[0]][0][parts[1]] = (parts[2].split(), int(parts[3]))
    return result


def values(helper, path, datasets):
    """{dataset: [numbers]} of `path`, from one helper run."""
    out = subprocess.run([helper, "--values", path] + datasets, capture_output=True, text=True,
                         timeout=120)
    if out.returncode != 0:
        raise RuntimeError(f"{helper} --values {path} failed: {out.stderr.strip()}")
    got = {}
    for line in out.stdout.splitlines():
        name, _, text = line.partition("\t")
        got[name] = [float(v) for v in text.split()]
    return got


def geometry_order(run):
    """Geometry files in the order run.log says they were written, with the states after each."""
    order, current = [], None
    with open(os.path.join(run, "run.log")) as log:
        for line in log:
            m = re.match(r"# (geometry|snapshot) (\S+\.h5):", line)
            if m and m.group(1) == "geometry":
                current = m.group(2)
                order.append((current, []))
            elif m:
                order[-1][1].append(m.group(2))
    return order


def main():
    p = argparse.ArgumentParser()
    p.add_argument("helper")
    p.add_argument("run")
    mode = p.add_mutually_exclusive_group(required=True)
    mode.add_argument("--frozen", action="store_true")
    mode.add_argument("--moving", action="store_true")
    p.add_argument("--max-bytes-per-grain", type=float, default=500.0)
    p.add_argument("--compare", default="")
    a = p.parse_args()
    snaps = os.path.join(a.run, "snapshots")
    states = sorted(glob.glob(os.path.join(snaps, "state_*.h5")))
    geometries = sorted(glob.glob(os.path.join(snaps, "geometry_*.h5")))
    failures = []
    if len(states) < 2:
        failures.append(f"{snaps}: {len(states)} state files, expected at least 2")
    if a.frozen and len(geometries) != 1:
        failures.append(f"{snaps}: {len(geometries)} geometry files in a frozen run, expected 1")
    if a.moving and len(geometries) < 2:
        failures.append(f"{snaps}: {len(geometries)} geometry files in a re-tessellating run, "
                        "expected a new one after a re-tessellation")
    info = listing(a.helper, states + geometries)
    # Which geometry each state must name: the newest written before it.
    expected = {}
    for geometry, after in geometry_order(a.run):
        for s in after:
            expected[s] = geometry
    last_of = {}
    for s in states:
        datasets, attrs = info[s]
        name = attrs.get("geometry", "")
        g = os.path.join(snaps, name)
        if not name or g not in info:
            failures.append(f"{s}: names geometry '{name}', which is not a geometry file here")
            continue
        if expected.get(os.path.basename(s)) != name:
            failures.append(f"{s}: names {name}, but the newest geometry before it is "
                            f"{expected.get(os.path.basename(s))}")
        last_of[g] = s
        shared = sorted(set(datasets) & set(info[g][0]) - {"/grains/id"})
        if shared:
            failures.append(f"{s}: holds geometry datasets {shared} (they belong in {name})")
        n = int(attrs.get("n_grains", "0"))
        size = os.path.getsize(s)
        if n <= 0 or size / n > a.max_bytes_per_grain:
            failures.append(f"{s}: {size} bytes for {n} grains = {size / max(n, 1):.0f} B/grain, "
                            f"more than {a.max_bytes_per_grain:.0f}")
    if a.frozen and len({info[s][1].get("geometry") for s in states}) != 1:
        failures.append(f"{snaps}: the states of a frozen run name different geometry files")
    # Values: the last state of every geometry against its geometry and retention.csv.
    with open(os.path.join(a.run, "retention.csv")) as fh:
        rows = list(csv.DictReader(fh))
    checked = sorted(last_of.items())
    for g, s in checked[:1] + checked[1:][-1:]:  # the first and the newest geometry
        sv = values(a.helper, s, ["/grains/id", "/cells/S", "/water/V"])
        gv = values(a.helper, g, ["/grains/id", "/cells/void_volume"])
        if sv["/grains/id"] != gv["/grains/id"]:
            failures.append(f"{s}: /grains/id differs from {g}'s: the rows are not the same grains")
            continue
        V, Vv, S = sv["/water/V"], gv["/cells/void_volume"], sv["/cells/S"]
        worst = max(abs(S[k] - V[k] / Vv[k]) for k in range(len(S)))
        if worst > 1e-14:
            failures.append(f"{s}: /cells/S differs from /water/V / void_volume by {worst:.3g}")
        t = float(info[s][1]["time"])
        at = [r for r in rows if float(r["time"]) == t]
        Sr = sum(V) / sum(Vv)
        if not at:
            failures.append(f"{s}: no retention.csv row at its time {t!r}")
        elif abs(float(at[-1]["Sr"]) - Sr) > 1e-12:
            failures.append(f"{s}: S_r from the snapshot {Sr!r}, retention.csv {at[-1]['Sr']}")
        print(f"check_snapshots: {os.path.basename(s)} on {os.path.basename(g)}: "
              f"{len(S)} cells, S_r {Sr:.12f}, max |S - V/V_void| {worst:.1e}")
    if a.compare:
        for s in states[:1] + states[len(states) // 2:len(states) // 2 + 1] + states[-1:]:
            old = os.path.join(a.compare, "snapshots", os.path.basename(s))
            if not os.path.isfile(old):
                continue
            g = os.path.join(snaps, info[s][1].get("geometry", ""))
            old_sets = listing(a.helper, [old])[old][0]
            # The directed faces: the old file listed every one; the new one rebuilds them from
            # the bridge rows (and their reverse where /restart/reverse says so) and the others.
            faces = ["/restart/faces/i", "/restart/faces/j", "/restart/faces/theta",
                     "/restart/faces/V_ref"]
            rows = ["/bridges/i", "/bridges/j", "/bridges/theta", "/bridges/V", "/restart/reverse"]
            o, n_ = values(a.helper, old, faces), values(a.helper, s, faces + rows)
            old_set = set(zip(*(o[d] for d in faces)))
            new_set = set(zip(*(n_[d] for d in faces)))
            for i, j, th, v, r in zip(*(n_[d] for d in rows)):
                new_set.add((i, j, th, v))
                if r:
                    new_set.add((j, i, th, v))
            if old_set != new_set:
                failures.append(f"{s}: the directed bridge faces differ from {old}'s "
                                f"({len(new_set)} vs {len(old_set)})")
            print(f"check_snapshots: {os.path.basename(s)}: {len(new_set)} directed faces "
                  f"({len(n_['/bridges/i'])} rows, {len(n_['/restart/faces/i'])} others), "
                  f"old file {len(old_set)}")
            for new_file in (s, g):
                common = sorted(set(old_sets) & set(info[new_file][0]) - set(faces))
                nv, ov = values(a.helper, new_file, common), values(a.helper, old, common)
                for d in common:
                    if nv[d] != ov[d]:
                        failures.append(f"{new_file}:{d} differs from {old}")
                print(f"check_snapshots: {os.path.basename(new_file)} vs old "
                      f"{os.path.basename(old)}: {len(common)} common datasets compared")
            missing = sorted(set(old_sets) - set(info[s][0]) - set(info[g][0]))
            print(f"check_snapshots: {os.path.basename(s)}: not stored any more: {missing}")
    for f in failures:
        print(f)
    print(f"check_snapshots: {len(states)} states, {len(geometries)} geometry files, "
          f"{len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
