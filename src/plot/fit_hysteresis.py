#!/usr/bin/python3
"""Continuum hysteresis parameters from a wetpack run: van Genuchten main drainage and
wetting curves fitted to the 0.1-0.9 loop, converted to SI and written in the parameter
names of MOOSE PorousFlow (hysteretic capillary pressure), PFLOTRAN and HYDRUS.

    fit_hysteresis.py RUN_DIR [--material NAME | --d-mean M --gamma N/m --rho KG/M3]
                      [--s-res X | --s-res-bounds LO,HI] [--s-max X] [--shared-n]
                      [--fit-window 0.1,0.9] [--out DIR] [--no-plot]

RUN_DIR is a run directory (its retention_curve.csv, else its retention.csv, holds the fitted
loop) or a scene directory whose sub-directories w<Smin>-<Smax>_t<a>-<b>/ hold the windows
(fig3b): the --fit-window loop is fitted and the other windows found there are predicted.

Model (S the degree of saturation, psi_bar = psi d/gamma >= 0 the normalised suction):
    S(psi) = S_res + (S_max - S_res) [1 + (alpha psi)^n]^(-m),  m = 1 - 1/n,
one (alpha, n) per main branch (drainage d, wetting w), S_res and S_max shared. Points with
psi_bar <= 0 are excluded. A 0.1-0.9 window cannot identify S_res: it is fixed (--s-res,
default 0) or bounded (--s-res-bounds), and its correlation with the other parameters (from
the Gauss-Newton covariance at the optimum) is reported. --shared-n fits one n for both
branches (HYDRUS's hysteresis). Residuals are in S at the simulated psi_bar.

Scanning-curve rule (Scott et al. 1983 / Kool & Parker 1987 scaling): a wetting scanning
curve from a reversal (psi_a, S_a) is the main wetting curve scaled to pass through it and
keep S_max at psi = 0,  S = S_max - (S_max - S_a) (S_max - W(psi)) / (S_max - W(psi_a));
a drainage scanning curve from (psi_b, S_b) is the main drainage curve scaled to pass
through it and keep S_res at psi -> inf,  S = S_res + (S_b - S_res) (D(psi) - S_res) /
(D(psi_b) - S_res). A window [S1, S2] is cycled from the main drainage curve at S1 until the
reversal suctions repeat (1e-10), and the closed loop is compared with the simulated last
loop by loop_error.py's loop_error.

Writes OUT/hysteresis_fit.json, OUT/hysteresis_fit.txt (each code's names and units) and
OUT/hysteresis_fit.png (OUT defaults to RUN_DIR). One line and exit status 2 on bad input.
"""
import json
import math
import os
import re
import sys

import numpy as np
from scipy.optimize import brentq, least_squares

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import loop_error as le  # noqa: E402

G = 9.81
# Paper Table 2 (as in src/scene/measurements.cpp): rho [kg/m3], gamma [N/m], d_mean [m].
MATERIALS = {
    "heinse_profile": (1000.0, 0.073, 0.7e-3),
    "heinse_turface": (1000.0, 0.073, 1.5e-3),
    "heinse_mix": (1000.0, 0.073, 1.0e-3),
    "dury_water": (1000.0, 0.07025, 0.27e-3),
    "dury_butanol2": (996.0, 0.04405, 0.27e-3),
    "dury_butanol6": (989.0, 0.03075, 0.27e-3),
    "culligan_soltrol": (1000.0, 0.0378, 0.85e-3),
}


class InputError(Exception):
    pass


def vg(psi, alpha, n, s_res, s_max):
    """van Genuchten saturation at suction psi >= 0."""
    m = 1.0 - 1.0 / n
    x = np.power(np.maximum(alpha * np.asarray(psi, dtype=float), 0.0), n)
    return s_res + (s_max - s_res) * np.power(1.0 + x, -m)


def vg_inverse(S, alpha, n, s_res, s_max):
    """Suction on a van Genuchten curve at saturation S (s_res < S < s_max)."""
    m = 1.0 - 1.0 / n
    se = (S - s_res) / (s_max - s_res)
    return (se ** (-1.0 / m) - 1.0) ** (1.0 / n) / alpha


def main_branches(records, cycle=None):
    """Drainage and wetting (S, psi_bar) of the last complete loop (or of `cycle`)."""
    cycles = sorted({r[0] for r in records if r[0] > 0}, reverse=True)
    for c in ([cycle] if cycle else cycles):
        loop = le.extract_loop(records, c)
        if le.complete(loop):
            return c, loop
    raise InputError("no complete loop in the retention table")


def fit(loop, s_res=0.0, s_res_bounds=None, s_max=1.0, shared_n=False):
    """Least-squares fit; returns a dict of parameters, their correlations and the RMS."""
    data = []
    for d, key in ((-1, "drainage"), (1, "wetting")):
        S, P = loop[d]
        for s, p in zip(S, P):
            if p > 0.0:
                data.append((d, p, s))
    if len(data) < 6:
        raise InputError("fewer than 6 points with psi_bar > 0 on the loop")
    br = np.array([x[0] for x in data])
    psi = np.array([x[1] for x in data])
    sat = np.array([x[2] for x in data])
    free_res = s_res_bounds is not None
    # parameters: ln alpha_d, ln(n_d - 1), ln alpha_w, [ln(n_w - 1)], [s_res]
    p_med = float(np.median(psi))
    x0 = [math.log(1.0 / p_med), math.log(2.0), math.log(2.0 / p_med)]
    lo, hi = [-np.inf] * 3, [np.inf] * 3
    if not shared_n:
        x0.append(math.log(2.0))
        lo.append(-np.inf)
        hi.append(np.inf)
    if free_res:
        x0.append(0.5 * (s_res_bounds[0] + s_res_bounds[1]))
        lo.append(s_res_bounds[0])
        hi.append(s_res_bounds[1])

    def unpack(x):
        ad, nd, aw = math.exp(x[0]), 1.0 + math.exp(x[1]), math.exp(x[2])
        nw = nd if shared_n else 1.0 + math.exp(x[3])
        sr = x[-1] if free_res else s_res
        return ad, nd, aw, nw, sr

    def residual(x):
        ad, nd, aw, nw, sr = unpack(x)
        model = np.where(br < 0, vg(psi, ad, nd, sr, s_max), vg(psi, aw, nw, sr, s_max))
        return model - sat

    sol = least_squares(residual, x0, bounds=(lo, hi), x_scale="jac", xtol=1e-15, ftol=1e-15,
                        gtol=1e-15, max_nfev=20000)
    ad, nd, aw, nw, sr = unpack(sol.x)
    names = ["ln_alpha_d", "ln_nd_minus_1", "ln_alpha_w"] + ([] if shared_n else ["ln_nw_minus_1"]) + \
            (["S_res"] if free_res else [])
    corr = None
    J = sol.jac
    try:
        cov = np.linalg.pinv(J.T @ J)
        sd = np.sqrt(np.maximum(np.diag(cov), 1e-300))
        corr = (cov / np.outer(sd, sd)).tolist()
    except np.linalg.LinAlgError:
        pass
    rms = float(np.sqrt(np.mean(sol.fun ** 2)))
    out = {"alpha_d": ad, "n_d": nd, "alpha_w": aw, "n_w": nw, "S_res": sr, "S_max": s_max,
           "shared_n": shared_n, "S_res_free": free_res, "rms_S": rms, "points": int(len(data)),
           "correlation_names": names, "correlation": corr}
    if free_res and corr is not None:
        k = names.index("S_res")
        out["S_res_correlation"] = {names[i]: corr[k][i] for i in range(len(names)) if i != k}
        out["S_res_at_bound"] = bool(abs(sr - s_res_bounds[0]) < 1e-9 or abs(sr - s_res_bounds[1]) < 1e-9)
    return out


def predict_loop(p, s1, s2, cycles=200):
    """Closed scanning loop in [s1, s2] by the scaling rule: (drainage, wetting) as (S, psi)."""
    ad, nd, aw, nw, sr, smax = p["alpha_d"], p["n_d"], p["alpha_w"], p["n_w"], p["S_res"], p["S_max"]
    W = lambda x: float(vg(x, aw, nw, sr, smax))
    D = lambda x: float(vg(x, ad, nd, sr, smax))

    def wet(psi, pa, sa):
        return smax - (smax - sa) * (smax - W(psi)) / (smax - W(pa))

    def dry(psi, pb, sb):
        return sr + (sb - sr) * (D(psi) - sr) / (D(pb) - sr)

    def solve(f, target, lo, hi):
        g = lambda x: f(x) - target
        a, b = lo, hi
        while g(b) > 0.0 and b < 1e12:
            b *= 2.0
        return brentq(g, a, b, xtol=1e-14, rtol=1e-14)

    pa = vg_inverse(s1, ad, nd, sr, smax)  # start on the main drainage curve at s1
    pb = None
    for _ in range(cycles):
        pb_new = solve(lambda x: wet(x, pa, s1), s2, 1e-12, pa)          # wet s1 -> s2
        pa_new = solve(lambda x: dry(x, pb_new, s2), s1, pb_new, 2.0 * pa + 1.0)  # dry s2 -> s1
        done = pb is not None and abs(pa_new - pa) <= 1e-10 * pa and abs(pb_new - pb) <= 1e-10 * pb_new
        pa, pb = pa_new, pb_new
        if done:
            break
    S = np.linspace(s2, s1, 161)
    drain = [(s, solve(lambda x: dry(x, pb, s2), s, pb, 2.0 * pa + 1.0)) for s in S]
    wetb = [(s, solve(lambda x: wet(x, pa, s1), s, 1e-12, pa)) for s in S[::-1]]
    return drain, wetb


def loop_records(cycle, drain, wet):
    return [(cycle, -1, s, p) for s, p in drain] + [(cycle, 1, s, p) for s, p in wet]


def to_si(p, rho, gamma, d_mean):
    """alpha in 1/Pa and 1/m (head) from the dimensionless 1/psi_bar."""
    k_pa = d_mean / gamma            # psi_bar -> Pa: psi = psi_bar gamma / d
    return {
        "alpha_d_per_Pa": p["alpha_d"] * k_pa, "alpha_w_per_Pa": p["alpha_w"] * k_pa,
        "alpha_d_per_m": p["alpha_d"] * k_pa * rho * G, "alpha_w_per_m": p["alpha_w"] * k_pa * rho * G,
    }


def code_text(p, si, porosity, name):
    m_d, m_w = 1.0 - 1.0 / p["n_d"], 1.0 - 1.0 / p["n_w"]
    cm = lambda a_per_m: a_per_m / 100.0
    lines = [
        "# van Genuchten hysteresis parameters fitted by src/plot/fit_hysteresis.py (%s)" % name,
        "# S = S_res + (S_max - S_res)[1 + (alpha psi)^n]^(-m), m = 1 - 1/n; porosity %.4f" % porosity,
        "",
        "[MOOSE PorousFlow: PorousFlow1PhaseHysP / PorousFlowHystereticInfo]",
        "alpha_d = %.6e    # 1/Pa" % si["alpha_d_per_Pa"],
        "alpha_w = %.6e    # 1/Pa" % si["alpha_w_per_Pa"],
        "n_d = %.6f" % p["n_d"],
        "n_w = %.6f" % p["n_w"],
        "S_l_min = %.6f    # van Genuchten residual of both curves" % p["S_res"],
        "S_gr_max = %.6f   # 1 - S_max of the wetting curve" % (1.0 - p["S_max"]),
        "# S_lr (relative permeability residual) must be set > S_l_min from your kr curves",
        "",
        "[PFLOTRAN: CHARACTERISTIC_CURVES, SATURATION_FUNCTION VAN_GENUCHTEN (one curve per branch)]",
        "drainage: ALPHA %.6e  M %.6f  LIQUID_RESIDUAL_SATURATION %.6f   # ALPHA in 1/Pa"
        % (si["alpha_d_per_Pa"], m_d, p["S_res"]),
        "wetting:  ALPHA %.6e  M %.6f  LIQUID_RESIDUAL_SATURATION %.6f"
        % (si["alpha_w_per_Pa"], m_w, p["S_res"]),
        "",
        "[HYDRUS (Water Flow Parameters, van Genuchten-Mualem with hysteresis; length unit cm)]",
        "# the names of HYDRUS's Water Flow Parameters dialog: Qr Qs Alpha n Ks l, and for the",
        "# hysteretic model QsW AlphaW KsW of the main wetting branch (one n for both branches)",
        "Qr = %.6f  Qs = %.6f  Alpha = %.6e 1/cm  n = %.6f  QsW = %.6f  AlphaW = %.6e 1/cm"
        % (porosity * p["S_res"], porosity * p["S_max"], cm(si["alpha_d_per_m"]), p["n_d"],
           porosity * p["S_max"], cm(si["alpha_w_per_m"])),
        "# Ks, KsW and l are conductivity parameters: not identified by a retention loop",
    ]
    if not p["shared_n"]:
        lines.append("# HYDRUS shares n between the branches: use --shared-n (n_w = %.4f here)" % p["n_w"])
    return "\n".join(lines) + "\n"


def window_dirs(run_dir):
    """{(smin, smax): path} of the window sub-directories of a scene directory."""
    out = {}
    for e in sorted(os.listdir(run_dir)):
        m = re.match(r"w([0-9.]+)-([0-9.]+)_t", e)
        if m and os.path.isfile(os.path.join(run_dir, e, "retention.csv")):
            out[(float(m.group(1)), float(m.group(2)))] = os.path.join(run_dir, e)
    return out


def parse_pair(s, what):
    try:
        a, b = (float(x) for x in s.split(","))
    except ValueError:
        raise InputError("%s needs LO,HI" % what)
    return a, b


def parse_args(argv):
    o = {"material": None, "d_mean": None, "gamma": None, "rho": None, "s_res": 0.0,
         "s_res_bounds": None, "s_max": 1.0, "shared_n": False, "fit_window": (0.1, 0.9),
         "out": None, "plot": True, "run": None}
    args = list(argv)
    valued = {"--material", "--d-mean", "--gamma", "--rho", "--s-res", "--s-res-bounds", "--s-max",
              "--fit-window", "--out"}
    while args:
        a = args.pop(0)
        if a in valued:
            if not args:
                raise InputError("%s needs a value" % a)
            v = args.pop(0)
            try:
                if a == "--material":
                    if v not in MATERIALS:
                        raise InputError("unknown material '%s' (one of %s)" % (v, ", ".join(MATERIALS)))
                    o["material"] = v
                elif a in ("--d-mean", "--gamma", "--rho", "--s-res", "--s-max"):
                    x = float(v)
                    if not math.isfinite(x):
                        raise ValueError
                    o[a[2:].replace("-", "_")] = x
                elif a == "--s-res-bounds":
                    o["s_res_bounds"] = parse_pair(v, a)
                elif a == "--fit-window":
                    o["fit_window"] = parse_pair(v, a)
                else:
                    o["out"] = v
            except ValueError:
                raise InputError("%s: not a number: '%s'" % (a, v))
        elif a == "--shared-n":
            o["shared_n"] = True
        elif a == "--no-plot":
            o["plot"] = False
        elif a.startswith("-"):
            raise InputError("unknown option %s" % a)
        elif o["run"] is None:
            o["run"] = a
        else:
            raise InputError("one RUN_DIR only")
    if o["run"] is None:
        raise InputError("usage: fit_hysteresis.py RUN_DIR [options] (see the file header)")
    for k in ("d_mean", "gamma", "rho"):
        if o[k] is not None and o[k] <= 0.0:
            raise InputError("--%s must be > 0" % k.replace("_", "-"))
    if not (0.0 <= o["s_res"] < o["s_max"] <= 1.0):
        raise InputError("need 0 <= --s-res < --s-max <= 1")
    b = o["s_res_bounds"]
    if b is not None and not (0.0 <= b[0] < b[1] < o["s_max"]):
        raise InputError("--s-res-bounds needs 0 <= LO < HI < S_max")
    own = [o[k] is not None for k in ("d_mean", "gamma", "rho")]
    if any(own) and not all(own):
        raise InputError("give all of --d-mean, --gamma, --rho (or --material)")
    if any(own) and o["material"]:
        raise InputError("--material and --d-mean/--gamma/--rho exclude each other")
    return o


def run(o):
    rd = o["run"]
    if not os.path.isdir(rd):
        raise InputError("not a directory: %s" % rd)
    windows = window_dirs(rd)
    if windows:
        if tuple(o["fit_window"]) not in windows:
            raise InputError("no window %g-%g under %s" % (o["fit_window"][0], o["fit_window"][1], rd))
        fit_dir = windows[tuple(o["fit_window"])]
    elif os.path.isfile(os.path.join(rd, "retention.csv")):
        fit_dir, windows = rd, {}
    else:
        raise InputError("no retention.csv in %s" % rd)
    try:
        records = le.read_curve(fit_dir)
    except (OSError, KeyError, ValueError) as e:
        raise InputError("cannot read the retention table of %s: %s" % (fit_dir, e))
    cycle, loop = main_branches(records)
    p = fit(loop, o["s_res"], o["s_res_bounds"], o["s_max"], o["shared_n"])
    p["fit_dir"] = fit_dir
    p["cycle"] = cycle
    porosity = 0.37
    summ = os.path.join(fit_dir, "summary.json")
    if os.path.isfile(summ):
        try:
            with open(summ) as f:
                porosity = float(json.load(f)["sample"]["porosity"])
        except (OSError, ValueError, KeyError, TypeError):
            pass
    if o["material"]:
        rho, gamma, d = MATERIALS[o["material"]]
        name = o["material"]
    elif o["d_mean"] is not None:
        rho, gamma, d, name = o["rho"], o["gamma"], o["d_mean"], "own material"
    else:
        rho, gamma, d = MATERIALS["heinse_profile"]
        name = "heinse_profile (default)"
    si = to_si(p, rho, gamma, d)
    p["si"] = dict(si, rho=rho, gamma=gamma, d_mean=d, material=name)
    # Predictions of the other windows.
    preds = {}
    for (s1, s2), wd in sorted(windows.items()):
        if (s1, s2) == tuple(o["fit_window"]):
            continue
        try:
            wrec = le.read_curve(wd)
            wc, wloop = main_branches(wrec)
        except (InputError, OSError, KeyError, ValueError):
            continue
        drain, wet = predict_loop(p, s1, s2)
        err = le.loop_error(wrec, loop_records(wc, drain, wet), s1, s2)
        preds["%g-%g" % (s1, s2)] = {"loop_error": err, "cycle": wc, "dir": wd,
                                     "drainage": drain, "wetting": wet, "sim": wloop}
    p["predictions"] = {k: {"loop_error": v["loop_error"], "cycle": v["cycle"]} for k, v in preds.items()}
    out = o["out"] or rd
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "hysteresis_fit.json"), "w") as f:
        json.dump(p, f, indent=1)
    with open(os.path.join(out, "hysteresis_fit.txt"), "w") as f:
        f.write(code_text(p, si, porosity, name))
    print("fit of %s (loop %d, %d points, S_res %s): alpha_d %.5g n_d %.5g alpha_w %.5g n_w %.5g "
          "S_res %.4g, RMS in S %.3g" % (fit_dir, cycle, p["points"], "bounded" if p["S_res_free"] else "fixed",
                                         p["alpha_d"], p["n_d"], p["alpha_w"], p["n_w"], p["S_res"], p["rms_S"]))
    if "S_res_correlation" in p:
        print("S_res correlation: " + ", ".join("%s %.3f" % kv for kv in p["S_res_correlation"].items()))
    for k, v in preds.items():
        print("predicted %s loop: loop error %.4f" % (k, v["loop_error"]))
    if o["plot"]:
        plot(p, loop, preds, os.path.join(out, "hysteresis_fit.png"))
    return 0


def plot(p, loop, preds, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    psi = np.geomspace(1e-3, 1e3, 400)
    for d, c, lab in ((-1, "tab:red", "drainage"), (1, "tab:blue", "wetting")):
        S, P = loop[d]
        ax[0].plot(S, P, ".", color=c, ms=3, label="simulated %s" % lab)
    ax[0].plot(vg(psi, p["alpha_d"], p["n_d"], p["S_res"], p["S_max"]), psi, "-", color="darkred",
               label="vG drainage a=%.3g n=%.3g" % (p["alpha_d"], p["n_d"]))
    ax[0].plot(vg(psi, p["alpha_w"], p["n_w"], p["S_res"], p["S_max"]), psi, "-", color="navy",
               label="vG wetting a=%.3g n=%.3g" % (p["alpha_w"], p["n_w"]))
    ax[0].set_yscale("log")
    ax[0].set_ylim(0.3, 200)
    ax[0].set_xlim(0, 1)
    ax[0].set_xlabel("S_r")
    ax[0].set_ylabel("psi_bar = psi d / gamma")
    ax[0].set_title("fit to the main loop (S_res %.3g %s)" % (p["S_res"], "bounded" if p["S_res_free"] else "fixed"))
    ax[0].legend(fontsize=7)
    for k, v in preds.items():
        for d, c in ((-1, "tab:red"), (1, "tab:blue")):
            S, P = v["sim"][d]
            ax[1].plot(S, P, ".", color=c, ms=2)
        ax[1].plot([x[0] for x in v["drainage"]], [x[1] for x in v["drainage"]], "-", color="darkred", lw=1)
        ax[1].plot([x[0] for x in v["wetting"]], [x[1] for x in v["wetting"]], "-", color="navy", lw=1)
        S2 = v["drainage"][0][0]
        ax[1].annotate("%s: loop error %.3f" % (k, v["loop_error"]), (S2, v["drainage"][0][1]), fontsize=7)
    ax[1].set_xlabel("S_r")
    ax[1].set_ylabel("psi_bar")
    ax[1].set_xlim(0, 1)
    ax[1].set_title("scanning loops: simulated (dots) and predicted (lines)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv):
    try:
        return run(parse_args(argv))
    except InputError as e:
        print("fit_hysteresis: error: %s" % e, file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
