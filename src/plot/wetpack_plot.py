#!/usr/bin/python3
"""Figures from wetpack run directories (paper Figs. 3, 7-8 and the driving-strength study).

Commands
  retention -o OUT.png [--label L]... [--measured FILE.csv]... RUN [RUN ...]
      Retention loop(s): psi_bar = psi d/gamma (y) against S_r (x) from RUN/retention.csv,
      branches coloured by phase (wetting blue, drainage red), one line style per run, small
      arrows giving the direction. --measured overlays normalised measured points from a CSV
      with columns S_eff (or S), psi_bar, branch (wetting|drainage).
  stages -o OUT.png RUN
      One column per stage of RUN/stages/index.csv (label,phase,cycle,Sr[,psi_bar,time]):
      S_i against z from cells_<label>.csv (z,S,psi,sigma_cap,sigma_air), histograms of
      sigma_cap and sigma_air, histogram of bridge contact angles from bridges_<label>.csv
      (theta_deg,V,F).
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


def retention_path(run):
    return run if os.path.isfile(run) and run.endswith(".csv") else os.path.join(run, "retention.csv")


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


def cmd_stages(args):
    stages_dir = os.path.join(args.run, "stages")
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

    n = len(data)
    fig, axes = plt.subplots(3, n, figsize=(2.8 * n + 1.2, 8.0), squeeze=False,
                             layout="constrained")
    sigma_all = np.concatenate([np.concatenate([numeric_column(c, "sigma_cap"),
                                                numeric_column(c, "sigma_air")])
                                for _, c, _ in data])
    sigma_all = sigma_all[np.isfinite(sigma_all)]
    sig_bins = (np.linspace(sigma_all.min(), sigma_all.max() + 1e-12, 31)
                if sigma_all.size else 30)
    theta_all = np.concatenate([numeric_column(b, "theta_deg") for _, _, b in data])
    theta_all = theta_all[np.isfinite(theta_all)]
    th_bins = (np.linspace(theta_all.min(), theta_all.max() + 1e-9, 25)
               if theta_all.size else 25)
    scatter = None
    for j, (st, cells, bridges) in enumerate(data):
        z, s = numeric_column(cells, "z"), numeric_column(cells, "S")
        ok = np.isfinite(z) & np.isfinite(s)
        top, mid, bot = axes[0][j], axes[1][j], axes[2][j]
        scatter = top.scatter(s[ok], z[ok], c=s[ok], cmap="viridis_r", vmin=0.0, vmax=1.0,
                              s=6, edgecolors="none")
        top.set_xlim(-0.02, 1.02)
        top.set_xlabel(r"$S_i$")
        sr = to_float(st["Sr"])
        sr_text = f"{sr:.2f}" if math.isfinite(sr) else "?"
        top.set_title(f"{st['phase']}, cycle {st['cycle']}\n$S_r$ = {sr_text}", fontsize=9)
        if not ok.any():
            top.text(0.5, 0.5, "no cells", transform=top.transAxes, ha="center")
        n_cap = histogram(mid, numeric_column(cells, "sigma_cap"), sig_bins, "tab:blue",
                          r"$\sigma^{cap}$")
        n_air = histogram(mid, numeric_column(cells, "sigma_air"), sig_bins, "tab:orange",
                          r"$\sigma^{air}$")
        mid.set_xlabel(r"$\sigma$ ($-\mathrm{tr}/3$)")
        if n_cap or n_air:
            mid.legend(fontsize=7)
        else:
            mid.text(0.5, 0.5, "no cells", transform=mid.transAxes, ha="center")
        if not histogram(bot, numeric_column(bridges, "theta_deg"), th_bins, "tab:green",
                         alpha=0.8):
            bot.text(0.5, 0.5, "no bridges", transform=bot.transAxes, ha="center")
        bot.set_xlabel(r"contact angle $\theta$ [deg]")
        if j == 0:
            top.set_ylabel("z")
            mid.set_ylabel("probability density")
            bot.set_ylabel("probability density")
    if scatter is not None:
        fig.colorbar(scatter, ax=list(axes[0]), label=r"$S_i$", fraction=0.05, pad=0.02)
    save(fig, args.output)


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

    s = sub.add_parser("stages", help="per-stage profiles and histograms, Figs. 7-8 style")
    common(s)
    s.add_argument("run", metavar="RUN")
    s.set_defaults(func=cmd_stages)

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
