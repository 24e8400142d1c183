#!/usr/bin/pvbatch
"""Renders a wetpack run's grains with ParaView, as in the paper's Fig. 7 (pvbatch/pvpython).

Usage (optional Debian packages paraview, python3-paraview, xvfb):
  xvfb-run -a pvbatch src/plot/wetpack_render.py RUN [-o OUTDIR] [--all] [--size W H]
      [--reader Xdmf3ReaderS|Xdmf3ReaderT|XDMFReader]

RUN is a run directory with snapshots/series.xmf (and stages/index.csv). Each stage of
stages/index.csv is drawn from its frame in stages/series.xmf (the state at the stage's S_r,
inside the step that passed it: what the stage tables hold); a run of an earlier version has
no frames, and its stage snapshots in snapshots/series.xmf are drawn instead (the state at the
end of the step that passed the stage; the title says when its S_r is not the stage's). A
frame is the column seen from the side (x across, z up): each grain a sphere of its radius, coloured by the
saturation S of its cell on a fixed 0-1 scale, one PNG per stage, OUTDIR/render_<label>.png
(OUTDIR defaults to RUN/render). With --all every frame is drawn (frame_<k>.png). When
matplotlib is importable, the stage images are also put side by side, drainage then wetting,
in OUTDIR/render_stages.png. Errors print one line naming the file and exit with status 2.
"""

import argparse
import csv
import os
import sys

PROG = "wetpack_render"


class RenderError(Exception):
    """A user-facing error: one line, exit status 2."""


def stage_times(run, frames=False):
    """(time, label, phase, Sr) of each stage in RUN/stages/index.csv (empty if absent). With
    `frames`: the stage's own, the state at its S_r inside the step that passed it (what its
    tables and stages/frame_<label>.h5 hold, columns time and Sr). Else its snapshot's, the
    state at that step's end (columns snapshot_time, snapshot_Sr; in files of earlier versions,
    which have neither frames nor those columns, time and Sr are the snapshot's)."""
    path = os.path.join(run, "stages", "index.csv")
    if not os.path.isfile(path):
        return []
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    out = []
    for r in rows:
        try:
            t = r["time"] if frames else (r.get("snapshot_time") or r["time"])
            sr = r["Sr"] if frames else (r.get("snapshot_Sr") or r["Sr"])
            out.append((float(t), r["label"], r["phase"], float(sr)))
        except (KeyError, ValueError):
            raise RenderError(f"{path}: expected columns label,phase,...,Sr,...,time") from None
    return out


def frames_to_draw(times, stages, draw_all):
    """(time, output stem, title, in_montage) per frame to render. The montage holds the
    stages of the last cycle that has both a drainage and a wetting stage (Fig. 7's six)."""
    if draw_all or not stages:
        return [(t, f"frame_{k:04d}", f"t = {t:.6g}", False) for k, t in enumerate(times)]
    cycle_of = lambda label: label.split("_c")[-1].split("_")[0]  # noqa: E731
    phases = {}
    for _, label, phase, _ in stages:
        phases.setdefault(cycle_of(label), set()).add(phase)
    both = [c for c, ph in phases.items() if {"drainage", "wetting"} <= ph]
    last = max(both, key=int) if both else None
    out = []
    for t_stage, label, phase, sr in stages:
        match = [t for t in times if abs(t - t_stage) <= 1e-9 * max(1.0, abs(t_stage))]
        if match:
            title = f"{phase}, S_r = {sr:.2f}"
            asked = label.rsplit("_S", 1)[-1]
            try:
                if abs(float(asked) - sr) >= 0.005:
                    title += f"\n(step past the {asked} stage)"
            except ValueError:
                pass
            out.append((match[0], f"render_{label}", title, cycle_of(label) == last))
    return out


def build_pipeline(series, reader_name, size):
    """Reader, sphere glyphs scaled by radius and coloured by S, side camera. Returns
    (view, reader, times)."""
    import paraview.simple as pv

    # The legacy reader's property is FileNames (ParaView 5.11), the Xdmf3 readers' FileName.
    key = "FileNames" if reader_name == "XDMFReader" else "FileName"
    reader = getattr(pv, reader_name)(**{key: [series]})
    reader.UpdatePipelineInformation()
    times = list(reader.TimestepValues) if reader.TimestepValues else [0.0]
    glyph = pv.Glyph(Input=reader, GlyphType="Sphere")
    glyph.ScaleArray = ["POINTS", "radius"]
    glyph.ScaleFactor = 2.0  # the sphere source has radius 0.5: 2 * radius scales it to R
    glyph.GlyphMode = "All Points"
    glyph.OrientationArray = ["POINTS", "No orientation array"]
    glyph.GlyphType.ThetaResolution = 16
    glyph.GlyphType.PhiResolution = 12
    view = pv.CreateView("RenderView")
    view.ViewSize = list(size)
    view.Background = [1.0, 1.0, 1.0]
    view.OrientationAxesVisibility = 0
    try:
        view.UseColorPaletteForBackground = 0
    except AttributeError:
        pass
    display = pv.Show(glyph, view)
    pv.ColorBy(display, ("POINTS", "S"))
    lut = pv.GetColorTransferFunction("S")
    lut.ApplyPreset("Viridis (matplotlib)", True)
    lut.InvertTransferFunction()
    lut.RescaleTransferFunction(0.0, 1.0)
    lut.AutomaticRescaleRangeMode = "Never"
    bar = pv.GetScalarBar(lut, view)
    bar.Title = "S"
    bar.ComponentTitle = ""
    bar.TitleColor = bar.LabelColor = [0.1, 0.1, 0.1]
    bar.WindowLocation = "Any Location"
    bar.Orientation = "Horizontal"
    bar.Position = [0.12, 0.015]
    bar.ScalarBarLength = 0.76
    bar.RangeLabelFormat = "%.1f"
    bar.LabelFormat = "%.1f"
    bar.TitleFontSize = 14
    bar.LabelFontSize = 12
    display.SetScalarBarVisibility(view, True)
    pv.Render(view)  # the first render resets the camera; side_camera sets it afterwards
    return view, reader, times


def side_camera(view, reader):
    """Looks along +y at the column: x across, z up, the whole column in the upper 88 % of the
    image (the colour bar sits below it)."""
    import paraview.simple as pv

    bounds = reader.GetDataInformation().GetBounds()
    cx, cy, cz = [(bounds[2 * k] + bounds[2 * k + 1]) / 2 for k in range(3)]
    height = bounds[5] - bounds[4] + 1.0  # grain centres, plus one diameter
    width = bounds[1] - bounds[0] + 1.0
    aspect = view.ViewSize[0] / view.ViewSize[1]
    scale = max(0.5 * height / 0.86, 0.5 * 1.08 * width / aspect)  # half the visible height
    view.CameraParallelProjection = 1
    view.CameraFocalPoint = [cx, cy, cz - 0.11 * scale]
    view.CameraPosition = [cx, cy - 4.0 * height, cz - 0.11 * scale]
    view.CameraViewUp = [0.0, 0.0, 1.0]
    view.CameraParallelScale = scale
    pv.Render(view)


def montage(pngs, out):
    """Stage images side by side with their titles (matplotlib), if it is importable."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.image as mpimg
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    fig, axes = plt.subplots(1, len(pngs), figsize=(1.9 * len(pngs), 6.2), squeeze=False)
    for ax, (path, title) in zip(axes[0], pngs):
        ax.imshow(mpimg.imread(path))
        ax.set_title(title.replace("S_r", "$S_r$"), fontsize=8)
        ax.axis("off")
    fig.suptitle("Grains coloured by the saturation S of their cell (side view)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return True


def main(argv=None):
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("run", metavar="RUN")
    p.add_argument("-o", "--outdir", default="")
    p.add_argument("--all", action="store_true", help="render every frame, not only the stages")
    p.add_argument("--size", nargs=2, type=int, default=[400, 1200], metavar=("W", "H"))
    p.add_argument("--reader", default="Xdmf3ReaderS",
                   choices=["Xdmf3ReaderS", "Xdmf3ReaderT", "XDMFReader"])
    args = p.parse_args(argv)
    try:
        # The stage frames (the states at the stages' S_r) when the run has them, else the
        # stage snapshots of the run's series.
        series = os.path.join(args.run, "stages", "series.xmf")
        frames_series = not args.all and os.path.isfile(series)
        if not frames_series:
            series = os.path.join(args.run, "snapshots", "series.xmf")
        if not os.path.isfile(series):
            raise RenderError(f"{series}: no such file")
        outdir = args.outdir or os.path.join(args.run, "render")
        os.makedirs(outdir, exist_ok=True)
        import paraview.simple as pv

        view, reader, times = build_pipeline(series, args.reader, args.size)
        frames = frames_to_draw(times, stage_times(args.run, frames_series), args.all)
        if not frames:
            raise RenderError(f"{series}: no frame at the times of stages/index.csv (use --all)")
        written = []
        for k, (t, stem, title, in_montage) in enumerate(frames):
            view.ViewTime = t
            if k == 0:
                side_camera(view, reader)
            path = os.path.join(outdir, stem + ".png")
            pv.SaveScreenshot(path, view, ImageResolution=list(args.size))
            if in_montage:
                written.append((path, title))
            print(path)
        if len(written) > 1:
            combined = os.path.join(outdir, "render_stages.png")
            if montage(written, combined):
                print(combined)
    except RenderError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    status = main()
    sys.stdout.flush()
    sys.stderr.flush()
    # Leave without VTK's tear-down: under Xvfb it can end in a GLXBadContext X error (and
    # exit status 1) after every image has been written.
    os._exit(status)
