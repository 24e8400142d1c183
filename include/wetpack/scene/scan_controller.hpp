// Scanning cycles of wetting and drainage (MODEL.md §5): start from a uniform saturation, wet
// first (inflow at the top, or a homogeneous source), switch to drainage when the sample
// reaches S_max and back to wetting at S_min, landing on the turning points by shortening the
// last step; stop after a number of loops or once two successive loops agree.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "wetpack/core/options.hpp"
#include "wetpack/transport/flow_problem.hpp"
#include "wetpack/transport/time_stepper.hpp"

namespace wetpack::scene {

struct ScanParams {
  double S_initial = 0.5;
  double S_min = 0.1, S_max = 0.9;
  int cycles = 2;                   ///< full loops (drainage + wetting) after the initial wetting
  double loop_tolerance = 0.0;      ///< stop early when successive loops differ by less (0: off)
  std::string loading = "boundary"; ///< boundary (fixed flux) | reservoir | homogeneous
  double delta_p = 0.00125;         ///< boundary fixed-flux driving Δp (authors: 0.01)
  double psi_wet = 0.0;             ///< reservoir suction while wetting (top)
  double psi_dry = 1.0;             ///< reservoir suction while draining (bottom)
  double rate = 2.5e-4;             ///< homogeneous loading: dS_r/dt
  double land_tolerance = 1e-6;     ///< |S_r − S_turn| accepted as landing
  double max_time = 1e9;            ///< stop (with a message) beyond this simulated time
  double dt_after_turn = 0.1;       ///< Δt cap of the first step after a turning point
};

/// Reads -scan_* and -load_* options (validated).
ScanParams read_scan_params(OptionReader& opts);

/// One accepted step as written to retention.csv.
struct StepRecord {
  double time = 0.0;
  transport::Phase phase = transport::Phase::Wetting;
  int cycle = 0;
  double Sr = 0.0, psi = 0.0, psi_bar = 0.0, Theta = 0.0;
  double water = 0.0, inflow_cumulative = 0.0;
  double dt = 0.0;
  int snes_its = 0, ksp_its = 0;
  // Mechanics (README "Coupled mechanics"): mean stresses, compression positive, of the
  // state after the step's relaxation (frozen: the packing's contact stress, computed once).
  double p_eff = 0.0, q_eff = 0.0, p_cap = 0.0, p_air = 0.0, p_net = 0.0, chi = 0.0;
  double porosity = 0.0, void_ratio = 0.0;
  double volumetric_strain = 0.0, axial_strain = 0.0; ///< of the box, compression positive
  double sigma_zz_net = 0.0;     ///< vertical net stress of the grains (DEM sums), compression +
  double max_displacement = 0.0; ///< largest grain displacement since the run began / d̄
  double max_displacement_skeleton = 0.0; ///< the same over grains with ≥ 4 initial contacts
  std::int64_t dem_steps = 0;             ///< DEM steps of this step's relaxation
};

/// Controller state that a restart needs.
struct ControllerState {
  transport::Phase phase = transport::Phase::Wetting;
  int cycle = 0;
  int stalled = 0; ///< successive steps without a change of S_r (the run stops after 200)
  /// Homogeneous loading: the branch's source [volume/time], -load_rate times the sample's void
  /// volume when the branch began (0: not set yet; the next apply_loading sets it). Moving
  /// grains change the void volume; the branch keeps its rate, and a restart takes it from the
  /// snapshot instead of the void volume it starts with.
  double rate_volume = 0.0;
};

/// A wetting and a drainage branch, each as (S_r, ψ̄) points in the order they were visited.
struct Loop {
  int cycle = 0;
  std::vector<double> S_drain, psi_drain, S_wet, psi_wet;
};

/// Loop `cycle` (its drainage and its wetting branch) from the records; empty when missing.
Loop extract_loop(const std::vector<StepRecord>& records, int cycle);
/// ψ̄ of a branch at S by linear interpolation in S (NaN outside the branch's range).
double branch_value(const std::vector<double>& S, const std::vector<double>& psi, double s);
/// ∮ ψ̄ dS_r: ∫ (ψ̄_drain − ψ̄_wet) dS over the S range both branches cover.
double loop_area(const Loop& loop);
/// The loop change: max |ψ̄_a − ψ̄_b| over both branches at matched S_r, relative to loop a's ψ̄
/// range (what -scan_loop_tol compares; the loop error of loop_error.hpp is the RMS measure).
double loop_change(const Loop& a, const Loop& b);
/// The loop of `curve` (a run's steps and the points inside them) of `rows`' cycle when it
/// holds `rows` whole (both branches, each over the same S_r range as in `rows`: not so for a
/// loop before a restart, where the curve starts), else `rows`; `from_curve` says which. What
/// -scan_loop_tol and summary.json's loop read.
Loop curve_loop_or(const Loop& rows, const std::vector<StepRecord>* curve, bool& from_curve);

class ScanController {
public:
  using StepHook = std::function<void(const StepRecord&)>;
  using TurnHook = std::function<void(const StepRecord&)>;
  /// Called after every accepted step with its Δt, before its record (the mechanics moves the
  /// grains).
  using AcceptHook = std::function<void(double dt)>;
  /// Adds what the flow does not know to a record (mechanics columns). Collective.
  using RecordHook = std::function<void(StepRecord&, const transport::SampleState&)>;

  /// Not owned: flow, stepper. d_mean and gamma give ψ̄ = ψ d̄ / γ.
  ScanController(transport::FlowProblem& flow, transport::TimeStepper& stepper,
                 const ScanParams& params, double d_mean, double gamma);

  /// Runs the cycles; calls on_step after every accepted step, on_turn at each switch.
  void run(const StepHook& on_step, const TurnHook& on_turn);

  const std::vector<StepRecord>& records() const { return records_; }
  /// With set_curve_hook: this process's records and the curve points between them, in order
  /// (a restarted run's starts at its first record). Empty without the curve.
  const std::vector<StepRecord>& curve_records() const { return curve_records_; }
  /// Restores the records of a restarted run (loop comparisons, material tables).
  void set_records(std::vector<StepRecord> records) { records_ = std::move(records); }
  const ControllerState& state() const { return state_; }
  void set_state(const ControllerState& s) { state_ = s; }
  /// Why run() stopped: "cycles", "converged" or "time".
  const std::string& stop_reason() const { return stop_reason_; }
  /// With -scan_loop_tol: each loop compared with the one before it, at its end.
  struct LoopComparison {
    int cycle = 0;       ///< the newer loop
    double change = 0.0; ///< loop_change(loop cycle, loop cycle − 1)
    bool curve = false;  ///< read off the curve (else the steps' rows)
  };
  const std::vector<LoopComparison>& loop_comparisons() const { return loop_comparisons_; }

  void set_accept_hook(AcceptHook h) { after_accept_ = std::move(h); }
  /// Between the states of every accepted step, the sample at each multiple of `dSr` that S_r
  /// passes strictly inside the step (FlowProblem::sample_within_step), in the order passed,
  /// goes to `h` before the step's own record; its dt, iteration and mechanics fields are 0.
  /// dSr = 0: none. Collective.
  void set_curve_hook(double dSr, StepHook h) {
    curve_dSr_ = dSr;
    on_curve_ = std::move(h);
  }
  void set_record_hook(RecordHook h) { annotate_ = std::move(h); }
  /// Called inside an accepted step for each of `stages` that S_r passes in (S_r^n, S_r^{n+1}]
  /// ([S_r^0, S_r^1] in the run's first step; before the commit, in the order passed), with
  /// the sample there
  /// (FlowProblem::sample_within_step; its dt, iteration and mechanics fields are 0) and the
  /// stage's value: FlowProblem::within_water and within_eval then hold that state. The
  /// step's own record follows in on_step. Collective.
  using StageHook = std::function<void(const StepRecord& at, double S_stage)>;
  void set_stage_hook(std::vector<double> stages, StageHook h) {
    stages_ = std::move(stages);
    on_stage_ = std::move(h);
  }

  /// Sets the flow's loading for the current phase (run() does; a restart does it
  /// before restoring the predictor, which a change of loading drops).
  void apply_loading();

private:
  /// Record of the committed state; its SampleState is kept for the next iteration.
  StepRecord record(const transport::TimeStepper::Trial* trial);
  /// The sample columns of a record of `s` at `time` with the cumulative inflow `inflow`
  /// (RunError if one is not finite).
  StepRecord sample_record(const transport::SampleState& s, double time, double inflow) const;

  transport::FlowProblem& flow_;    // not owned
  transport::TimeStepper& stepper_; // not owned
  ScanParams params_;
  double d_mean_, gamma_;
  ControllerState state_;
  std::vector<StepRecord> records_;
  std::string stop_reason_;
  transport::SampleState state_now_; ///< sample numbers of the committed state
  bool state_now_valid_ = false;     ///< false after the loading changed
  AcceptHook after_accept_;
  RecordHook annotate_;
  double curve_dSr_ = 0.0;
  StepHook on_curve_;
  std::vector<StepRecord> curve_records_;
  std::vector<double> stages_;
  std::vector<LoopComparison> loop_comparisons_;
  StageHook on_stage_;
  /// The stages S_r passes in the solved step `trial` from the committed state `s`
  /// (set_stage_hook).
  void stage_points(const transport::SampleState& s, const transport::TimeStepper::Trial& trial);
  /// The record of the sample at the fraction `tau` of the solved step `trial`
  /// (FlowProblem::sample_within_step), its time and inflow interpolated as its water is.
  StepRecord within_record(double tau, const transport::TimeStepper::Trial& trial);
  /// The curve points of the solved step `trial` from the committed state `s` (set_curve_hook).
  void curve_points(const transport::SampleState& s, const transport::TimeStepper::Trial& trial);
};

} // namespace wetpack::scene
