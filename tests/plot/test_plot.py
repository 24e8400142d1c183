#!/usr/bin/python3
"""Tests of src/plot/wetpack_plot.py on synthetic run directories.

Usage: /usr/bin/python3 tests/plot/test_plot.py BUILD_TMP_DIR

Builds run directories in BUILD_TMP_DIR (a retention loop from an analytic van Genuchten-type
hysteresis model, stage files), runs every command of the script and checks that each PNG
exists, is a valid PNG of sensible size and is not blank; checks exit status 2 with a
one-line message naming the file for missing inputs and for a refused overwrite.
The script under test is ../../src/plot/wetpack_plot.py, or $WETPACK_PLOT when set.
Prints "N passed, M failed" last and exits non-zero when any check fails.
"""

import os
import shutil
import struct
import subprocess
import sys
import traceback

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.environ.get("WETPACK_PLOT",
                        os.path.join(HERE, "..", "..", "src", "plot", "wetpack_plot.py"))
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

RETENTION_HEADER = ("time,phase,cycle,Sr,psi,psi_bar,Theta,water_volume,inflow_cumulative,"
                    "dt,snes_its,ksp_its")


# ----------------------------------------------------------------------------- synthetic data


def psi_bar_model(s, alpha, n=4.0):
    """Van Genuchten-type main curve psi_bar(S) = (S^(-1/m) - 1)^(1/n) / alpha, m = 1 - 1/n."""
    m = 1.0 - 1.0 / n
    s = np.clip(s, 1e-6, 1.0 - 1e-6)
    return (s ** (-1.0 / m) - 1.0) ** (1.0 / n) / alpha


def write_retention(run, s_min=0.1, s_max=0.9, cycles=2, initial_only=False, nan_rows=False,
                    scale=1.0):
    """Writes RUN/retention.csv: initial wetting from S_r = 0.5 (cycle 0), then `cycles`
    drainage/wetting pairs; drainage psi_bar lies above wetting psi_bar."""
    os.makedirs(run, exist_ok=True)
    rows, t = [], 0.0

    def branch(phase, cycle, s_from, s_to, n=60):
        nonlocal t
        alpha = 0.10 if phase == "drainage" else 0.20
        for s in np.linspace(s_from, s_to, n):
            t += 1.0
            pb = scale * psi_bar_model(s, alpha)
            rows.append(f"{t},{phase},{cycle},{s:.6f},{pb * 0.01:.6g},{pb:.6g},{0.37 * s:.6g},"
                        f"{s:.6g},{t * 1e-3:.6g},1.0,3,12")

    branch("wetting", 0, 0.5, s_max)
    if not initial_only:
        for c in range(1, cycles + 1):
            branch("drainage", c, s_max, s_min)
            branch("wetting", c, s_min, s_max)
    with open(os.path.join(run, "retention.csv"), "w") as fh:
        fh.write("# synthetic retention loop (test_plot.py)\n")
        fh.write(RETENTION_HEADER + "\n")
        for i, r in enumerate(rows):
            if nan_rows and i % 17 == 5:
                fields = r.split(",")
                fields[5] = "nan"
                r = ",".join(fields)
            fh.write(r + "\n")


def write_stages(run, n_cells=400, n_bridges=900, seed=1):
    rng = np.random.default_rng(seed)
    stages_dir = os.path.join(run, "stages")
    os.makedirs(stages_dir, exist_ok=True)
    stages = [("drainage_c1_S0.80", "drainage", 1, 0.80), ("drainage_c1_S0.50", "drainage", 1,
                                                             0.50),
              ("wetting_c1_S0.20", "wetting", 1, 0.20), ("wetting_c1_S0.60", "wetting", 1, 0.60)]
    with open(os.path.join(stages_dir, "index.csv"), "w") as fh:
        fh.write("label,phase,cycle,Sr,psi_bar,time\n")
        for k, (label, phase, cycle, sr) in enumerate(stages):
            fh.write(f"{label},{phase},{cycle},{sr},{psi_bar_model(sr, 0.15):.5g},{100.0 * k}\n")
            z = rng.uniform(0.0, 10.0, n_cells)
            front = z / 10.0 if phase == "wetting" else 1.0 - z / 10.0
            s = np.clip(sr + 0.4 * (front - 0.5) + 0.05 * rng.standard_normal(n_cells), 0, 1)
            cap = 5.0 * s * (1 - s) + 0.2 * rng.standard_normal(n_cells)
            air = np.where(s > 0.8, 2.0 * (s - 0.8), 0.0) + 0.05 * rng.standard_normal(n_cells)
            with open(os.path.join(stages_dir, f"cells_{label}.csv"), "w") as c:
                c.write("z,S,psi,sigma_cap,sigma_air\n")
                for i in range(n_cells):
                    c.write(f"{z[i]:.5f},{s[i]:.5f},{1.0:.3f},{cap[i]:.5f},{air[i]:.5f}\n")
            lo, hi = (5.0, 60.0)
            theta = np.clip(rng.normal(45.0 if phase == "drainage" else 20.0, 12.0, n_bridges),
                            lo, hi)
            with open(os.path.join(stages_dir, f"bridges_{label}.csv"), "w") as b:
                b.write("theta_deg,V,F\n")
                for th in theta:
                    b.write(f"{th:.4f},{rng.uniform(1e-4, 1e-2):.5g},{rng.uniform(0, 1):.5g}\n")


def write_measured(path):
    with open(path, "w") as fh:
        fh.write("# synthetic measured points, normalised\nS_eff,psi_bar,branch,source\n")
        for s in np.linspace(0.15, 0.85, 8):
            fh.write(f"{s:.3f},{psi_bar_model(s, 0.11) * 1.05:.4f},drainage,synthetic\n")
            fh.write(f"{s:.3f},{psi_bar_model(s, 0.21) * 0.95:.4f},wetting,synthetic\n")


def write_study(path):
    with open(path, "w") as fh:
        fh.write("loading,angles,strength,loop_area\n")
        for strength in (0.0025, 0.005, 0.01, 0.02):
            fh.write(f"boundary,45-45,{strength},{0.079 * strength / 0.01:.4f}\n")
            fh.write(f"boundary,5-60,{strength},{0.14 + 0.08 * strength / 0.01:.4f}\n")
            fh.write(f"homogeneous,45-45,{strength},0.000\n")
            fh.write(f"homogeneous,5-60,{strength},0.14\n")
        fh.write("boundary,5-60,0,0.1\n")  # non-positive strength: left out of the log axis
        fh.write("boundary,5-60,0.04,nan\n")


# ----------------------------------------------------------------------------- checks


class Tester:
    def __init__(self, tmp):
        self.tmp = tmp
        self.passed = 0
        self.failed = 0
        self.env = dict(os.environ, MPLBACKEND="Agg",
                        MPLCONFIGDIR=os.path.join(tmp, "mplconfig"))

    def run(self, *args):
        proc = subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True,
                              env=self.env, timeout=300)
        return proc.returncode, proc.stdout, proc.stderr

    def case(self, name, func):
        try:
            func()
        except AssertionError as exc:
            self.failed += 1
            print(f"FAIL {name}: {exc}")
        except Exception:  # noqa: BLE001 - a crashing case is a failed case
            self.failed += 1
            print(f"FAIL {name}: exception\n{traceback.format_exc()}")
        else:
            self.passed += 1
            print(f"ok   {name}")

    def out(self, name):
        path = os.path.join(self.tmp, name)
        if os.path.exists(path):
            os.remove(path)
        return path


def check_png(path, min_px=300):
    assert os.path.isfile(path), f"{path} was not written"
    size = os.path.getsize(path)
    assert size > 5000, f"{path}: only {size} bytes"
    with open(path, "rb") as fh:
        head = fh.read(24)
    assert head[:8] == PNG_SIGNATURE, f"{path}: not a PNG signature"
    assert head[12:16] == b"IHDR", f"{path}: no IHDR chunk first"
    width, height = struct.unpack(">II", head[16:24])
    assert min_px <= width <= 20000 and min_px <= height <= 20000, \
        f"{path}: odd size {width}x{height}"
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    img = mpimg.imread(path)
    assert img.shape[0] == height and img.shape[1] == width, f"{path}: decoded shape {img.shape}"
    rgb = img[..., :3].astype(float)
    assert rgb.std() > 0.02, f"{path}: looks blank (pixel std {rgb.std():.4f})"
    not_white = np.mean(np.any(rgb < 0.9, axis=-1))
    assert not_white > 0.01, f"{path}: only {100 * not_white:.2f}% non-white pixels"
    coloured = np.mean(np.ptp(rgb, axis=-1) > 0.2)  # pixels that are not grey: data drawn
    assert coloured > 0.001, f"{path}: no coloured pixels ({100 * coloured:.3f}%)"
    return width, height


def expect_error(result, must_name):
    rc, _, err = result
    assert rc == 2, f"exit status {rc}, expected 2; stderr: {err.strip()}"
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, f"expected one stderr line, got {len(lines)}: {err!r}"
    assert must_name in lines[0], f"stderr does not name {must_name!r}: {lines[0]}"
    assert "Traceback" not in err


def main():
    if len(sys.argv) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    tmp = os.path.join(os.path.abspath(sys.argv[1]), "plot_test")
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    t = Tester(tmp)

    run_a = os.path.join(tmp, "run_5_60")
    run_b = os.path.join(tmp, "run_window_0.4_0.6")
    run_init = os.path.join(tmp, "run_initial_only")
    run_nan = os.path.join(tmp, "run_nan")
    run_empty = os.path.join(tmp, "run_empty")
    write_retention(run_a)
    write_stages(run_a)
    write_retention(run_b, s_min=0.4, s_max=0.6, cycles=3, scale=1.1)
    write_retention(run_init, initial_only=True)
    write_retention(run_nan, nan_rows=True)
    os.makedirs(run_empty)
    with open(os.path.join(run_empty, "retention.csv"), "w") as fh:
        fh.write(RETENTION_HEADER + "\n")
    measured = os.path.join(tmp, "measured.csv")
    write_measured(measured)
    study = os.path.join(tmp, "study.csv")
    write_study(study)

    def retention_single():
        out = t.out("retention_single.png")
        rc, _, err = t.run("retention", "-o", out, run_a)
        assert rc == 0, f"exit {rc}: {err}"
        check_png(out)

    def retention_overlay():
        out = t.out("retention_overlay.png")
        rc, _, err = t.run("retention", "-o", out, "--label", "0.1-0.9", "--label", "0.4-0.6",
                           "--measured", measured, run_a, run_b, run_init)
        assert rc == 0, f"exit {rc}: {err}"
        check_png(out)

    def retention_initial_and_nan():
        out = t.out("retention_initial_nan.png")
        rc, _, err = t.run("retention", "-o", out, run_init, run_nan)
        assert rc == 0, f"exit {rc}: {err}"
        check_png(out)

    def retention_empty_run():
        out = t.out("retention_empty.png")
        rc, _, err = t.run("retention", "-o", out, run_empty, run_a)
        assert rc == 0, f"exit {rc}: {err}"
        assert "no finite" in err, f"expected a warning about the empty run: {err!r}"
        check_png(out)

    def stages():
        out = t.out("stages.png")
        rc, _, err = t.run("stages", "-o", out, run_a)
        assert rc == 0, f"exit {rc}: {err}"
        w, h = check_png(out)
        assert w > h, f"two rows of two stages should make a wide figure ({w}x{h})"
        angles = os.path.join(os.path.dirname(out), "angles.png")
        check_png(angles)  # Fig. 8 next to stages.png
        angles_only = t.out("angles_only.png")
        rc, _, err = t.run("angles", "-o", angles_only, run_a)
        assert rc == 0, f"angles: exit {rc}: {err}"
        check_png(angles_only)

    def study_plot():
        out = t.out("study.png")
        rc, _, err = t.run("study", "-o", out, study)
        assert rc == 0, f"exit {rc}: {err}"
        check_png(out)

    def missing_retention():
        out = t.out("missing.png")
        ghost = os.path.join(tmp, "no_such_run")
        expect_error(t.run("retention", "-o", out, run_a, ghost),
                     os.path.join(ghost, "retention.csv"))
        assert not os.path.exists(out), "a PNG was written despite the error"

    def missing_stages_dir():
        out = t.out("missing_stages.png")
        expect_error(t.run("stages", "-o", out, run_b), os.path.join(run_b, "stages"))
        assert not os.path.exists(out)

    def missing_stage_file():
        run_c = os.path.join(tmp, "run_missing_bridges")
        shutil.copytree(run_a, run_c)
        victim = os.path.join(run_c, "stages", "bridges_wetting_c1_S0.20.csv")
        os.remove(victim)
        expect_error(t.run("stages", "-o", t.out("missing_bridges.png"), run_c), victim)

    def missing_study_table():
        ghost = os.path.join(tmp, "no_study.csv")
        expect_error(t.run("study", "-o", t.out("no_study.png"), ghost), ghost)

    def missing_column():
        bad = os.path.join(tmp, "run_bad_header")
        os.makedirs(bad)
        with open(os.path.join(bad, "retention.csv"), "w") as fh:
            fh.write("time,phase,cycle,Sr\n0,wetting,0,0.5\n")
        expect_error(t.run("retention", "-o", t.out("bad_header.png"), bad),
                     os.path.join(bad, "retention.csv"))

    def too_many_labels():
        out = t.out("labels.png")
        expect_error(t.run("retention", "-o", out, "--label", "a", "--label", "b", run_a), out)

    def refuse_overwrite():
        out = t.out("existing.png")
        with open(out, "wb") as fh:
            fh.write(b"keep me")
        expect_error(t.run("retention", "-o", out, run_a), out)
        with open(out, "rb") as fh:
            assert fh.read() == b"keep me", "existing file was changed"
        expect_error(t.run("stages", "-o", out, run_a), out)
        expect_error(t.run("study", "-o", out, study), out)
        rc, _, err = t.run("retention", "-o", out, "--overwrite", run_a)
        assert rc == 0, f"--overwrite: exit {rc}: {err}"
        check_png(out)
        leftovers = [f for f in os.listdir(tmp) if ".tmp" in f]
        assert not leftovers, f"temporary files left: {leftovers}"

    for name, func in [("retention: one run", retention_single),
                       ("retention: overlay, labels, measured", retention_overlay),
                       ("retention: initial branch only and NaN rows", retention_initial_and_nan),
                       ("retention: a run without points", retention_empty_run),
                       ("stages: four stages, and the angle figure", stages),
                       ("study: loop area against strength", study_plot),
                       ("error: missing retention.csv", missing_retention),
                       ("error: missing stages dir", missing_stages_dir),
                       ("error: missing stage file", missing_stage_file),
                       ("error: missing study table", missing_study_table),
                       ("error: missing column", missing_column),
                       ("error: more labels than runs", too_many_labels),
                       ("error: refuses to overwrite", refuse_overwrite)]:
        t.case(name, func)

    print(f"{t.passed} passed, {t.failed} failed")
    return 0 if t.failed == 0 and t.passed > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
