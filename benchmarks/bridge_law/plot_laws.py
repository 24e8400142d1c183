#!/usr/bin/python3
"""Loops of several scenes with two bridge laws side by side (compare_laws.sh).

    plot_laws.py OUT.png SCENE:LAW:DIR ...

One panel per scene; in each, the last complete loop of every run sub-directory
(w<Smin>-<Smax>_t<a>-<b>/) in one colour, Soulié solid and exact dashed. The loop areas and
psi_bar at S_r = 0.5 are printed as a table on stdout.
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src", "plot"))
import loop_error as le  # noqa: E402

import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def last_loop(path):
    rec = le.read_records(path)
    for c in sorted({r[0] for r in rec}, reverse=True):
        loop = le.extract_loop(rec, c)
        # Closed: the wetting branch climbs back to where the drainage started.
        if c > 0 and le.complete(loop) and max(loop[1][0]) >= max(loop[-1][0]) - 1e-3:
            return loop
    return None


def area(loop):
    a = 0.0
    for d in (-1, 1):
        S, P = loop[d]
        for k in range(len(S) - 1):
            a += 0.5 * (P[k] + P[k + 1]) * (S[k + 1] - S[k])
    return abs(a)


def main(argv):
    out, specs = argv[0], [s.split(":", 2) for s in argv[1:]]
    scenes = []
    for sc, _, _ in specs:
        if sc not in scenes:
            scenes.append(sc)
    fig, axes = plt.subplots(1, len(scenes), figsize=(6.5 * len(scenes), 5), squeeze=False)
    print("| scene | run | law | loop area | psi_bar drainage @0.5 | psi_bar wetting @0.5 |")
    print("|---|---|---|---|---|---|")
    for sc, law, d in specs:
        ax = axes[0][scenes.index(sc)]
        subs = sorted(e for e in os.listdir(d) if e.startswith("w") and os.path.isfile(os.path.join(d, e, "retention.csv")))
        for k, e in enumerate(subs):
            loop = last_loop(os.path.join(d, e))
            col = "C%d" % k
            if loop is None:
                # A run that did not close a loop (it stopped or stalled): its records as they
                # are, dotted, and where they end.
                rec = le.read_records(os.path.join(d, e))
                if not rec:
                    continue
                ax.plot([r[2] for r in rec], [r[3] for r in rec], ":", color=col, lw=1.3,
                        label="%s %s (no closed loop)" % (e, law))
                print("| %s | %s | %s | no closed loop: records end at S_r %.4f, psi_bar %.3f, "
                      "cycle %d | | |" % (sc, e, law, rec[-1][2], rec[-1][3], rec[-1][0]))
                continue
            ls = "-" if law == "soulie" else "--"
            for br in (-1, 1):
                S, P = loop[br]
                ax.plot(S, P, ls, color=col, lw=1.3, label="%s %s" % (e, law) if br == -1 else None)
            pd = le.branch_value(*loop[-1], 0.5)
            pw = le.branch_value(*loop[1], 0.5)
            print("| %s | %s | %s | %.4f | %.3f | %.3f |" % (sc, e, law, area(loop), pd, pw))
        ax.set_title("%s: Soulie (solid) vs exact Young-Laplace (dashed)" % sc, fontsize=10)
        ax.set_xlabel("S_r")
        ax.set_ylabel("psi_bar = psi d / gamma")
        ax.set_xlim(0, 1)
        ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
