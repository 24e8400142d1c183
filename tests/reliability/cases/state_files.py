# Bad -initial_state files (issue: reliability and security, items 10 and 13): every value a
# restart reads is checked, and the grain count and packing options before any packing is
# built. Each file is a copy of the reference run's mid-branch snapshot (ctest fixture
# restart_full, tests/reliability/restart.cmake) with one value changed by wetpack_state_edit.
import os
import shutil
import subprocess
import sys

# The table is started as bad_input_table.py WETPACK CACHE ...; without the environment set by
# restart.cmake, the files are looked for next to the packing cache of the build tree.
_BUILD_TESTS = os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[2]))) if len(sys.argv) > 2 else ""
BASE = os.environ.get("WETPACK_STATE_BASE",
                      os.path.join(_BUILD_TESTS, "reliability", "restart_full", "snapshots", "state_0003.h5"))
EDIT = os.environ.get("WETPACK_STATE_EDIT", os.path.join(_BUILD_TESTS, "reliability", "wetpack_state_edit"))


def edited(*edits, where="state.h5"):
    """setup(tmp): copies the base snapshot to tmp/<where> and applies each edit
    (("attr", NAME, VALUE) or ("data", DATASET, INDEX, VALUE))."""
    def setup(tmp):
        path = os.path.join(tmp, where)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        shutil.copyfile(BASE, path)
        for e in edits:
            subprocess.run([EDIT, path] + [str(x) for x in e], check=True)
    return setup


def stage_frame(tmp):
    """A stage frame of the reference run (stages/frame_<label>.h5: the state inside a step,
    no restart part) copied to tmp/state.h5."""
    frame = os.path.join(os.path.dirname(os.path.dirname(BASE)), "stages", "frame_drainage_c1_S0.50.h5")
    shutil.copyfile(frame, os.path.join(tmp, "state.h5"))


def no_packing_built(tmp, output):
    return "a packing was built before the state file was refused" if "sample of" in output else None


# The hashes can only be compared once the sample exists, which is after the (new) output
# directory was prepared: that directory may appear; nothing that existed is touched.
# The packing hashes are checked after the sample is built but before any output directory
# is created, so nothing may appear even then.
AFTER_SAMPLE = []

# The reference run's window, so only the damaged value differs from a faithful restart.
STATE = ["{small}", "-scan_s_min", "0.45", "-scan_s_max", "0.55", "-initial_state", "{tmp}/state.h5"]

CASES = [
    dict(name="snapshot_seconds_negative", args=["{small}", "-output_snapshot_seconds", "-5"],
         pattern=r"option -output_snapshot_seconds -5: must be >= 0"),
    dict(name="state_stage_frame", args=STATE, setup=stage_frame,
         pattern=r"state\.h5: is a stage frame .*not a snapshot a run continues from", check=no_packing_built),
    dict(name="state_nan_water", args=STATE, setup=edited(("data", "/water/V", 3, "nan")),
         pattern=r"/water/V of grain \d+ = nan must lie strictly between 0 and the cell's void volume",
         check=no_packing_built),
    dict(name="state_water_balance", args=STATE, setup=edited(("data", "/water/V", 7, "1e-6")),
         pattern=r"the water balance does not hold"),
    dict(name="state_nan_time", args=STATE, setup=edited(("attr", "time", "nan")),
         pattern=r"attribute time = nan is out of range", check=no_packing_built),
    dict(name="state_negative_dt", args=STATE, setup=edited(("attr", "dt", "-0.5")),
         pattern=r"attribute dt = -0\.5 is out of range"),
    dict(name="state_negative_load_rate", args=STATE, setup=edited(("attr", "load_rate_volume", "-1")),
         pattern=r"attribute load_rate_volume = -1 is out of range"),
    dict(name="state_angle_out_of_range", args=STATE, setup=edited(("data", "/bridges/theta", 0, "2.5")),
         pattern=r"contact angle of bridge \d+-\d+ = 2\.5 rad lies outside this run's \[0\.087\d*, 1\.047\d*\]"),
    # Each bridge is stored once; the flag restoring its reverse face must be 0 or 1.
    dict(name="state_bad_reverse_flag", args=STATE, setup=edited(("data", "/restart/reverse", 0, "2")),
         pattern=r"/bridges row 0 needs i < j and /restart/reverse 0 or 1", check=no_packing_built),
    dict(name="state_nan_predictor", args=STATE, setup=edited(("data", "/restart/last_change", 3, "nan")),
         pattern=r"/restart/last_change of grain \d+ = nan is out of range"),
    dict(name="state_records_disagree", args=STATE, setup=edited(("attr", "time", "1.5")),
         pattern=r"/restart/records does not end at the state's time"),
    # Bridges on faces this run could not form them on (its formation gap is smaller than the
    # writer's): J's formable pattern would miss them; refused before any step.
    dict(name="state_bridges_outside_pattern", args=STATE + ["-bridge_formation_gap", "0.01"],
         setup=edited(), pattern=r"option -transport_jacobian_pattern formable: .*state\.h5 was made with "
                                 r"-bridge_formation_gap 0\.2 \(0\.01 here\), so its bridges may sit on faces "
                                 r"this run cannot form one on; use -transport_jacobian_pattern all",
         check=no_packing_built),
    dict(name="state_bad_direction", args=STATE, setup=edited(("attr", "direction", 0)),
         pattern=r"attribute direction = 0 must be 1 \(wetting\) or -1 \(drainage\)"),
    dict(name="state_bad_cycle", args=STATE, setup=edited(("attr", "cycle", -1)),
         pattern=r"attribute cycle = -1 is negative"),
    dict(name="state_drainage_in_cycle_0", args=STATE, setup=edited(("attr", "cycle", 0), ("attr", "direction", -1)),
         pattern=r"cycle 0 is the initial wetting, but direction is drainage"),
    dict(name="state_old_schema", args=STATE, setup=edited(("attr", "schema_version", 1)),
         pattern=r"schema wetpack-state version 1, expected 5 \(a run restarts only from snapshots"),
    # Version 3 (the geometry in every snapshot, every directed face in /restart/faces) and
    # version 4 (with /restart/turning_times) are refused alike, in one line naming the file.
    dict(name="state_schema_3", args=STATE, setup=edited(("attr", "schema_version", 3)),
         pattern=r"state\.h5: schema wetpack-state version 3, expected 5 \(a run restarts only from snapshots of "
                 r"this wetpack's schema; continue an older one with the wetpack that wrote it\)",
         check=no_packing_built),
    dict(name="state_schema_4", args=STATE, setup=edited(("attr", "schema_version", 4)),
         pattern=r"state\.h5: schema wetpack-state version 4, expected 5 \(a run restarts only from snapshots of "
                 r"this wetpack's schema; continue an older one with the wetpack that wrote it\)",
         check=no_packing_built),
    dict(name="state_wrong_grain_count", args=["{small}", "-packing_n", "400", "-initial_state", "{tmp}/state.h5"],
         setup=edited(), pattern=r"holds 500 grains but this run's packing has 400 \(option -packing_n\)",
         check=no_packing_built),
    dict(name="state_other_packing_same_count", args=STATE + ["-seed", "7"], setup=edited(),
         pattern=r"was made on another packing \(seed=\d+ in the file, seed=7 in this run\)",
         check=no_packing_built),
    dict(name="state_other_grains_same_count", args=STATE, setup=edited(("attr", "hash_grains", 12345)),
         pattern=r"was made on another packing \(grain ids and radii differ, same count 500\)",
         allow_new=AFTER_SAMPLE),
    dict(name="state_other_positions_same_count", args=STATE, setup=edited(("attr", "hash_positions", 12345)),
         pattern=r"was made on another packing \(the initial grain positions differ\)",
         allow_new=AFTER_SAMPLE),
    dict(name="state_inside_output_dir",
         args=["{small}", "-output_dir", "{tmp}/prev", "-overwrite", "-initial_state", "{tmp}/prev/snapshots/state.h5"],
         setup=lambda tmp: (edited(where="prev/snapshots/state.h5")(tmp),
                            open(os.path.join(tmp, "prev", "wetpack-manifest.txt"), "w").write(
                                "# wetpack output manifest 1: what wetpack wrote here; -overwrite removes only these\n"
                                "snapshots/\nretention.csv\n")),
         pattern=r"state\.h5: lies inside the output directory .*prev of this run; copy it elsewhere"),
]
