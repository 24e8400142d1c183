#!/usr/bin/python3
"""Figures from wetpack run directories (paper Figs. 3, 7-8 and the driving-strength study).

Commands
  retention -o OUT.png [--label L]... [--measured FILE.csv]... RUN [RUN ...]
      Retention loop(s): psi_bar = psi d/gamma (y) against S_r (x) from RUN/retention_curve.csv
      (RUN/retention.csv when the run has no curve),
      branches coloured by phase (wetting blue, drainage red), one line style per run, small
      arrows giving the direction. --measured overlays normalised measured points from a CSV
      with columns S_eff (or S), psi_bar, branch (wetting|drainage).
  stages -o OUT.png [--angles-output A.png | --no-angles] RUN
      Fig. 7: the stages of RUN/stages/index.csv (label,phase,cycle,Sr[,psi_bar,time,...]) of the
      last cycle with both phases, drainage in the first row (S_r falling), wetting in the
      second (S_r rising); per stage S_i against z from cells_<label>.csv
      (z,S,psi,sigma_cap,sigma_air) with its mean in z bins, and histograms of sigma_cap and
      of sigma_air (cells where the air acts). Also writes the angle figure (below) to
      angles.png next to OUT (OUT_angles.png unless OUT is stages.png).
  angles -o OUT.png RUN
      Fig. 8: contact-angle distributions of the bridges (bridges_<label>.csv, theta_deg,V,F)
      of the same stages, one panel per phase, one step histogram per stage.
  study -o OUT.png TABLE.csv
      Loop area against driving strength (log x), one line per (loading, angles), from a CSV
      with columns loading,angles,strength,loop_area.

RUN may also name a retention CSV file directly. In every CSV, lines starting with '#' are
comments and the first other line is the header. An existing OUT is kept unless --overwrite
is given. Errors (missing file or column, refused overwrite) print one line naming the file
to stderr and exit with status 2.

Needs only numpy and matplotlib (Agg backend).
"""

import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

PROG = "wetpack_plot"
PSI_BAR_LABEL = r"$\bar{\psi} = \psi\,\bar{d}/\gamma$"
LINE_STYLES = ["-", "--", ":", "-."]


class PlotError(Exception):
    """A user-facing error: printed as one line, exit status 2."""


# ----------------------------------------------------------------------------- input


def read_table(path, required=()):
    """Reads a comma-separated table with a header line; '#' lines and blank lines are skipped.

    Returns (columns, rows): the header names and a list of dicts name -> raw string.
    Raises PlotError naming the file when it is missing, has no header, or lacks a
    column of `required` (each entry a name or a tuple of alternatives).
    """
    if not os.path.isfile(path):
        raise PlotError(f"{path}: no such file")
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    except OSError as exc:
        raise PlotError(f"{path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise PlotError(f"{path}: not a text file") from None
    if not lines:
        raise PlotError(f"{path}: no header line")
    reader = csv.reader(lines)
    header = [h.strip() for h in next(reader)]
    for req in required:
        alts = (req,) if isinstance(req, str) else tuple(req)
        if not any(a in header for a in alts):
            raise PlotError(f"{path}: missing column {' or '.join(repr(a) for a in alts)}"
                            f" (header: {','.join(header)})")
    rows = []
    for fields in reader:
        fields = [f.strip() for f in fields]
        rows.append({name: (fields[i] if i < len(fields) else "")
                     for i, name in enumerate(header)})
    return header, rows


def to_float(text):
    """A float from a CSV field; empty or malformed fields become NaN."""
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def to_int(text, default=-1):
    value = to_float(text)
    return int(value) if math.isfinite(value) else default


def numeric_column(rows, name):
    return np.array([to_float(r.get(name, "")) for r in rows], dtype=float)


def check_output(out, overwrite):
    """Refuses an existing OUT unless overwrite, and a missing output directory."""
    if os.path.exists(out) and not overwrite:
        raise PlotError(f"{out}: exists; not overwritten (use --overwrite)")
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise PlotError(f"{out}: output directory {parent} does not exist")


def save(fig, out):
    """Writes the figure as PNG through a temporary file, so OUT is never left half-written."""
    tmp = f"{out}.tmp{os.getpid()}.png"
    try:
        fig.savefig(tmp, format="png", dpi=120)
        os.replace(tmp, out)
    except OSError as exc:
        raise PlotError(f"{out}: cannot write ({exc.strerror})") from None
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)


# ----------------------------------------------------------------------------- retention


def retention_path(run, curve=True):
    """A CSV named directly, else the run's retention_curve.csv (the steps and the points
    inside them, -output_curve_dSr) when it has one and `curve`, else its retention.csv."""
    if os.path.isfile(run) and run.endswith(".csv"):
        return run
    path = os.path.join(run, "retention_curve.csv")
    return path if curve and os.path.isfile(path) else os.path.join(run, "retention.csv")


def run_name(run):
    path = os.path.normpath(run)
    if os.path.isfile(path):
        path = os.path.dirname(os.path.abspath(path))
    return os.path.basename(os.path.abspath(path)) or path


def read_branches(path):
    """Branches of a retention CSV: consecutive rows of one (phase, cycle), in file order.

    Returns a list of dicts phase, cycle, S, psi_bar with non-finite points dropped and
    empty branches left out.
    """
    _, rows = read_table(path, required=("phase", "cycle", "Sr", "psi_bar"))
    branches = []
    key = None
    for r in rows:
        k = (r["phase"].lower(), to_int(r["cycle"]))
        if k != key:
            branches.append({"phase": k[0], "cycle": k[1], "S": [], "psi_bar": []})
            key = k
        branches[-1]["S"].append(to_float(r["Sr"]))
        branches[-1]["psi_bar"].append(to_float(r["psi_bar"]))
    result = []
    for b in branches:
        s, p = np.array(b["S"]), np.array(b["psi_bar"])
        ok = np.isfinite(s) & np.isfinite(p)
        if ok.any():
            result.append({**b, "S": s[ok], "psi_bar": p[ok]})
    return result


def phase_colour(phase, run_index, n_runs):
    """Wetting blue-ish, drainage red-ish, other grey; darker shades for later runs."""
    shade = 0.85 if n_runs == 1 else 0.95 - 0.45 * run_index / max(n_runs - 1, 1)
    if phase == "wetting":
        return plt.get_cmap("Blues")(shade)
    if phase == "drainage":
        return plt.get_cmap("Reds")(shade)
    return plt.get_cmap("Greys")(shade)


def add_arrows(ax, s, p, colour, xspan, yspan):
    """Arrows along a branch (one per ~0.35 of normalised arc length, at least one)."""
    if len(s) < 2:
        return
    xn, yn = (s - s.min()) / xspan, (p - p.min()) / yspan
    seg = np.hypot(np.diff(xn), np.diff(yn))
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    total = arc[-1]
    if total <= 1e-9:
        return
    n_arrows = max(1, int(total / 0.35))
    step = min(0.04, 0.25 * total)
    for k in range(n_arrows):
        a0 = total * (k + 0.5) / n_arrows - 0.5 * step
        a1 = a0 + step
        x0, y0 = np.interp(a0, arc, s), np.interp(a0, arc, p)
        x1, y1 = np.interp(a1, arc, s), np.interp(a1, arc, p)
        if (x0, y0) == (x1, y1):
            continue
        ax.annotate("", xy=(x1, y1), xytext=(x0, y0),
                    arrowprops=dict(arrowstyle="-|>", color=colour, lw=1.2,
                                    mutation_scale=12, shrinkA=0, shrinkB=0))


def read_measured(path):
    header, rows = read_table(path, required=(("S_eff", "S"), "psi_bar", "branch"))
    scol = "S_eff" if "S_eff" in header else "S"
    out = {"wetting": ([], []), "drainage": ([], [])}
    for line_no, r in enumerate(rows, start=1):
        branch = r["branch"].lower()
        if branch not in out:
            raise PlotError(f"{path}: data row {line_no}: unknown branch '{r['branch']}'"
                            " (expected wetting or drainage)")
        s, p = to_float(r[scol]), to_float(r["psi_bar"])
        if math.isfinite(s) and math.isfinite(p):
            out[branch][0].append(s)
            out[branch][1].append(p)
    return out


def cmd_retention(args):
    if len(args.label) > len(args.runs):
        raise PlotError(f"{args.output}: {len(args.label)} --label for {len(args.runs)} runs")
    runs = []
    for i, run in enumerate(args.runs):
        path = retention_path(run)
        label = args.label[i] if i < len(args.label) else run_name(run)
        runs.append((label, read_branches(path), path))
    measured = [(m, read_measured(m)) for m in args.measured]

    all_s = [b["S"] for _, bs, _ in runs for b in bs]
    all_p = [b["psi_bar"] for _, bs, _ in runs for b in bs]
    for _, m in measured:
        for s, p in m.values():
            all_s.append(np.array(s))
            all_p.append(np.array(p))
    all_s = np.concatenate(all_s) if all_s else np.array([])
    all_p = np.concatenate(all_p) if all_p else np.array([])
    xspan = max(np.ptp(all_s), 1e-12) if all_s.size else 1.0
    yspan = max(np.ptp(all_p), 1e-12) if all_p.size else 1.0

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    handles = []
    n_runs = len(runs)
    for i, (label, branches, path) in enumerate(runs):
        style = LINE_STYLES[i % len(LINE_STYLES)]
        if not branches:
            print(f"{PROG}: warning: {path}: no finite (Sr, psi_bar) points", file=sys.stderr)
        for b in branches:
            colour = phase_colour(b["phase"], i, n_runs)
            ax.plot(b["S"], b["psi_bar"], linestyle=style, color=colour, lw=1.5)
            add_arrows(ax, b["S"], b["psi_bar"], colour, xspan, yspan)
        handles.append(Line2D([], [], color="0.2", linestyle=style, label=label))
    handles.append(Line2D([], [], color=phase_colour("wetting", 0, 1), label="wetting"))
    handles.append(Line2D([], [], color=phase_colour("drainage", 0, 1), label="drainage"))
    for path, m in measured:
        name = os.path.splitext(os.path.basename(path))[0]
        for branch, marker in (("wetting", "o"), ("drainage", "s")):
            s, p = m[branch]
            if s:
                h = ax.scatter(s, p, marker=marker, facecolors="none", s=22,
                               edgecolors=phase_colour(branch, 0, 1),
                               label=f"measured {name}: {branch}")
                handles.append(h)
    if not all_s.size:
        ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center")
    ax.set_xlabel(r"$S_r$")
    ax.set_ylabel(PSI_BAR_LABEL)
    ax.set_xlim(0.0, 1.0)
    ax.grid(True, alpha=0.3)
    ax.legend(handles=handles, fontsize=8, loc="best")
    fig.tight_layout()
    save(fig, args.output)


# ----------------------------------------------------------------------------- stages


def histogram(ax, values, bins, colour, label=None, alpha=0.6):
    values = values[np.isfinite(values)]
    if values.size:
        ax.hist(values, bins=bins, density=True, color=colour, alpha=alpha, label=label)
    return values.size


def read_stage_data(run):
    """Stages of RUN/stages/index.csv with their cell and bridge tables: list of
    (stage row, cells rows, bridges rows)."""
    stages_dir = os.path.join(run, "stages")
    if not os.path.isdir(stages_dir):
        raise PlotError(f"{stages_dir}: no such directory")
    index = os.path.join(stages_dir, "index.csv")
    _, stages = read_table(index, required=("label", "phase", "cycle", "Sr"))
    if not stages:
        raise PlotError(f"{index}: lists no stages")
    data = []
    for st in stages:
        cells_path = os.path.join(stages_dir, f"cells_{st['label']}.csv")
        bridges_path = os.path.join(stages_dir, f"bridges_{st['label']}.csv")
        _, cells = read_table(cells_path, required=("z", "S", "sigma_cap", "sigma_air"))
        _, bridges = read_table(bridges_path, required=("theta_deg",))
        data.append((st, cells, bridges))
    return data


def select_stages(data):
    """The stages of Fig. 7: drainage (S_r falling) then wetting (S_r rising) of the last
    cycle that has both, each phase's stages in the order the sample passed them. A phase
    missing from that cycle comes from the last cycle that has it. Returns a list of
    (phase, [stage tuples]) with empty phases left out."""
    cycles = {}
    for item in data:
        cycles.setdefault(to_int(item[0]["cycle"]), set()).add(item[0]["phase"].lower())
    both = [c for c, ph in cycles.items() if {"drainage", "wetting"} <= ph]
    rows = []
    for phase, sign in (("drainage", -1.0), ("wetting", 1.0)):
        have = [c for c, ph in cycles.items() if phase in ph]
        if not have:
            continue
        cycle = max(both) if both else max(have)
        if phase not in cycles[cycle]:
            cycle = max(have)
        chosen = [d for d in data if d[0]["phase"].lower() == phase and to_int(d[0]["cycle"]) == cycle]
        chosen.sort(key=lambda d: sign * to_float(d[0]["Sr"]))
        rows.append((phase, chosen))
    other = [d for d in data if d[0]["phase"].lower() not in ("drainage", "wetting")]
    if other:
        rows.append(("other", other))
    return rows


def magnitude_bins(values, n):
    """n bins, equal in log |value|, from the 0.5 % quantile of the non-zero finite magnitudes
    (very small outliers left out) to just above the largest."""
    mags = np.abs(values[np.isfinite(values)])
    mags = mags[mags > 0]
    if not mags.size:
        return np.logspace(-3, 0, n + 1)
    lo, hi = np.percentile(mags, 0.5), 1.05 * mags.max()
    if hi <= lo * 1.01:
        lo, hi = lo / 2, hi * 2
    return np.logspace(np.log10(lo), np.log10(hi), n + 1)


def stage_title(letter, st):
    sr = to_float(st["Sr"])
    sr_text = f"{sr:.2f}" if math.isfinite(sr) else "?"
    return f"({letter}) {st['phase']}, cycle {st['cycle']}, $S_r$ = {sr_text}"


def profile_panel(ax, cells, z_range):
    """S_i of every cell against its height z, coloured by S_i, with the mean in z bins."""
    z, s = numeric_column(cells, "z"), numeric_column(cells, "S")
    ok = np.isfinite(z) & np.isfinite(s)
    sc = ax.scatter(s[ok], z[ok], c=s[ok], cmap="viridis_r", vmin=0.0, vmax=1.0, s=4,
                    edgecolors="none")
    if ok.sum() > 10:
        edges = np.linspace(z_range[0], z_range[1], 21)
        idx = np.clip(np.digitize(z[ok], edges) - 1, 0, 19)
        mean = [s[ok][idx == k].mean() if (idx == k).any() else np.nan for k in range(20)]
        ax.plot(mean, 0.5 * (edges[1:] + edges[:-1]), color="k", lw=1.2, label="mean")
    else:
        ax.text(0.5, 0.5, "no cells", transform=ax.transAxes, ha="center")
    ax.set_xlim(-0.02, 1.02)
    ax.set_ylim(*z_range)
    ax.set_xlabel(r"$S_i$")
    return sc


def sigma_panel(ax, cells, bins):
    """Histograms of the magnitudes of the per-cell mean capillary and air stresses (log
    axis; the air stress only in the cells where it acts), as fractions of all cells, so a
    few cells with air stay a few cells."""
    cap = np.abs(numeric_column(cells, "sigma_cap"))
    air = np.abs(numeric_column(cells, "sigma_air"))
    n_cells = max(len(cells), 1)
    drawn = False
    for values, colour, label in ((cap[np.isfinite(cap) & (cap > 0)], "tab:blue", r"$|\sigma^{cap}|$"),
                                  (air[np.isfinite(air) & (air > 0)], "tab:orange", r"$|\sigma^{air}|$")):
        if values.size:
            ax.hist(values, bins=bins, weights=np.full(values.size, 1.0 / n_cells), color=colour,
                    alpha=0.6, label=f"{label} ({values.size} cells)")
            drawn = True
    ax.set_xscale("log")
    ax.set_xlim(bins[0], bins[-1])
    ax.set_xlabel(r"$|\sigma|$ ($-\mathrm{tr}/3$)")
    ax.tick_params(axis="y", labelsize=7)
    if drawn:
        ax.legend(fontsize=7, loc="upper left")
    else:
        ax.text(0.5, 0.5, "no cells", transform=ax.transAxes, ha="center")


def cmd_stages(args):
    data = read_stage_data(args.run)
    rows = select_stages(data)
    ncols = max(len(r[1]) for r in rows)
    fig = plt.figure(figsize=(4.2 * ncols + 0.8, 4.2 * len(rows)), layout="constrained")
    grid = fig.add_gridspec(len(rows), 2 * ncols, width_ratios=[1.0, 1.3] * ncols)
    used = [d for _, r in rows for d in r]
    all_z = np.concatenate([numeric_column(c, "z") for _, c, _ in used])
    all_z = all_z[np.isfinite(all_z)]
    z_range = (all_z.min(), all_z.max()) if all_z.size else (0.0, 1.0)
    sigma = np.concatenate([np.concatenate([numeric_column(c, "sigma_cap"),
                                            numeric_column(c, "sigma_air")]) for _, c, _ in used])
    bins = magnitude_bins(sigma, 40)
    letters = iter("abcdefghijklmnopqrstuvwxyz")
    scatter = None
    for i, (_, stages) in enumerate(rows):
        for j, (st, cells, _) in enumerate(stages):
            prof = fig.add_subplot(grid[i, 2 * j])
            hist = fig.add_subplot(grid[i, 2 * j + 1])
            scatter = profile_panel(prof, cells, z_range)
            sigma_panel(hist, cells, bins)
            prof.set_title(stage_title(next(letters), st), fontsize=9, loc="left")
            if j == 0:
                prof.set_ylabel("z")
                hist.set_ylabel("fraction of cells", fontsize=8)
    if scatter is not None:
        fig.colorbar(scatter, ax=fig.axes, label=r"$S_i$", shrink=0.6, pad=0.01)
    fig.suptitle("Water distribution and per-cell stresses (Fig. 7)", fontsize=11)
    save(fig, args.output)
    if not args.no_angles:
        angles_figure(rows, angles_output(args))


def angles_output(args):
    """Where the contact-angle figure of `stages` goes: --angles-output, else angles.png next
    to OUT when OUT is called stages.png, else OUT_angles.png."""
    if args.angles_output:
        path = args.angles_output
    elif os.path.basename(args.output) == "stages.png":
        path = os.path.join(os.path.dirname(args.output), "angles.png")
    else:
        path = os.path.splitext(args.output)[0] + "_angles.png"
    check_output(path, args.overwrite)
    return path


def angles_figure(rows, out):
    """Fig. 8: contact-angle distributions of the bridges, one panel per phase, the stages of
    a phase stacked top to bottom in the order the sample passed them (fraction per bin)."""
    theta = np.concatenate([numeric_column(b, "theta_deg") for _, r in rows for _, _, b in r])
    theta = theta[np.isfinite(theta)]
    lo, hi = (theta.min(), theta.max()) if theta.size else (0.0, 90.0)
    bins = np.linspace(lo - 1e-9, hi + 1e-9, 34)
    hists = {}
    for _, stages in rows:
        for st, _, bridges in stages:
            v = numeric_column(bridges, "theta_deg")
            v = v[np.isfinite(v)]
            hists[st["label"]] = (np.histogram(v, bins=bins)[0] / v.size if v.size else None, v.size,
                                  v.mean() if v.size else math.nan)
    top = max([h.max() for h, _, _ in hists.values() if h is not None] or [1.0])
    height = max(len(r[1]) for r in rows)
    fig, axes = plt.subplots(1, len(rows), figsize=(5.0 * len(rows), 1.0 + 1.3 * height),
                             squeeze=False, layout="constrained", sharey=True)
    cmap = plt.get_cmap("viridis_r")
    for k, (phase, stages) in enumerate(rows):
        ax = axes[0][k]
        for level, (st, _, _) in enumerate(reversed(stages)):
            h, n, mean = hists[st["label"]]
            sr = to_float(st["Sr"])
            colour = cmap(sr if math.isfinite(sr) else 0.5)
            ax.axhline(level, color="0.7", lw=0.6)
            text = f"$S_r$ = {sr:.2f}, cycle {st['cycle']}: {n} bridges, mean {mean:.1f}°"
            if h is not None:
                ax.stairs(level + 0.9 * h / top, bins, baseline=level, fill=True, color=colour,
                          alpha=0.85)
            else:
                text += " (none)"
            ax.text(0.5, level + 0.75, text, transform=ax.get_yaxis_transform(), ha="center",
                    fontsize=8)
        ax.set_yticks([])
        ax.set_ylim(-0.1, height)
        ax.set_xlim(bins[0], bins[-1])
        order = "falling" if phase == "drainage" else "rising"
        ax.set_title(f"({chr(ord('a') + k)}) {phase} (first stage on top, $S_r$ {order})",
                     fontsize=9, loc="left")
        ax.set_xlabel(r"contact angle $\theta$ [deg]")
    axes[0][0].set_ylabel("fraction of bridges per bin")
    fig.suptitle("Contact angles of the capillary bridges (Fig. 8)", fontsize=11)
    save(fig, out)


def cmd_angles(args):
    rows = select_stages(read_stage_data(args.run))
    angles_figure(rows, args.output)


# ----------------------------------------------------------------------------- study


def cmd_study(args):
    _, rows = read_table(args.table, required=("loading", "angles", "strength", "loop_area"))
    groups = {}
    dropped = 0
    for r in rows:
        x, y = to_float(r["strength"]), to_float(r["loop_area"])
        if not (math.isfinite(x) and x > 0 and math.isfinite(y)):
            dropped += 1
            continue
        groups.setdefault((r["loading"], r["angles"]), []).append((x, y))
    if dropped:
        print(f"{PROG}: warning: {args.table}: {dropped} row(s) without a positive strength "
              "and finite loop_area left out", file=sys.stderr)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    angles = sorted({k[1] for k in groups})
    colours = {a: plt.get_cmap("tab10")(i % 10) for i, a in enumerate(angles)}
    styles = {"boundary": ("-", "o"), "homogeneous": ("--", "s")}
    for (loading, ang), pts in sorted(groups.items()):
        pts.sort()
        xs, ys = zip(*pts)
        ls, mk = styles.get(loading, (":", "^"))
        ax.plot(xs, ys, linestyle=ls, marker=mk, color=colours[ang],
                label=f"{loading}, θ {ang.replace('-', '–')}°")
    if groups:
        ax.set_xscale("log")
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center")
    ax.set_xlabel("driving strength")
    ax.set_ylabel("loop area")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    save(fig, args.output)


# ----------------------------------------------------------------------------- main


# ----------------------------------------------------------------------------- mechanics


MECH_COLUMNS = ("Sr", "phase", "Theta", "p_eff", "p_cap", "p_air", "p_net", "chi", "porosity",
                "void_ratio", "volumetric_strain", "axial_strain")


def cmd_mechanics(args):
    """Coupled mechanics of a run: porosity, stresses, Bishop's chi, the shrinkage curve and the
    box strains against S_r (README "Coupled mechanics")."""
    _, rows = read_table(retention_path(args.run, curve=False), MECH_COLUMNS)
    S = numeric_column(rows, "Sr")
    n = numeric_column(rows, "porosity")
    e = numeric_column(rows, "void_ratio")
    # Water content by volume of solids: w = V_w / V_s = Theta / (1 - n) (equal densities).
    w = numeric_column(rows, "Theta") / (1.0 - n)
    phases = [r["phase"] for r in rows]
    fig, ax = plt.subplots(2, 3, figsize=(13, 7.5))

    def by_phase(a, x, y, label=None, style="-"):
        for ph, colour in (("drainage", "tab:red"), ("wetting", "tab:blue")):
            mask = np.array([p == ph for p in phases])
            if mask.any():
                yy = np.where(mask, y, np.nan)
                a.plot(x, yy, style, color=colour, lw=1.2,
                       label=f"{label} ({ph})" if label else ph)

    by_phase(ax[0, 0], S, n)
    ax[0, 0].set(xlabel="S_r", ylabel="porosity", title="porosity")
    ax[0, 0].legend(fontsize=8)
    for name, style in (("p_eff", "-"), ("p_cap", "--"), ("p_net", ":")):
        ax[0, 1].plot(S, numeric_column(rows, name), style, lw=1.2, label=name)
    ax[0, 1].set(xlabel="S_r", ylabel="mean stress (compression +)", title="stresses (eq. 6)")
    ax[0, 1].legend(fontsize=8)
    by_phase(ax[0, 2], S, numeric_column(rows, "chi"))
    ax[0, 2].plot([0, 1], [0, 1], color="0.7", lw=0.8, label="chi = S_r")
    ax[0, 2].set(xlabel="S_r", ylabel="chi", title="Bishop's chi = (p_eff - p_net) / psi")
    ax[0, 2].legend(fontsize=8)
    by_phase(ax[1, 0], w, e)
    ax[1, 0].set(xlabel="water content w = V_w / V_s", ylabel="void ratio e", title="shrinkage curve")
    ax[1, 0].legend(fontsize=8)
    by_phase(ax[1, 1], S, 100 * numeric_column(rows, "axial_strain"), "axial")
    by_phase(ax[1, 1], S, 100 * numeric_column(rows, "volumetric_strain"), "volumetric", "--")
    ax[1, 1].set(xlabel="S_r", ylabel="strain % (compression +)", title="box strains")
    ax[1, 1].legend(fontsize=7)
    ax[1, 2].plot(S, numeric_column(rows, "p_air"), lw=1.2)
    ax[1, 2].set(xlabel="S_r", ylabel="p_air", title="entrapped-air stress")
    fig.suptitle(run_name(args.run))
    fig.tight_layout()
    save(fig, args.output)


def parser():
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp):
        sp.add_argument("-o", "--output", required=True, help="PNG file to write")
        sp.add_argument("--overwrite", action="store_true", help="replace an existing OUT")

    r = sub.add_parser("retention", help="retention loop(s), Fig. 3 style")
    common(r)
    r.add_argument("--label", action="append", default=[], help="legend name, one per RUN")
    r.add_argument("--measured", action="append", default=[],
                   help="CSV of measured points: S_eff (or S), psi_bar, branch")
    r.add_argument("runs", nargs="+", metavar="RUN")
    r.set_defaults(func=cmd_retention)

    s = sub.add_parser("stages", help="per-stage profiles and stress histograms (Fig. 7), "
                       "and the contact-angle figure (Fig. 8)")
    common(s)
    s.add_argument("--angles-output", default="",
                   help="contact-angle figure (default: angles.png next to OUT)")
    s.add_argument("--no-angles", action="store_true", help="do not write the angle figure")
    s.add_argument("run", metavar="RUN")
    s.set_defaults(func=cmd_stages)

    a = sub.add_parser("angles", help="contact-angle histograms per stage, Fig. 8 style")
    common(a)
    a.add_argument("run", metavar="RUN")
    a.set_defaults(func=cmd_angles)

    m = sub.add_parser("mechanics", help="porosity, stresses, chi, shrinkage curve and strains "
                       "of a coupled run")
    common(m)
    m.add_argument("run", metavar="RUN")
    m.set_defaults(func=cmd_mechanics)

    t = sub.add_parser("study", help="loop area against driving strength")
    common(t)
    t.add_argument("table", metavar="TABLE.csv")
    t.set_defaults(func=cmd_study)
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    try:
        check_output(args.output, args.overwrite)
        args.func(args)
    except PlotError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
