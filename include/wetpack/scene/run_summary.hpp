// One machine-readable summary per run, `summary.json`, so that a study over many runs needs
// no CSV parsing: ψ̄ at S_r = 0.3, 0.5, 0.7 on each branch of the last complete loop and its
// area ∮ ψ̄ dS_r (the definitions of benchmarks/study/loop_area.py: each branch the polyline of
// its rows, starting at the turning point before it; the area integrated exactly along both
// polylines over the S_r range both cover), the step, Newton, Krylov and failed-solve counts,
// wall time in all and per PETSc log stage, the sample and every option in force.
#pragma once
#include <mpi.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "wetpack/scene/scan_controller.hpp"

namespace wetpack::scene {

/// Wall-clock seconds spent in wetpack's PETSc log stages (DEM, Tessellate, Bridges,
/// Residual, Jacobian, Solve, Output) since construction. PETSc times stages whether or not
/// -log_view is given; times are exclusive (a nested stage's time counts only in it).
class StageClock {
public:
  StageClock(); ///< takes the baseline now
  /// Seconds per stage since construction, the largest over the ranks of `comm` (collective).
  std::map<std::string, double> elapsed(MPI_Comm comm) const;

private:
  std::map<std::string, double> start_;
};

/// What the summary reports besides the step records.
struct RunSummaryInfo {
  std::string stop_reason;
  std::string resolved_options; ///< "-name value" lines, as in run.log
  std::int64_t failed_solves = 0;
  double wall_seconds = 0.0;
  std::map<std::string, double> stage_seconds;
  std::int64_t n_grains = 0;
  double porosity = 0.0, mean_diameter = 0.0;
  /// Peak resident memory so far [bytes]: summed over ranks and the largest rank's
  /// (getrusage; filled by write_run_summary, 0 = not measured).
  double peak_memory_total = 0.0, peak_memory_max_rank = 0.0;
  /// the line-search pre-check: updates scaled to the fraction-to-boundary, cells chopped at
  /// S_rc, steps solved again without the chop (-1: not reported)
  long long precheck_scaled = -1, precheck_chopped = -1, precheck_retries = -1;
  /// The run's curve (ScanController::curve_records: its steps and the points inside them)
  /// or null. The loop is read off it when it holds the rows' last complete loop whole (the
  /// same S_r ranges on both branches), else off the rows; "loop"."from" says which.
  const std::vector<StepRecord>* curve = nullptr;
};

/// The last complete loop of `records`: the highest cycle k ≥ 1 with a drainage and a wetting
/// branch whose wetting is finished (a later branch follows, or it returns to within 1e-4 of the
/// S_r its drainage started from). Empty when there is none. Pure function.
std::optional<Loop> last_complete_loop(const std::vector<StepRecord>& records);

/// ∫ (ψ̄_drain − ψ̄_wet) dS_r over the S_r range both branches cover, each branch integrated
/// exactly along its polyline (trapezoids). Pure function.
double polyline_loop_area(const Loop& loop);

/// ψ̄ of a branch (points in visiting order) at S_r = s: linear interpolation on the first
/// bracketing segment; NaN if the branch does not reach s. Pure function.
double psi_on_branch(const std::vector<double>& S, const std::vector<double>& psi, double s);

/// JSON text of the summary. Pure function.
std::string run_summary_json(const std::vector<StepRecord>& records, const RunSummaryInfo& info);

/// Writes DIR/summary.json atomically (rank 0; collective), with the ranks' peak memory.
/// RunError if it cannot be written.
void write_run_summary(MPI_Comm comm, const std::string& dir,
                       const std::vector<StepRecord>& records, const RunSummaryInfo& info);

} // namespace wetpack::scene
