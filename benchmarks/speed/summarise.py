#!/usr/bin/python3
"""Markdown tables of the speed-against-accuracy CSVs in benchmarks/results (for README).

    /usr/bin/python3 benchmarks/speed/summarise.py [RESULTS_DIR]
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wpbench as wb  # noqa: E402


def num(x, f="%.3g"):
    try:
        v = float(x)
    except (TypeError, ValueError):
        return x or ""
    return "" if v != v else f % v


def table(rows, cols, heads=None):
    print("| " + " | ".join(heads or cols) + " |")
    print("|" + "---|" * len(cols))
    for r in rows:
        print("| " + " | ".join(c(r) if callable(c) else num(r.get(c, "")) for c in cols) + " |")
    print()


def main():
    res = sys.argv[1] if len(sys.argv) > 1 else wb.RESULTS
    p = os.path.join(res, "references.csv")
    if os.path.isfile(p):
        print("### references\n")
        table(wb.read_csv(p), [lambda r: r["case"], "level", "dt_target_dS", "dt_max", "steps", "cpu_s",
                               lambda r: num(100 * float(r["change_vs_previous"])) if r["change_vs_previous"] else ""],
              ["case", "level", "dt_target_dS", "dt_max", "steps", "CPU s", "change vs previous level (%)"])
    for case in ("a", "hom", "bnd"):
        p = os.path.join(res, "work_precision_%s.csv" % case)
        if os.path.isfile(p):
            print("### work-precision %s\n" % case)
            table(wb.read_csv(p), [lambda r: r["method"], "dt_target_dS", "dt_max", "dt_explicit",
                                   lambda r: num(100 * float(r["loop_error"])) if r["loop_error"] not in ("", "nan") else "—",
                                   "cpu_s", "wall_s", "steps", "newton", "krylov", "failed_solves", "repeats", "load_avg",
                                   lambda r: "extrapolated" if r["extrapolated"] == "1" else ("status %s" % r["status"] if r["status"] != "0" else "")],
                  ["method", "dS", "dt_max", "dt expl.", "loop error %", "CPU s", "wall s", "steps", "Newton",
                   "GMRES", "failed", "repeats", "load", "note"])
    p = os.path.join(res, "solver_study.csv")
    if os.path.isfile(p):
        print("### solvers\n")
        table(wb.read_csv(p), [lambda r: r["grains"], lambda r: r["solver"].split(" ")[0], "steps", "newton_per_step",
                               "krylov_per_newton", "cpu_s", "cpu_per_step_est", "pc_setup_cpu_est", "pc_setup_s",
                               "transport_per_step_s", "us_per_cell_newton", "load_avg"],
              ["grains", "solver", "steps", "Newton/step", "GMRES/Newton", "CPU s (run)", "CPU s/step (est.)",
               "PCSetUp CPU s (est.)", "PCSetUp wall s", "transport wall s/step", "µs/cell/Newton (wall)", "load"])
    p = os.path.join(res, "dt_convergence.csv")
    if os.path.isfile(p):
        print("### fixed-step convergence\n")
        table(wb.read_csv(p), [lambda r: r["variant"], "dt", "steps", "bridges_end", "error_vs_half", "ratio_vs_previous"],
              ["variant", "DT", "steps", "bridges at end", "loop error DT vs DT/2", "ratio to the previous DT"])
    p = os.path.join(res, "stability_map.csv")
    if os.path.isfile(p):
        print("### stability map\n")
        table(wb.read_csv(p), [lambda r: r["sample"], lambda r: r["method"], lambda r: r["dt"], lambda r: r["driving"],
                               lambda r: r["strength"], lambda r: r["outcome"], "steps", "gershgorin_dt",
                               "oscillating_cells_max", "failed_solves", "newton_per_step", "newton_max", "ls_damped_steps"],
              ["sample", "method", "dt", "driving", "strength", "outcome", "steps", "Gershgorin dt", "osc. cells",
               "failed solves (step cuts)", "Newton/step", "Newton max", "damped line searches"])


if __name__ == "__main__":
    main()
