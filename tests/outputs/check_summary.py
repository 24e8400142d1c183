#!/usr/bin/python3
"""summary.json of a run against retention.csv (issue 14): ψ̄ at S_r 0.3/0.5/0.7 on each branch
of the last complete loop, the loop area and its S_r range recomputed with
benchmarks/study/loop_area.py (an independent reading of the CSV); steps, Newton and Krylov
iterations summed from the rows; failed solves as run.log states them; the options as in
run.log. With --material NAME,D,GAMMA,RHO also checks RUN/materials/NAME.csv (its rows those
of retention_curve.csv when the run wrote one, else of retention.csv; ψ = ψ̄ γ/d,
head = ψ/(ρ g)) and that run.log reports r_c for NAME.

Usage: check_summary.py LOOP_AREA_PY RUN [--material NAME,D,GAMMA,RHO]
Exit status 0 when every check holds, 1 with one line per failure.
"""
import argparse
import csv
import importlib.util
import json
import math
import os
import re
import sys


def close(a, b, rel=1e-12):
    if a is None or b is None:
        return a is None and b is None
    return abs(a - b) <= rel * max(1.0, abs(a), abs(b))


def check_loop(la, rows, summary, failures):
    k = la.last_complete_loop(rows)
    loop = summary["loop"]
    if loop is None:
        failures.append(f"summary has no loop; retention.csv has loop {k}")
        return
    area = la.loop_area(rows, k)
    if loop["cycle"] != k:
        failures.append(f"loop cycle {loop['cycle']}, retention.csv's last complete loop {k}")
    if not close(loop["area"], area["area"], 1e-9):
        failures.append(f"loop area {loop['area']} != {area['area']} recomputed")
    if not (close(loop["Sr_range"][0], area["s_lo"]) and close(loop["Sr_range"][1], area["s_hi"])):
        failures.append(f"Sr_range {loop['Sr_range']} != {[area['s_lo'], area['s_hi']]}")
    srs = [p["Sr"] for p in loop["psi_bar"]]
    if srs != [0.3, 0.5, 0.7]:
        failures.append(f"psi_bar reported at {srs}, expected 0.3, 0.5, 0.7")
    for p in loop["psi_bar"]:
        drain, wet = la.loop_values(rows, k, p["Sr"])
        for name, got, want in (("drainage", p["drainage"], drain), ("wetting", p["wetting"], wet)):
            if not close(got, want, 1e-12):
                failures.append(f"psi_bar {name} at Sr {p['Sr']}: {got} != {want} recomputed")


def check_counts(run, summary, failures):
    with open(os.path.join(run, "retention.csv"), newline="") as fh:
        table = list(csv.DictReader(fh))
    want = {"steps": len(table), "accepted_steps": sum(1 for r in table if float(r["dt"]) > 0), "newton_iterations": sum(int(r["snes_its"]) for r in table),
            "krylov_iterations": sum(int(r["ksp_its"]) for r in table)}
    for key, value in want.items():
        if summary[key] != value:
            failures.append(f"{key} {summary[key]} != {value} from retention.csv")
    last = table[-1]
    if not (close(summary["final"]["Sr"], float(last["Sr"])) and
            close(summary["final"]["time"], float(last["time"]))):
        failures.append(f"final {summary['final']} != last row of retention.csv")
    log = open(os.path.join(run, "run.log")).read()
    m = re.search(r"\((\d+) failed solves\)", log)
    if not m or int(m.group(1)) != summary["failed_solves"]:
        failures.append(f"failed_solves {summary['failed_solves']} != run.log's {m and m.group(1)}")
    for line in log.splitlines():
        if line.startswith("-") and " " in line:
            name, value = line[1:].split(" ", 1)
            value = "" if value == '""' else value
            if summary["options"].get(name) != value:
                failures.append(f"option {name}: summary {summary['options'].get(name)!r}, run.log {value!r}")
    if not summary["stage_wall_seconds"].get("Solve", 0) > 0 or not summary["wall_seconds"] > 0:
        failures.append(f"wall times missing: {summary['wall_seconds']}, {summary['stage_wall_seconds']}")


def check_material(run, spec, failures):
    name, d, gamma, rho = spec.split(",")
    d, gamma, rho = float(d), float(gamma), float(rho)
    path = os.path.join(run, "materials", f"{name}.csv")
    if not os.path.isfile(path):
        failures.append(f"{path}: not written")
        return
    with open(path, newline="") as fh:
        text = fh.read()
    rows = list(csv.DictReader(ln for ln in text.splitlines() if not ln.startswith("#")))
    # The rows are the curve's (the steps and the points inside them) when the run wrote one.
    curve_path = os.path.join(run, "retention_curve.csv")
    source = "retention_curve.csv" if os.path.isfile(curve_path) else "retention.csv"
    if f"# rows: those of {source}" not in text:
        failures.append(f"{path}: its preamble does not name {source} as the rows' source")
    with open(os.path.join(run, source), newline="") as fh:
        want = [r["Sr"] for r in csv.DictReader(ln for ln in fh if not ln.startswith("#"))]
    if [float(r["Sr"]) for r in rows] != [float(x) for x in want]:
        failures.append(f"{path}: {len(rows)} rows, not the {len(want)} rows of {source}")
    for r in rows[:: max(1, len(rows) // 20)]:
        psi = float(r["psi_bar"]) * gamma / d
        if not (close(float(r["psi_Pa"]), psi, 1e-12) and close(float(r["head_m"]), psi / (rho * 9.81), 1e-12)):
            failures.append(f"{path}: row {r} does not convert with d {d}, gamma {gamma}, rho {rho}")
            break
    m = re.search(r"# r_c %s \(loop \d+\): wetting (\S+), drainage (\S+)" % re.escape(name),
                  open(os.path.join(run, "run.log")).read())
    if not m:
        failures.append(f"run.log: no r_c line for {name}")
    elif any(not math.isfinite(float(v.rstrip(","))) for v in m.groups()):
        failures.append(f"run.log: r_c of {name} not finite: {m.group(0)}")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("loop_area_py")
    p.add_argument("run")
    p.add_argument("--material", default="")
    p.add_argument("--loop-from", default="", help="the file summary.json's loop must name")
    args = p.parse_args()
    spec = importlib.util.spec_from_file_location("loop_area", args.loop_area_py)
    la = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(la)
    with open(os.path.join(args.run, "summary.json")) as fh:
        summary = json.load(fh)
    failures = []
    if summary.get("schema") != "wetpack-run-summary":
        failures.append(f"schema {summary.get('schema')!r}")
    # summary.json's loop is read off the file its "from" names: the curve (retention_curve.csv)
    # when it holds the loop whole, else the steps' rows (retention.csv)
    source = (summary.get("loop") or {}).get("from", "retention.csv")
    if source not in ("retention.csv", "retention_curve.csv"):
        failures.append(f"loop from {source!r}")
        source = "retention.csv"
    if args.loop_from and source != args.loop_from:
        failures.append(f"loop from {source}, expected {args.loop_from}")
    check_loop(la, la.read_run(os.path.join(args.run, source)), summary, failures)
    check_counts(args.run, summary, failures)
    if args.material:
        check_material(args.run, args.material, failures)
    for f in failures:
        print(f)
    print(f"check_summary: loop {summary['loop'] and summary['loop']['cycle']}, {summary['steps']} steps, "
          f"{len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
