// The implicit water transport on the distributed cell graph (MODEL.md §4), one backward-Euler
// step at a time:
//
//   R_i(V) = V_w,i − V_w,i^n − Δt [ Σ_j Q_ij(V) + B_i(V) ],
//   Q_ij  = (K0 A_ij / ℓ_ij) [ (ψ_i − ψ_j) − ρg (z_i − z_j) ]   (Q_ij = −Q_ji),
//
// with the water volume V_w of every cell as the primary unknown (the conserved quantity).
// FlowProblem puts together the objects that do the work, each visible on its own:
//
//   FlowOperator     state in → residual and the factors G, D, H of J = I − Δt (G·D + H) out
//   WaterState       the committed water and bridge state; TrialState a solved step
//   NonlinearSolver  the SNES (prefix "flow_") with exception-safe callbacks
//   FlowDiagnostics  read-only sample numbers and fields of the committed state
//
// and the time stepper (time_stepper.hpp) drives it. try_step() solves into the trial and then
// evaluates the trial's own water into the trial; accept() commits that trial and nothing
// else, so whatever evaluated the residual last never decides what is committed.
#pragma once
#include <petscsnes.h>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/core/test_fault.hpp"
#include "wetpack/geometry/cell_graph.hpp"
#include "wetpack/transport/direct_jacobian.hpp"
#include "wetpack/transport/factor_assembly.hpp"
#include "wetpack/transport/flow_diagnostics.hpp"
#include "wetpack/transport/flow_operator.hpp"
#include "wetpack/transport/loading.hpp"
#include "wetpack/transport/nonfinite_record.hpp"
#include "wetpack/transport/nonlinear_solver.hpp"
#include "wetpack/transport/primary_variable.hpp"
#include "wetpack/transport/state_remap.hpp"
#include "wetpack/transport/transport_params.hpp"
#include "wetpack/transport/water_state.hpp"

namespace wetpack::transport {

class FlowProblem {
public:
  using BridgeStatistics = transport::BridgeStatistics;

  /// Builds the operator, the state, the matrices and the SNES for `graph`. Not owned: graph
  /// (the caller keeps it alive and unchanged until rebind() or the end).
  FlowProblem(MPI_Comm comm, const geometry::CellGraph& graph, const water::WaterParams& water,
              const TransportParams& params);
  /// The same, sharing the ownership of `graph` (what a Sample that re-tessellates hands out).
  FlowProblem(MPI_Comm comm, std::shared_ptr<const geometry::CellGraph> graph,
              const water::WaterParams& water, const TransportParams& params);
  ~FlowProblem();
  FlowProblem(const FlowProblem&) = delete;
  FlowProblem& operator=(const FlowProblem&) = delete;

  /// Sets every cell to saturation S (owned cells) and forms the initial bridges.
  void set_uniform_saturation(double S);
  /// Sets the owned water volumes directly (restart, tests) and forms bridges if `form`.
  void set_water(std::span<const double> V_owned, bool form) { state_->set_water(V_owned, form); }

  /// After the coupled mechanics moved the graph's face distances and normals with the grains
  /// (between tessellations; cells, volumes and face areas stay): the operator's and the
  /// bridges' per-face constants follow, and bridges rupture or form by the new gaps at the
  /// committed water (as at an accepted step). Returns the bridge faces changed on this rank.
  /// Collective.
  int refresh_face_geometry();

  /// The committed state by grain id (water, predictor, committed bridges): what a new
  /// tessellation or a checkpoint must carry over (transport/state_remap.hpp).
  TransportState state() const;
  /// Sets the committed state from `s` by grain id on the current graph: water and predictor
  /// of every owned cell (a missing grain is a RunError), the bridges of the pairs that are
  /// still faces with their θ^n, and V_br^n rebuilt with this topology (MODEL.md §2). With
  /// `keep_references` the stored V_br^n of the surviving faces replace the rebuilt ones
  /// (exact restarts at another rank count). Loading, inflow and statistics are untouched.
  /// Drops a trial state. Collective.
  void restore_state(const TransportState& s, bool keep_references = false);
  /// Moves onto a new cell graph of the same grains (after Sample::tessellate): builds a new
  /// FlowOperator, WaterState, FlowDiagnostics, Jacobian factors and NonlinearSolver for
  /// `graph` (bind) and remaps the committed state by grain id into the new WaterState
  /// (restore_state). The loading, inflow, statistics and fault stay; a trial is dropped. On
  /// an unchanged tessellation the next step is bit for bit the one without rebind. Collective.
  void rebind(std::shared_ptr<const geometry::CellGraph> graph);
  /// The same for a graph the caller keeps alive (not owned).
  void rebind(const geometry::CellGraph& graph);

  /// Sets the loading; a change of phase or mode also drops the predictor (the last step's
  /// change points the wrong way after a turning point).
  void set_loading(const Loading& loading);
  const Loading& loading() const { return op_->loading(); }

  struct StepResult {
    bool converged = false;
    int snes_iterations = 0, ksp_iterations = 0;
    std::string reason;
    double max_dS = 0.0;      ///< max |ΔS_i| of the step
    double boundary_in = 0.0; ///< water that entered through boundaries/sources in the step
    double sample_dS = 0.0;   ///< the sample's ΔS_r of the step (boundary_in / Σ V_void)
  };
  /// Tries one step of length dt from the committed state; on success the new water and its
  /// own evaluation are held as the trial state until accept() or reject().
  StepResult try_step(double dt);
  /// Forward-Euler trial step (baseline): V^{n+1} = V^n + dt (ΣQ + B)(V^n).
  StepResult try_explicit_step(double dt);
  /// Sample numbers at the fraction `tau` in [0, 1] of the trial step, before accept(): the
  /// water V^n + tau (V^{n+1} − V^n) of every cell, evaluated against the committed state as
  /// a Newton iterate of the step is (θ and V_br from θ^n and V_br^n by the step's angle law,
  /// the step's topology and geometry), values only. What the retention curve between two
  /// steps is made of (-output_curve_dSr). Throws RunError without a trial. Collective.
  SampleState sample_within_step(double tau);
  /// The water (owned + ghost) and evaluation (values only) of the last sample_within_step:
  /// what a stage table at a sample saturation inside a step is made of (bridge_report.hpp).
  std::span<const double> within_water() const { return within_water_; }
  const FlowEval& within_eval() const { return within_eval_; }
  /// Commits the trial state (WaterState::commit). Throws RunError without one.
  void accept();
  /// Drops the trial state.
  void reject() {
    trial_.ready = false;
    use_backward_euler();
  }

  /// Water removed so far by the boundary clamps of -transport_limit_literal in accepted
  /// steps (LiteralOutcome::destroyed summed; 0 without the option).
  double literal_destroyed() const { return literal_destroyed_; }
  /// Cells may hold more water than their void (moving grains shrank them; -mech_overfill
  /// keep): the state then only needs V > 0, and the pressures read S clamped at fill_end.
  /// Only with -transport_limit_literal, whose pass takes water back from such a cell (RunError
  /// otherwise).
  void allow_overfull();
  bool overfull_allowed() const { return overfull_allowed_; }

  /// Estimate of the forward-Euler stability limit 2 / ‖J_flux‖_∞ at the committed state
  /// (changes no state: its Jacobian goes to a matrix of its own).
  double explicit_stability_limit();

  /// Frees the solver callbacks' evaluation (values and derivatives, about 1.4 kB per grain)
  /// until the next residual sizes it again. Between steps it holds nothing the next step
  /// reads (its key is invalid after every trial), so outputs call this first: their
  /// transient arrays then fit in its room instead of adding to the run's peak memory.
  void release_scratch() {
    scratch_ = FlowEval{};
    scratch_key_ = ScratchKey{};
  }

  /// Read-only views of the committed state.
  FlowDiagnostics& diagnostics() { return *diagnostics_; }
  SampleState sample_state() { return diagnostics_->sample_state(); }
  void cell_fields(std::vector<double>& S, std::vector<double>& psi, std::vector<double>& du) {
    diagnostics_->cell_fields(S, psi, du);
  }
  const BridgeEval& committed_bridges() { return diagnostics_->committed_bridges(); }
  BridgeStatistics bridge_statistics() const { return diagnostics_->bridge_statistics(); }
  /// What the line-search pre-check did since this run started (or continued from a
  /// snapshot; collective): Newton updates scaled to the fraction-to-boundary, and cells
  /// chopped at S_rc (-transport_chop_air), summed over the ranks, and steps solved again
  /// without the chop after its solve failed.
  struct PrecheckCounts {
    long long scaled_updates = 0, chopped_cells = 0, unchopped_retries = 0;
  };
  PrecheckCounts precheck_counts() const;

  /// This rank's share of the statistics (restart: the totals go to rank 0, zero elsewhere).
  const BridgeStatistics& local_statistics() const { return state_->statistics(); }
  void set_local_statistics(const BridgeStatistics& s) { state_->set_statistics(s); }

  /// Predictor memory for exact restarts: V^n − V^{n−1} of the owned cells (grain order of
  /// the graph) and its Δt (0: no predictor for the next step).
  std::vector<double> predictor_change() const;
  double predictor_dt() const { return state_->predictor_dt(); }
  /// Restores the predictor memory (after set_water and set_loading, which drop it).
  void set_predictor(std::span<const double> change_owned, double last_dt) {
    state_->set_predictor(change_owned, last_dt);
  }

  /// Non-finite values (NaN, Inf) met in residuals, Jacobians or solved states since the last
  /// call, as one line naming the place, the cells (grain ids) and the bridges (grain-id
  /// pairs); empty when none. Collective; clears them.
  std::string take_nonfinite_report() { return nonfinite_.take_report(comm_); }
  /// Test-only: poison the trial solves that follow (core/test_fault.hpp); None stops it.
  void set_fault(TestFault::Kind kind) { fault_ = kind; }

  /// Total water added through boundaries and sources since the start.
  double inflow_cumulative() const { return state_->inflow_cumulative(); }
  void set_inflow_cumulative(double v) { state_->set_inflow_cumulative(v); }

  const geometry::CellGraph& graph() const { return *graph_; }
  /// The named boundary face sets (top, bottom) the boundary terms act on.
  const BoundaryFaces& boundary_faces() const { return op_->boundary_faces(); }
  /// The committed bridges.
  const BridgeNetwork& bridges() const { return state_->bridges(); }
  /// The committed bridges, for restoring a checkpoint (the diagnostics re-evaluate after it).
  BridgeNetwork& bridges_for_restore() { return state_->bridges_for_restore(); }
  /// The committed water and bridge state (WaterState; state() is the portable TransportState).
  const WaterState& water_state() const { return *state_; }
  const FlowOperator& op() const { return *op_; }
  SNES snes() const { return solver_->snes(); }
  /// Whether J is assembled directly (DirectJacobian) rather than as the product form.
  bool direct_jacobian() const { return direct_ != nullptr; }
  /// The implicit step takes V^n − V^{n−1} (BDF2, -transport_time_scheme bdf2).
  bool bdf2() const { return params_.time_scheme == "bdf2"; }
  /// The committed water (ghosted).
  Vec water() const { return state_->water(); }

  /// Residual and Jacobian at `X` for the Δt of the last try_step, into the solver's scratch
  /// (tests: finite differences, -snes_test_jacobian). Exceptions propagate.
  void form_function(Vec X, Vec F) { residual(X, F, scratch_, true); }
  void form_jacobian(Vec X, Mat A, Mat P);

private:
  /// Creates everything that depends on `graph` (constructors, rebind); release() frees it
  /// (the solver first, the operator last).
  void bind(const geometry::CellGraph& graph);
  void release();
  /// R(X) into F with the evaluation of X into `out`; `in_solve` flags domain errors to the SNES.
  void residual(Vec X, Vec F, FlowEval& out, bool in_solve);
  /// X into X_ and Xloc_ (owned + ghost values).
  void load(Vec X);
  /// The evaluation of Xloc_ into scratch_, skipped when scratch_ already holds the evaluation
  /// of the same water against the same committed state, loading and fault on every rank (a
  /// Newton iteration's Jacobian at the residual's state; the trial's own evaluation at the
  /// solver's last state). Collective.
  void evaluate_scratch();
  /// The residual entries at Xloc_ from the evaluation `e` into F (`ok`: Xloc_ in the domain).
  void fill_residual(Vec F, const FlowEval& e, bool ok, bool in_solve);
  /// Linear extrapolation of the last step into trial_.water (the Newton start).
  void predict(double dt);
  /// The trial's own evaluation of its water; false when it left (0, 1) on some rank.
  bool evaluate_trial();
  /// Σ_i flux_i of `e` and max |ΔS_i| of the trial (reductions), into res and trial_.inflow.
  void trial_balance(StepResult& res, const FlowEval& e, bool explicit_step);
  bool in_domain(std::span<const double> V) const;
  /// The line-search pre-check: truncate Y to the fraction-to-boundary (PFLOTRAN style).
  bool precheck(Vec X, Vec Y) const;
  NonlinearSolver::Setup solver_setup();

  MPI_Comm comm_;
  const geometry::CellGraph* graph_ = nullptr;             // not owned (or held by graph_owner_)
  std::shared_ptr<const geometry::CellGraph> graph_owner_; ///< set when shared, else empty
  water::WaterParams water_; ///< kept for the operator and state of a rebind
  TransportParams params_;
  // The objects bound to graph_ (bind() builds them, release() frees them, rebind() both).
  std::unique_ptr<FlowOperator> op_;
  std::unique_ptr<WaterState> state_;
  std::unique_ptr<FlowDiagnostics> diagnostics_;
  std::unique_ptr<JacobianFactors> factors_; ///< G, D, H of the product form (empty with direct_)
  /// With -transport_jacobian_pattern formable: per face, whether J's pattern holds it (the
  /// faces whose gap allowed a bridge at bind); empty otherwise.
  std::vector<std::uint8_t> pattern_faces_;
  /// Active bridges on faces outside J's pattern, over all ranks (collective; 0 without the
  /// formable pattern).
  long bridges_outside_pattern() const;
  std::unique_ptr<DirectJacobian> direct_;          ///< set when J is assembled directly
  std::unique_ptr<FactorAssembly> factor_assembly_; ///< else: the product form's assembly
  MatHandle J_;                                     ///< the product-form Jacobian (solver's matrix)
  MatHandle P_; ///< the face-graph preconditioning matrix (-transport_pc_matrix faces*) or empty
  VecHandle X_, F_, lower_, upper_; ///< ghosted work copy of the solver's x; residual; VI bounds
  /// With -transport_unknown air: the solver's unknown, its start, the water it stands for,
  /// and dV/dy.
  VecHandle Y_, Y0_, Vy_, slope_;
  PrimaryMap map_;
  bool air_unknown_ = false;
  /// The water the solver's x stands for (x itself with the volume unknown; else Vy_).
  Vec water_of(Vec X);
  void water_to_unknown(Vec V, Vec Y) const;
  void set_discretisation(double dt); ///< β, c and V_start_ of the step about to be solved
  /// β = 1, c = 0: the residual of backward Euler (and forward Euler's step) from V^n.
  void use_backward_euler() { beta_ = 1.0, shift_c_ = 0.0, shift_total_ = 0.0; }
  std::vector<double> Xloc_; ///< owned + ghost values of X_
  FlowEval scratch_;         ///< evaluations of the solver callbacks (never committed)
  /// What scratch_ was evaluated at (evaluate_scratch): the water (owned + ghost), the
  /// committed state's revision, the loading generation and the fault.
  struct ScratchKey {
    bool valid = false;
    std::vector<double> water;
    std::uint64_t revision = 0, loading = 0;
    TestFault::Kind fault = TestFault::Kind::None;
  } scratch_key_;
  TrialState trial_;
  /// sample_within_step's water (owned + ghost) and evaluation (values only)
  std::vector<double> within_water_;
  FlowEval within_eval_;
  double dt_ = 0.0; ///< Δt of the step being solved (set by try_step only)
  /// The step's discretisation, R = V − (V^n + c (V^n − V^{n−1})) − β Δt f(V): β = 1, c = 0
  /// for backward Euler; variable-step BDF2 with ω = Δt/Δt_{n−1}: β = (1+ω)/(1+2ω),
  /// c = ω²/(1+2ω). The Jacobian takes β Δt.
  double beta_ = 1.0, shift_c_ = 0.0;
  std::vector<double> V_start_;    ///< V^n + c (V^n − V^{n−1}) of the owned cells
  double literal_pending_ = 0.0;   ///< the trial step's LiteralOutcome::destroyed
  double literal_destroyed_ = 0.0; ///< summed over accepted steps
  bool overfull_allowed_ = false;  ///< allow_overfull()
  /// -transport_limit_literal: its pairs in their order (set by bind), the transfers of one
  /// step and the water they act on
  struct LiteralFace {
    std::size_t i, j, face; ///< j = LiteralTransfer::kBoundary for a boundary pair
  };
  std::vector<LiteralFace> literal_faces_;
  std::vector<LiteralTransfer> literal_transfers_;
  std::vector<double> literal_water_;
  /// Applies the literal pass to trial_.water (V^n + the pass); one rank.
  void literal_step(StepResult& res, const FlowEval& e);
  std::vector<double> shifts_; ///< c (V^n − V^{n−1}) per owned cell, for its reproducible sum
  double shift_total_ = 0.0;   ///< Σ c (V^n − V^{n−1}) over all cells
  NonfiniteRecord nonfinite_;
  /// pre-check counters (the pre-check is a const callback): updates scaled (the same on
  /// every rank), cells of this rank chopped
  mutable long long scaled_updates_ = 0, chopped_cells_ = 0;
  /// updates with a chopped cell on some rank (the same on every rank), steps solved again
  /// without the chop, and whether the chop is off for the solve under way
  mutable long long chop_updates_ = 0;
  long long unchopped_retries_ = 0;
  bool chop_suspended_ = false;
  TestFault::Kind fault_ = TestFault::Kind::None; ///< test-only injection
  PetscLogStage stage_residual_ = 0, stage_jacobian_ = 0, stage_solve_ = 0;
  std::unique_ptr<NonlinearSolver> solver_; ///< built last on the matrices and vectors above
};

} // namespace wetpack::transport
