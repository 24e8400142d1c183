#!/usr/bin/env python3
"""Which frames src/plot/wetpack_render.py draws for the stages (no ParaView needed: the frame
selection is plain Python). From the stage frames (stages/series.xmf) a stage is drawn at its
own time and S_r. From the snapshots (a run without frames) a stage is drawn at
stages/index.csv's snapshot_time (the end of the step that passed the stage), titled with the
snapshot's S_r and, when that is 0.005 or more from the stage's, the stage it stands for; an
index of an earlier version (no snapshot columns) is read by its time and Sr. The montage holds the last cycle with
both phases.
Usage: check_render_frames.py TMPDIR"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src", "plot"))
import wetpack_render  # noqa: E402


def write(run, header, rows):
    os.makedirs(os.path.join(run, "stages"), exist_ok=True)
    with open(os.path.join(run, "stages", "index.csv"), "w") as f:
        f.write(header + "\n")
        for r in rows:
            f.write(",".join(str(x) for x in r) + "\n")


def main(argv):
    tmp = argv[1]
    failures = []
    new = os.path.join(tmp, "new")
    write(new, "label,phase,cycle,Sr,psi_bar,time,snapshot_time,snapshot_Sr",
          [("drainage_c1_S0.70", "drainage", 1, 0.7, 6.1, 40.5, 48.0, 0.5906),
           ("wetting_c1_S0.30", "wetting", 1, 0.3, 7.3, 140.0, 141.0, 0.3012),
           ("drainage_c2_S0.70", "drainage", 2, 0.7, 6.1, 240.5, 248.0, 0.5915),
           ("wetting_c2_S0.30", "wetting", 2, 0.3, 7.3, 340.0, 341.0, 0.3012)])
    times = [0.0, 40.5, 48.0, 141.0, 248.0, 341.0]
    frames = wetpack_render.frames_to_draw(times, wetpack_render.stage_times(new), False)
    got = [(t, stem, title, m) for t, stem, title, m in frames]
    want = [(48.0, "render_drainage_c1_S0.70", "drainage, S_r = 0.59\n(step past the 0.70 stage)", False),
            (141.0, "render_wetting_c1_S0.30", "wetting, S_r = 0.30", False),
            (248.0, "render_drainage_c2_S0.70", "drainage, S_r = 0.59\n(step past the 0.70 stage)", True),
            (341.0, "render_wetting_c2_S0.30", "wetting, S_r = 0.30", True)]
    if got != want:
        failures.append(f"index with snapshot columns: frames {got}, expected {want}")
    # The stage frames (stages/series.xmf): each stage at its own time and S_r.
    frames = wetpack_render.frames_to_draw([0.0, 40.5, 140.0, 240.5, 340.0],
                                           wetpack_render.stage_times(new, frames=True), False)
    want = [(40.5, "render_drainage_c1_S0.70", "drainage, S_r = 0.70", False),
            (140.0, "render_wetting_c1_S0.30", "wetting, S_r = 0.30", False),
            (240.5, "render_drainage_c2_S0.70", "drainage, S_r = 0.70", True),
            (340.0, "render_wetting_c2_S0.30", "wetting, S_r = 0.30", True)]
    if frames != want:
        failures.append(f"stage frames: {frames}, expected {want}")
    old = os.path.join(tmp, "old")
    write(old, "label,phase,cycle,Sr,psi_bar,time",
          [("drainage_c1_S0.70", "drainage", 1, 0.6732, 6.5, 42.0),
           ("wetting_c1_S0.30", "wetting", 1, 0.3374, 6.4, 141.0)])
    frames = wetpack_render.frames_to_draw([0.0, 42.0, 141.0], wetpack_render.stage_times(old), False)
    titles = [title for _, _, title, _ in frames]
    if [t for t, _, _, _ in frames] != [42.0, 141.0] or titles != [
            "drainage, S_r = 0.67\n(step past the 0.70 stage)", "wetting, S_r = 0.34\n(step past the 0.30 stage)"]:
        failures.append(f"index of an earlier version: frames {frames}")
    for f in failures:
        print("FAIL:", f)
    print("%d failures" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
