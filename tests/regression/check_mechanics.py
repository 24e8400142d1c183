#!/usr/bin/env python3
"""Checks the coupled-mechanics columns of retention.csv (README "Coupled mechanics").

    check_mechanics.py frozen RUN
        every row: dem_steps 0, max_displacement 0, p_eff constant (computed once);
        p_cap + p_air = Sr psi and chi = Sr (eq. 6 against eq. 7).
    check_mechanics.py quasistatic RUN FROZEN_RUN LOOP_TOL SKELETON_TOL
        the same identities; every step after the first relaxed (dem_steps > 0); the loop error
        against the frozen run <= LOOP_TOL; the load-bearing grains (>= 4 contacts at the
        start) moved less than SKELETON_TOL mean diameters; p_eff moved (the grains responded);
        every state .xmf draws the grains at its file's /mech/position (the DEM's positions).
    check_mechanics.py stress RUN TARGET TOL MAX_SUBSTEPS [--zz] [--min-steps N] [--like RUN2 TOL2]
        a stress-controlled box: on every row after the first whose relaxation ended before
        MAX_SUBSTEPS (and, with --min-steps, ran at least N DEM steps: a dynamic run's servo acts
        every -mech_check_every steps), p_net (isotropic; with --zz sigma_zz_net, oedometric)
        within TOL of TARGET; with --like, the last porosity within TOL2 of RUN2's; the box moved (porosity changed);
        volumetric strain and porosity tied by a constant solid volume,
        1 - V/V0 = 1 - (1 - n0)/(1 - n), to 1e-12. Prints the porosity change along each phase.
    check_mechanics.py restart RUN RESTARTED_RUN
        a coupled run continued from one of RUN's snapshots: every row of the continuation,
        every column, equal (as text, i.e. bit for bit) to RUN's row of the same time.
    check_mechanics.py ranks RUN OTHER_RUN PSI_TOL POS_TOL [--positions H5_DESCRIBE] [--bitwise]
        two fixed-step runs at different rank counts: the same steps, psi_bar within PSI_TOL of
        the psi_bar range, p_eff within 10 PSI_TOL relative, max_displacement within POS_TOL d;
        with --positions also every grain's DEM position (/mech/position of the last snapshot,
        matched by grain id, minimum image) within POS_TOL d (read with wetpack_h5_describe); the
        largest differences of the skeleton (/mech/skeleton: >= 4 contacts at the start) and of
        the other grains are printed apart. With --bitwise also every row of retention.csv equal
        as text (the same bits; -transport_reproducible runs).
    check_mechanics.py cadence RUN N [BASE_RUN]
        a run with -mech_retess_every N: its summary line counts at least one re-tessellation per
        N hydraulic steps (less one), and with BASE_RUN (a run without the cadence whose
        displacement-triggered re-tessellations are at least this run's) at most that plus
        BASE_RUN's count.
Prints what it compared; exits 1 on a failure."""
import csv
import glob
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src", "plot"))
import loop_error  # noqa: E402  (src/plot/loop_error.py, the twin of scene/loop_error.cpp)


def rows(run):
    with open(os.path.join(run, "retention.csv")) as f:
        return [{k: (v if k == "phase" else float(v)) for k, v in r.items()}
                for r in csv.DictReader(l for l in f if not l.startswith("#"))]


def text_rows(run):
    """retention.csv's rows as text (for comparisons bit for bit)."""
    with open(os.path.join(run, "retention.csv")) as f:
        return list(csv.DictReader(l for l in f if not l.startswith("#")))


def last_positions(helper, run):
    """{grain id: (x, y, z)} of the run's last snapshot, its box lengths and the ids of its
    skeleton (the grains with >= 4 contacts at the start, /mech/skeleton)."""
    path = sorted(glob.glob(os.path.join(run, "snapshots", "state_*.h5")))[-1]
    out = subprocess.run([helper, "--values", path, "/grains/id", "/mech/position", "/mech/skeleton"],
                         capture_output=True, text=True, timeout=120, check=True).stdout
    vals = {}
    for line in out.splitlines():
        name, text = line.split("\t")
        vals[name] = text.split()
    ids = [int(float(v)) for v in vals["/grains/id"]]
    x = [float(v) for v in vals["/mech/position"]]
    skeleton = {g for g, s in zip(ids, vals["/mech/skeleton"]) if int(float(s))}
    listing = subprocess.run([helper, "--list", path], capture_output=True, text=True,
                             timeout=120, check=True).stdout
    attrs = {}
    for line in listing.splitlines():
        parts = line.split("\t")
        if len(parts) > 3 and parts[1] == "/" and parts[2] == "attributes":
            attrs = dict(kv.split("=", 1) for kv in parts[3].split())
    box = [float(attrs["box_" + c]) for c in "xyz"]
    return {g: x[3 * k:3 * k + 3] for k, g in enumerate(ids)}, box, skeleton


def identities(table, failures):
    worst = 0.0
    for r in table:
        if r["psi"] == 0:
            continue
        scale = abs(r["Sr"] * r["psi"])
        worst = max(worst, abs(r["p_cap"] + r["p_air"] - r["Sr"] * r["psi"]) / scale,
                    abs(r["chi"] - r["Sr"]) / r["Sr"])
    print(f"eq. 6 vs eq. 7: max relative |p_cap + p_air - Sr psi|, |chi - Sr| = {worst:.3g}")
    if worst > 1e-9:
        failures.append(f"p_cap + p_air != Sr psi or chi != Sr (relative {worst:.3g})")


def main(argv):
    mode, failures = argv[1], []
    a = rows(argv[2])
    identities(a, failures)
    if mode == "frozen":
        if any(r["dem_steps"] != 0 or r["max_displacement"] != 0 for r in a):
            failures.append("a frozen run did DEM steps or moved a grain")
        if len({r["p_eff"] for r in a}) != 1:
            failures.append("p_eff of a frozen run changed")
        print(f"frozen: {len(a)} rows, p_eff {a[0]['p_eff']:.6g}, no DEM step")
    elif mode == "quasistatic":
        loop_tol, skel_tol = float(argv[4]), float(argv[5])
        err = loop_error.loop_error(loop_error.read_records(argv[2]), loop_error.read_records(argv[3]))
        moved = max(r["max_displacement"] for r in a)
        skel = max(r["max_displacement_skeleton"] for r in a)
        # In dynamic mode a hydraulic step shorter than one DEM step (a landing step on a
        # turning point) runs no whole DEM step: its time carries over to the next. The DEM
        # step is estimated as the run's time over its DEM steps (quasistatic: no such rows).
        dem_total = sum(r["dem_steps"] for r in a[1:])
        dt_dem = (a[-1]["time"] - a[0]["time"]) / dem_total if dem_total > 0 else float("inf")
        idle = sum(1 for r in a[1:] if r["dem_steps"] <= 0 and r["dt"] >= dt_dem)
        p_range = max(r["p_eff"] for r in a) - min(r["p_eff"] for r in a)
        print(f"quasistatic: loop error against frozen {100 * err:.3g} % (tolerance {100 * loop_tol:g} %), "
              f"largest displacement {moved:.3g} d, of the skeleton {skel:.3g} d (tolerance {skel_tol:g} d), "
              f"p_eff range {p_range:.3g}, steps without relaxation {idle}")
        if not err <= loop_tol:
            failures.append(f"loop error {err:.3g} above {loop_tol:g}")
        if not skel < skel_tol:
            failures.append(f"skeleton displacement {skel:.3g} d above {skel_tol:g} d")
        if idle:
            failures.append(f"{idle} accepted steps without a DEM relaxation")
        if not p_range > 0:
            failures.append("p_eff never changed: the grains did not respond")
        # ParaView draws the grains where the DEM put them: every state .xmf of a coupled run
        # takes its positions from its own file's /mech/position.
        xmfs = sorted(glob.glob(os.path.join(argv[2], "snapshots", "state_*.xmf")))
        stale = [x for x in xmfs
                 if os.path.basename(x)[:-4] + ".h5:/mech/position<" not in open(x).read()]
        print(f"snapshots: {len(xmfs)} state .xmf, {len(stale)} not on the DEM's positions")
        if not xmfs or stale:
            failures.append(f"state snapshots not drawn at the DEM's positions: {stale or 'none written'}")
    elif mode == "stress":
        target, tol, cap = float(argv[3]), float(argv[4]), float(argv[5])
        min_steps = float(argv[argv.index("--min-steps") + 1]) if "--min-steps" in argv else 0
        held = [r for r in a[1:] if min_steps <= r["dem_steps"] < cap]
        if "--like" in argv:
            other = rows(argv[argv.index("--like") + 1])
            like_tol = float(argv[argv.index("--like") + 2])
            d_n = abs(a[-1]["porosity"] - other[-1]["porosity"])
            print(f"last porosity {a[-1]['porosity']:.6f} against {other[-1]['porosity']:.6f}: {d_n:.3g}")
            if not d_n <= like_tol:
                failures.append(f"last porosity {d_n:.3g} from the other run's")
        column = "sigma_zz_net" if "--zz" in argv else "p_net"
        worst = max(abs(r[column] - target) for r in held)
        n0 = a[0]["porosity"]
        tie = max(abs(r["volumetric_strain"] - (1 - (1 - n0) / (1 - r["porosity"]))) for r in a)
        n_range = max(r["porosity"] for r in a) - min(r["porosity"] for r in a)
        by_phase = {}
        for r in a[1:]:
            by_phase.setdefault((int(r["cycle"]), r["phase"]), []).append(r)
        print(f"stress box: {len(held)} of {len(a) - 1} steps at rest, |{column} - target| <= {worst:.3g} "
              f"(tolerance {tol:g}), porosity range {n_range:.3g}, strain-porosity tie {tie:.3g}")
        for (c, ph), rs in sorted(by_phase.items()):
            print(f"  cycle {c} {ph}: S_r {rs[0]['Sr']:.3f} -> {rs[-1]['Sr']:.3f}, porosity "
                  f"{rs[0]['porosity']:.5f} -> {rs[-1]['porosity']:.5f}")
        if not held or worst > tol:
            failures.append(f"p_net missed the target by {worst:.3g}")
        if not n_range > 0:
            failures.append("the box never moved")
        if tie > 1e-12:
            failures.append(f"volumetric strain and porosity disagree by {tie:.3g}")
    elif mode == "restart":
        ra, rb = text_rows(argv[2]), text_rows(argv[3])
        start = [k for k, r in enumerate(ra) if r["time"] == rb[0]["time"]]
        if not start:
            failures.append("the continuation starts at a time the run never had")
        else:
            pairs = list(zip(ra[start[0]:], rb))
            diff = [(r["time"], c) for r, s in pairs for c in r if r[c] != s[c]]
            print(f"restart: {len(pairs)} rows from t = {rb[0]['time']}, {len(diff)} differing values"
                  + (f", first {diff[0]}" if diff else ""))
            if diff or len(pairs) < 5 or len(ra) - start[0] != len(rb):
                failures.append("the continued coupled run is not the uninterrupted one")
        # The run's mechanics summary (relaxations, DEM steps, re-tessellations, settling,
        # displacements, overfilled cells, bridges changed by motion) carries on from the
        # snapshot: the continuation ends with the uninterrupted run's line.
        lines = []
        for d in (argv[2], argv[3]):
            with open(os.path.join(d, "run.log")) as f:
                lines.append([l.strip() for l in f if l.startswith("# mechanics:")])
        print(f"restart: mechanics summary {'equal' if lines[0] == lines[1] else 'differs'}: "
              f"{lines[1][-1] if lines[1] else '(none)'}")
        if not lines[0] or lines[0] != lines[1]:
            failures.append("the continuation's mechanics summary is not the uninterrupted run's")
    elif mode == "ranks":
        b = rows(argv[3])
        psi_tol, pos_tol = float(argv[4]), float(argv[5])
        if len(a) != len(b):
            failures.append(f"{len(a)} rows against {len(b)}")
        psi_range = max(r["psi_bar"] for r in a) - min(r["psi_bar"] for r in a)
        d_psi = max(abs(r["psi_bar"] - s["psi_bar"]) for r, s in zip(a, b)) / psi_range
        d_p = max(abs(r["p_eff"] - s["p_eff"]) / abs(r["p_eff"]) for r, s in zip(a, b))
        d_x = max(abs(r["max_displacement"] - s["max_displacement"]) for r, s in zip(a, b))
        d_t = max(abs(r["time"] - s["time"]) for r, s in zip(a, b))
        print(f"ranks: {len(a)} rows, time {d_t:.3g}, psi_bar {d_psi:.3g} of its range, p_eff {d_p:.3g} "
              f"relative, max_displacement {d_x:.3g} d")
        if d_t > 1e-9 or d_psi > psi_tol or d_p > 10 * psi_tol or d_x > pos_tol:
            failures.append("the rank counts disagree beyond the tolerances")
        if "--bitwise" in argv:
            ta, tb = text_rows(argv[2]), text_rows(argv[3])
            differing = [k for k in ta[0] if any(r[k] != s[k] for r, s in zip(ta, tb))] if ta and tb else []
            print(f"bitwise: {len(ta)} and {len(tb)} rows, columns that differ in any bit: "
                  f"{', '.join(differing) if differing else 'none'}")
            if len(ta) != len(tb) or differing:
                failures.append("the runs are not the same bit for bit")
        if "--positions" in argv:
            helper = argv[argv.index("--positions") + 1]
            xa, box, skeleton = last_positions(helper, argv[2])
            xb, _, _ = last_positions(helper, argv[3])
            if set(xa) != set(xb):
                failures.append("the last snapshots hold different grains")
            worst = {True: (0.0, None), False: (0.0, None)}  # skeleton or not
            for g in xa:
                d = [xa[g][c] - xb[g][c] for c in range(3)]
                d = [v - box[c] * round(v / box[c]) for c, v in enumerate(d)]
                dist = math.sqrt(sum(v * v for v in d))
                if dist > worst[g in skeleton][0]:
                    worst[g in skeleton] = (dist, g)
            (w_s, g_s), (w_r, g_r) = worst[True], worst[False]
            print(f"positions of the last snapshot: {len(xa)} grains; largest difference {w_s:.3g} d "
                  f"over the {len(skeleton)} skeleton grains (grain {g_s}), {w_r:.3g} d over the "
                  f"{len(xa) - len(skeleton)} others (grain {g_r})")
            if max(w_s, w_r) > pos_tol:
                g = g_s if w_s >= w_r else g_r
                failures.append(f"grain {g} differs by {max(w_s, w_r):.3g} d")
    elif mode == "cadence":
        # -mech_retess_every N: the summary's re-tessellations at least one per N hydraulic
        # steps (relaxations) once grains move, and no more than one per N plus BASE_RUN's count
        # (a run without the cadence that re-tessellates on displacement at least as often).
        every = int(argv[3])
        base = argv[4] if len(argv) > 4 else None

        def summary(d):
            with open(os.path.join(d, "run.log")) as f:
                line = [l for l in f if l.startswith("# mechanics:")][-1]
            words = line.replace(",", " ").split()
            return (int(words[words.index("relaxations") - 1]),
                    int(words[words.index("re-tessellations;") - 1]))
        steps, retess = summary(argv[2])
        print(f"cadence: {steps} hydraulic steps, {retess} re-tessellations, every {every}")
        if retess < steps // every - 1:
            failures.append(f"{retess} re-tessellations in {steps} steps: fewer than one per {every}")
        if base:
            _, base_retess = summary(base)
            if retess > steps // every + base_retess + 1:
                failures.append(f"{retess} re-tessellations: more than one per {every} plus the {base_retess} "
                                "of the run without the cadence")
    else:
        failures.append("unknown mode " + mode)
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
