// FlowProblem: the operator, the state, the solver and the diagnostics put together, one step
// at a time (see flow_problem.hpp for the equations, MODEL.md §4–§5).
#include "wetpack/transport/flow_problem.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/parallel/reproducible_sum.hpp"
#include "wetpack/transport/grain_ordering.hpp"
#include "wetpack/transport/residual_terms.hpp"

namespace wetpack::transport {
namespace {

MatHandle product_matrix(const JacobianFactors& f) {
  MatHandle J;
  WP_PETSC(MatMatMult(f.G, f.D, MAT_INITIAL_MATRIX, PETSC_DEFAULT, J.out()));
  return J;
}

/// out[i] = f(i, in[i]) over the owned entries of two vectors of the same layout.
template <class F> void map_owned(Vec in, Vec out, F&& f) {
  PetscInt n = 0;
  WP_PETSC(VecGetLocalSize(in, &n));
  const PetscScalar* a = nullptr;
  PetscScalar* b = nullptr;
  WP_PETSC(VecGetArrayRead(in, &a));
  WP_PETSC(VecGetArray(out, &b));
  for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i)
    b[i] = f(i, a[i]);
  WP_PETSC(VecRestoreArray(out, &b));
  WP_PETSC(VecRestoreArrayRead(in, &a));
}

} // namespace

FlowProblem::FlowProblem(MPI_Comm comm, const geometry::CellGraph& graph,
                         const water::WaterParams& water, const TransportParams& params)
    : comm_(comm), water_(water), params_(params), stage_residual_(log_stage("Residual")),
      stage_jacobian_(log_stage("Jacobian")), stage_solve_(log_stage("Solve")) {
  bind(graph);
}

FlowProblem::FlowProblem(MPI_Comm comm, std::shared_ptr<const geometry::CellGraph> graph,
                         const water::WaterParams& water, const TransportParams& params)
    : FlowProblem(comm, *graph, water, params) {
  graph_owner_ = std::move(graph);
}

FlowProblem::~FlowProblem() {
  release();
}

void FlowProblem::bind(const geometry::CellGraph& graph) {
  // Everything that depends on the graph, in the order of the former member initialisers
  // (operator, state, diagnostics, factors, matrices, vectors, solver last); the committed
  // state, the loading, inflow and statistics are the caller's (rebind restores them).
  // Its cost (J's pattern by the symbolic product, the direct assembly's positions, the
  // bridge network's constants, first-touch allocation) is the log stage "Setup".
  StageGuard stage(log_stage("Setup"));
  static const PetscLogEvent ev_operator = term_event("WpSetupOperator");
  static const PetscLogEvent ev_pattern = term_event("WpSetupPattern");
  static const PetscLogEvent ev_assembly = term_event("WpSetupAssembly");
  graph_ = &graph;
  if (params_.limits.literal) {
    int size = 1;
    MPI_Comm_size(comm_, &size);
    if (size > 1) // read_config refuses it (a bad input); FlowProblem's own users too
      throw RunError("internal: -transport_limit_literal on more than one rank");
    // The pairs in grain-id order, each once (from its lower id), as the authors' contact list
    // holds them; a boundary pair at the cell whose cut face carries its flux (the top cell's
    // on wetting, the bottom cell's on drainage). One rank: every neighbour is an owned cell
    // (a periodic image maps to its owned cell, CellGraph), so face_cell is its index.
    std::vector<std::size_t> order(graph.n_owned);
    for (std::size_t i = 0; i < graph.n_owned; ++i)
      order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return graph.gid[a] < graph.gid[b]; });
    literal_faces_.clear();
    for (const std::size_t i : order)
      for (int f = graph.face_begin[i]; f < graph.face_begin[i + 1]; ++f) {
        const auto fu = static_cast<std::size_t>(f);
        if (graph.face_cut[fu] != 0) {
          literal_faces_.push_back({i, LiteralTransfer::kBoundary, fu});
          continue;
        }
        const auto j = static_cast<std::size_t>(graph.face_cell[fu]);
        if (j >= graph.n_owned)
          throw RunError("internal: -transport_limit_literal met a ghost cell on one rank");
        if (graph.gid[j] > graph.gid[i])
          literal_faces_.push_back({i, j, fu});
      }
  }
  if (params_.reproducible)
    set_grain_ordering_rows(comm_, graph);
  {
    EventScope e(ev_operator);
    op_ = std::make_unique<FlowOperator>(comm_, graph, water_, params_);
    state_ = std::make_unique<WaterState>(comm_, graph, water_);
    diagnostics_ = std::make_unique<FlowDiagnostics>(comm_, *op_, *state_);
  }
  const bool direct = params_.jacobian != "product";
  // With frozen grains a face whose gap rules out a bridge never holds one, so its entries of
  // G, D and H are zero whatever the water: J's pattern leaves them out (formable), in either
  // assembly.
  const bool formable = params_.jacobian_pattern == "formable";
  std::vector<std::uint8_t>& keep = pattern_faces_; // J's faces (with formable)
  keep.clear();
  if (formable) {
    keep.assign(graph.n_faces(), 0);
    for (std::size_t f = 0; f < graph.n_faces(); ++f)
      keep[f] = state_->bridges().can_form(f) ? 1 : 0;
  }
  {
    EventScope e(ev_pattern);
    if (direct) {
      // The direct assembly writes J's values itself and needs no factor matrices: J's pattern
      // is made from the graph and the ghost cells' rows of D (the same as MatMatMult's,
      // checked by the direct-assembly tests), without G, D, H and the product's own data.
      direct_ = std::make_unique<DirectJacobian>(comm_, graph, keep);
      J_ = direct_->matrix();
    } else {
      factors_ = std::make_unique<JacobianFactors>(comm_, graph, keep);
      J_ = product_matrix(*factors_);
    }
  }
  {
    EventScope e(ev_assembly); // the positions J's values are written to, either way
    if (direct) {
      direct_->locate(J_);
    } else {
      factor_assembly_ =
          std::make_unique<FactorAssembly>(*op_, *factors_, J_, formable ? &keep : nullptr);
    }
  }
  if (params_.pc_matrix == "faces")
    P_ = face_graph_matrix(comm_, graph);
  X_ = duplicate(state_->water());
  F_ = duplicate(state_->water());
  lower_ = duplicate(state_->water());
  upper_ = duplicate(state_->water());
  map_ = PrimaryMap{water_.s_rc};
  // The VI bounds are on the water volume: with them the volume is the unknown (the option
  // reader refuses -transport_unknown air with -transport_bounds vi).
  air_unknown_ = params_.primary == "air" && params_.bounds == BoundStrategy::PreCheck;
  if (air_unknown_) {
    Y_ = duplicate(state_->water());
    Y0_ = duplicate(state_->water());
    Vy_ = duplicate(state_->water());
    slope_ = duplicate(state_->water());
  }
  solver_ = std::make_unique<NonlinearSolver>(
      comm_, F_, J_, [this](Vec X, Vec F) { residual(water_of(X), F, scratch_, true); },
      [this](Vec X, Mat A, Mat P) {
        form_jacobian(water_of(X), A, P);
        if (!air_unknown_)
          return;
        // J_y = J_V diag(dV/dy): each column scaled by its cell's slope.
        map_owned(X, slope_, [this](std::size_t i, double y) {
          return map_.slope(y, graph_->void_volume[i]);
        });
        WP_PETSC(MatDiagonalScale(J_, nullptr, slope_));
      },
      solver_setup());
  // The option reader already gives a VI -flow_snes_type the volume unknown; this catches a
  // FlowProblem built from parameters that did not go through it.
  if (air_unknown_ && solver_->is_vi())
    throw InputError("option -flow_snes_type: a VI solver bounds the water volume; use "
                     "-transport_unknown volume with it");
  trial_ = TrialState{};
  trial_.water = duplicate(state_->water());
  scratch_ = FlowEval{};
  scratch_.resize(graph);
  trial_.eval.resize(graph, Derivatives::Without); // values only: what a commit keeps
  Xloc_.clear();
  scratch_key_ = ScratchKey{};
}

Vec FlowProblem::water_of(Vec X) {
  if (!air_unknown_)
    return X;
  // A cell still at its starting unknown has exactly its starting water: the round trip
  // V -> y -> V is exact only to rounding, and the bridges' angle rule has a kink at the
  // committed volume (growing or shrinking), which a rounded start would put on its other side.
  const PetscScalar *y = nullptr, *y0 = nullptr, *v0 = nullptr;
  PetscScalar* v = nullptr;
  WP_PETSC(VecGetArrayRead(X, &y));
  WP_PETSC(VecGetArrayRead(Y0_, &y0));
  WP_PETSC(VecGetArrayRead(trial_.water, &v0));
  WP_PETSC(VecGetArray(Vy_, &v));
  for (std::size_t i = 0; i < graph_->n_owned; ++i)
    v[i] = y[i] == y0[i] ? v0[i] : map_.to_water(y[i], graph_->void_volume[i]);
  WP_PETSC(VecRestoreArray(Vy_, &v));
  WP_PETSC(VecRestoreArrayRead(trial_.water, &v0));
  WP_PETSC(VecRestoreArrayRead(Y0_, &y0));
  WP_PETSC(VecRestoreArrayRead(X, &y));
  return Vy_;
}

void FlowProblem::water_to_unknown(Vec V, Vec Y) const {
  map_owned(V, Y,
            [this](std::size_t i, double v) { return map_.to_unknown(v, graph_->void_volume[i]); });
}

void FlowProblem::release() {
  // The reverse order of bind(): the solver before the matrices and vectors it was built on,
  // the diagnostics before the operator and state they refer to.
  solver_.reset();
  slope_ = VecHandle{};
  Vy_ = VecHandle{};
  Y0_ = VecHandle{};
  Y_ = VecHandle{};
  trial_ = TrialState{};
  upper_ = VecHandle{};
  lower_ = VecHandle{};
  F_ = VecHandle{};
  X_ = VecHandle{};
  direct_.reset();
  factor_assembly_.reset();
  P_ = MatHandle{};
  J_ = MatHandle{};
  factors_.reset();
  diagnostics_.reset();
  state_.reset();
  op_.reset();
}

NonlinearSolver::Setup FlowProblem::solver_setup() {
  // Bounds strictly inside (0, 1) for the VI strategy.
  PetscScalar *lo = nullptr, *up = nullptr;
  WP_PETSC(VecGetArray(lower_, &lo));
  WP_PETSC(VecGetArray(upper_, &up));
  for (std::size_t i = 0; i < graph_->n_owned; ++i) {
    lo[i] = params_.bound_margin * graph_->void_volume[i];
    up[i] = (1.0 - params_.bound_margin) * graph_->void_volume[i];
  }
  WP_PETSC(VecRestoreArray(lower_, &lo));
  WP_PETSC(VecRestoreArray(upper_, &up));
  NonlinearSolver::Setup s;
  s.vi = params_.bounds == BoundStrategy::VI;
  s.lower = lower_;
  s.upper = upper_;
  s.precheck = [this](Vec X, Vec Y) { return precheck(X, Y); };
  s.pc_reuse = params_.pc_reuse;
  s.preconditioning = P_.get();
  s.reproducible = params_.reproducible;
  return s;
}

void FlowProblem::set_uniform_saturation(double S) {
  std::vector<double> V(graph_->n_owned);
  for (std::size_t i = 0; i < graph_->n_owned; ++i)
    V[i] = S * graph_->void_volume[i];
  set_water(V, true);
}

void FlowProblem::set_loading(const Loading& loading) {
  const Loading& now = op_->loading();
  if (loading.phase != now.phase || loading.mode != now.mode)
    state_->drop_predictor();
  op_->set_loading(loading);
}

void FlowProblem::allow_overfull() {
  if (!params_.limits.literal)
    throw RunError("internal: overfull cells without -transport_limit_literal");
  overfull_allowed_ = true;
}

bool FlowProblem::in_domain(std::span<const double> V) const {
  bool ok = true;
  for (std::size_t i = 0; i < graph_->n_owned && ok; ++i)
    ok = std::isfinite(V[i]) && V[i] > 0.0 && (overfull_allowed_ || V[i] < graph_->void_volume[i]);
  return ok;
}

void FlowProblem::load(Vec X) {
  WP_PETSC(VecCopy(X, X_));
  ghost_update(X_);
  local_values(X_, graph_->n_local(), Xloc_);
}

void FlowProblem::evaluate_scratch() {
  ScratchKey& k = scratch_key_;
  const bool same = k.valid && k.revision == state_->revision() &&
                    k.loading == op_->loading_generation() && k.fault == fault_ && k.water == Xloc_;
  if (all_ok(comm_, same))
    return;
  k.valid = false; // until the evaluation is complete (it may throw)
  op_->evaluate(state_->base(), Xloc_, scratch_, fault_);
  k.water = Xloc_;
  k.revision = state_->revision();
  k.loading = op_->loading_generation();
  k.fault = fault_;
  k.valid = true;
}

void FlowProblem::residual(Vec X, Vec F, FlowEval& out, bool in_solve) {
  StageGuard stage(stage_residual_);
  load(X);
  const bool ok = in_domain(Xloc_);
  if (!ok && in_solve)
    solver_->flag_function_domain_error();
  if (fault_ == TestFault::Kind::Throw && in_solve)
    throw RunError("test fault: an exception thrown inside the residual evaluation "
                   "(WETPACK_TEST_FAULT=throw_residual)");
  if (&out == &scratch_) {
    evaluate_scratch();
  } else {
    op_->evaluate(state_->base(), Xloc_, out, fault_);
  }
  fill_residual(F, out, ok, in_solve);
}

void FlowProblem::fill_residual(Vec F, const FlowEval& out, bool ok, bool in_solve) {
  // V^n, or with BDF2 V^n + c (V^n − V^{n−1}) (set_discretisation)
  const std::span<const double> V_old =
      shift_c_ != 0.0 ? std::span<const double>(V_start_) : state_->water_local();
  const double dt_eff = beta_ * dt_;
  PetscScalar* r = nullptr;
  WP_PETSC(VecGetArray(F, &r));
  bool finite = true;
  {
    // The storage term's entries, and the sum of the terms (the event ends inside the stage).
    static const PetscLogEvent storage_event = term_event("WpStorage");
    EventScope scope(storage_event);
    for (std::size_t i = 0; i < graph_->n_owned; ++i) {
      r[i] = ok ? FlowOperator::residual(out, i, Xloc_[i], V_old[i], dt_eff)
                : std::numeric_limits<double>::quiet_NaN();
      if (ok && fault_ == TestFault::Kind::Residual && graph_->gid[i] == 0)
        r[i] = std::numeric_limits<double>::quiet_NaN();
      if (ok && !std::isfinite(r[i])) {
        finite = false;
        nonfinite_.note("residual", i, *graph_, state_->bridges(), out.bridges);
      }
    }
  }
  WP_PETSC(VecRestoreArray(F, &r));
  if (!finite && in_solve)
    solver_->flag_function_domain_error();
}

void FlowProblem::form_jacobian(Vec X, Mat A, Mat P) {
  StageGuard stage(stage_jacobian_);
  load(X);
  if (!in_domain(Xloc_))
    solver_->flag_jacobian_domain_error();
  // Usually the state of the residual just evaluated: its bridges and fluxes are reused.
  evaluate_scratch();
  if (P != J_.get())
    throw RunError("FlowProblem: the preconditioning matrix must be the product matrix");
  // A non-finite entry is noted and left in: the linear solve then fails on every rank
  // (DIVERGED_LINEAR_SOLVE) and the step is cut.
  if (direct_) {
    direct_->assemble(*op_, state_->bridges(), scratch_, beta_ * dt_, J_, nonfinite_, fault_);
  } else {
    factor_assembly_->assemble(state_->bridges(), scratch_, beta_ * dt_, *factors_, J_, nonfinite_,
                               fault_);
  }
  if (A != P) {
    WP_PETSC(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY));
    WP_PETSC(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY));
  }
}

bool FlowProblem::precheck(Vec X, Vec Y) const {
  // PETSc's line search tries X − λY. First the chop at S_rc (cell by cell), then Y is
  // scaled so no cell covers more than the fraction-to-boundary of its distance to S = 0 or
  // S = 1 (that scaling keeps the direction; the chop changes it, for the few cells it stops).
  const PetscScalar *x = nullptr, *y = nullptr;
  WP_PETSC(VecGetArrayRead(X, &x));
  WP_PETSC(VecGetArrayRead(Y, &y));
  double scale = 1.0;
  const double tau = params_.fraction_to_boundary;
  bool chopped = false;
  if (params_.chop_air > 0.0 && map_.s_rc < 1.0 && !chop_suspended_) {
    // A cell that this update would carry from below S_rc (where the entrapped air's pressure
    // starts) to above it goes at most chop_air of the air region's width (in the unknown)
    // past S_rc: the linearisation below S_rc does not see the air's stiffness.
    PetscScalar* yw = nullptr;
    WP_PETSC(VecRestoreArrayRead(Y, &y));
    WP_PETSC(VecGetArray(Y, &yw));
    for (std::size_t i = 0; i < graph_->n_owned; ++i) {
      const double Vv = graph_->void_volume[i], kink = map_.s_rc * Vv, to = x[i] - yw[i];
      const double reach = params_.chop_air * (1.0 - map_.s_rc) * Vv;
      if (x[i] <= kink && to > kink + reach) {
        yw[i] = x[i] - (kink + reach);
        chopped = true;
        ++chopped_cells_;
      }
    }
    WP_PETSC(VecRestoreArray(Y, &yw));
    WP_PETSC(VecGetArrayRead(Y, &y));
    int any = chopped ? 1 : 0;
    MPI_Allreduce(MPI_IN_PLACE, &any, 1, MPI_INT, MPI_MAX, comm_);
    chopped = any != 0;
    if (chopped)
      ++chop_updates_;
  }
  for (std::size_t i = 0; i < graph_->n_owned; ++i) {
    // With the air unknown every finite unknown stands for S < 1: only the way to S = 0 is
    // bounded (an update that raises the unknown, −Y > 0, is not truncated).
    if (air_unknown_ && y[i] < 0.0)
      continue;
    const double step = -y[i], room = step < 0 ? x[i] : graph_->void_volume[i] - x[i];
    if (step != 0.0 && std::abs(step) > tau * room)
      scale = std::min(scale, tau * room / std::abs(step));
  }
  WP_PETSC(VecRestoreArrayRead(X, &x));
  WP_PETSC(VecRestoreArrayRead(Y, &y));
  MPI_Allreduce(MPI_IN_PLACE, &scale, 1, MPI_DOUBLE, MPI_MIN, comm_);
  if (!(scale < 1.0))
    return chopped;
  WP_PETSC(VecScale(Y, scale));
  ++scaled_updates_;
  return true;
}

FlowProblem::PrecheckCounts FlowProblem::precheck_counts() const {
  long long chopped = chopped_cells_;
  MPI_Allreduce(MPI_IN_PLACE, &chopped, 1, MPI_LONG_LONG, MPI_SUM, comm_);
  return {scaled_updates_, chopped, unchopped_retries_};
}

void FlowProblem::set_discretisation(double dt) {
  use_backward_euler();
  const double last = state_->predictor_dt();
  if (!bdf2() || !(last > 0.0))
    return;
  const double w = dt / last;
  // The controller grows a step at most 2×; a larger ratio follows a step shortened to land on
  // a stage or the end time, whose change would be extrapolated by c = ω²/(1+2ω) (50× at
  // ω = 100) and which breaks BDF2's zero-stability (ω < 1 + √2): such a step is backward Euler.
  if (w > 2.0)
    return;
  beta_ = (1.0 + w) / (1.0 + 2.0 * w);
  shift_c_ = w * w / (1.0 + 2.0 * w);
  const auto V = state_->water_local();
  V_start_.assign(V.begin(), V.begin() + static_cast<long>(graph_->n_owned));
  const PetscScalar* d = nullptr;
  WP_PETSC(VecGetArrayRead(state_->predictor_change(), &d));
  shifts_.resize(graph_->n_owned); // kept: no allocation per step
  for (std::size_t i = 0; i < graph_->n_owned; ++i) {
    shifts_[i] = shift_c_ * d[i];
    V_start_[i] += shifts_[i];
  }
  WP_PETSC(VecRestoreArrayRead(state_->predictor_change(), &d));
  shift_total_ += parallel::reproducible_sum(comm_, shifts_); // rank-independent bits
}

void FlowProblem::predict(double dt) {
  WP_PETSC(VecCopy(state_->water(), trial_.water));
  // (Not with SNESVI: from an extrapolated start its active-set iteration was seen to stall,
  // so the VI solve starts from V^n.)
  if (!params_.predictor || solver_->is_vi() || !(state_->predictor_dt() > 0.0))
    return;
  // Initial guess by linear extrapolation of the last step, kept well inside (0, V_void):
  // the first Newton update restores the exact water balance whatever the guess.
  PetscScalar* x = nullptr;
  const PetscScalar* d = nullptr;
  WP_PETSC(VecGetArray(trial_.water, &x));
  WP_PETSC(VecGetArrayRead(state_->predictor_change(), &d));
  const double ratio = dt / state_->predictor_dt();
  for (std::size_t i = 0; i < graph_->n_owned; ++i) {
    const double v = x[i], room = graph_->void_volume[i] - v;
    x[i] = std::clamp(v + ratio * d[i], 0.5 * v, v + 0.5 * room);
  }
  WP_PETSC(VecRestoreArrayRead(state_->predictor_change(), &d));
  WP_PETSC(VecRestoreArray(trial_.water, &x));
}

bool FlowProblem::evaluate_trial() {
  // The trial's own evaluation (bridge state θ^{n+1}, V_br^{n+1} and the boundary inflow of
  // the solved water), into the trial. When the solver last evaluated exactly this water
  // against this state (the usual case), that evaluation is the same numbers and its values
  // are copied from the scratch; otherwise the water is evaluated afresh. The trial (and the
  // diagnostics' committed evaluation it becomes) keeps the values alone: its derivatives
  // are never read, and without them a committed evaluation takes about a third of the
  // scratch's memory per face.
  residual(trial_.water, F_, scratch_, false);
  trial_.eval.assign_values(scratch_);
  scratch_key_.valid = false;
  trial_.water_local = Xloc_;
  const bool physical = all_ok(comm_, in_domain(trial_.water_local));
  if (!physical)
    for (std::size_t i = 0; i < graph_->n_owned; ++i)
      if (!std::isfinite(trial_.water_local[i]))
        nonfinite_.note("state", i, *graph_, state_->bridges(), trial_.eval.bridges);
  return physical;
}

void FlowProblem::trial_balance(StepResult& res, const FlowEval& e, bool explicit_step) {
  const auto V_old = state_->water_local();
  double max_dS = 0.0;
  for (std::size_t i = 0; i < graph_->n_owned; ++i) {
    const double dV =
        explicit_step ? dt_ * std::abs(e.flux[i]) : std::abs(trial_.water_local[i] - V_old[i]);
    max_dS = std::max(max_dS, dV / graph_->void_volume[i]);
  }
  const double inflow = parallel::reproducible_sum(
      comm_, std::span<const double>(e.flux.data(), graph_->n_owned)); // rank-independent bits
  MPI_Allreduce(MPI_IN_PLACE, &max_dS, 1, MPI_DOUBLE, MPI_MAX, comm_);
  trial_.inflow = explicit_step ? dt_ * inflow : beta_ * dt_ * inflow + shift_total_;
  res.boundary_in = trial_.inflow;
  res.sample_dS = trial_.inflow / op_->void_total();
  res.max_dS = max_dS;
}

FlowProblem::StepResult FlowProblem::try_step(double dt) {
  StepResult res;
  trial_.ready = false;
  dt_ = dt;
  chop_suspended_ = false; // also after a retry that threw
  set_discretisation(dt);
  NonlinearSolver::Outcome out;
  {
    StageGuard stage(stage_solve_);
    const auto solve_from_prediction = [&] {
      predict(dt);
      if (air_unknown_) {
        // The start (the predicted water in trial_.water) stays there during the solve.
        water_to_unknown(trial_.water, Y0_);
        WP_PETSC(VecCopy(Y0_, Y_));
        const NonlinearSolver::Outcome o = solver_->solve(Y_);
        WP_PETSC(VecCopy(water_of(Y_), trial_.water));
        return o;
      }
      return solver_->solve(trial_.water);
    };
    const long long chops_before = chop_updates_;
    out = solve_from_prediction();
    if (!out.converged && chop_updates_ > chops_before) {
      // A chopped update is not always a descent direction: where the line search then fails,
      // the same step is solved once more without the chop before the step is cut.
      ++unchopped_retries_;
      chop_suspended_ = true; // until the next step (try_step resets it)
      const NonlinearSolver::Outcome first = out;
      out = solve_from_prediction();
      chop_suspended_ = false;
      out.iterations += first.iterations;
      out.linear_iterations += first.linear_iterations;
    }
  }
  res.snes_iterations = out.iterations;
  res.ksp_iterations = out.linear_iterations;
  res.reason = out.reason;
  res.converged = out.converged;
  if (!res.converged)
    return res;
  if (fault_ == TestFault::Kind::State) {
    PetscScalar* x = nullptr;
    WP_PETSC(VecGetArray(trial_.water, &x));
    for (std::size_t i = 0; i < graph_->n_owned; ++i)
      if (graph_->gid[i] == 0)
        x[i] = std::numeric_limits<double>::quiet_NaN();
    WP_PETSC(VecRestoreArray(trial_.water, &x));
  }
  if (!evaluate_trial()) {
    res.converged = false;
    res.reason = "STATE_OUTSIDE_(0,1)";
    return res;
  }
  trial_balance(res, trial_.eval, false);
  trial_.dt = dt;
  trial_.ready = true;
  trial_.fluxes = true;
  return res;
}

FlowProblem::StepResult FlowProblem::try_explicit_step(double dt) {
  // One bridge, suction and flux evaluation per step: the fluxes at V^n are those of the
  // committed evaluation (the diagnostics' cache, which the last accept() filled with its
  // trial's evaluation when no bridge formed or ruptured), and the new water's evaluation is
  // bridges and suction only, values without derivatives (what the commit and the next step
  // read).
  StepResult res;
  trial_.ready = false;
  dt_ = dt;
  use_backward_euler(); // forward Euler reads V^n and Δt
  {
    StageGuard stage(stage_residual_);
    const FlowEval& e = diagnostics_->committed_with_fluxes();
    Xloc_.assign(state_->water_local().begin(), state_->water_local().end());
    if (params_.limits.literal) {
      literal_step(res, e); // the pass on V^n writes the new water and the step's balance
    } else {
      fill_residual(F_, e, in_domain(Xloc_), false); // F = −dt f(V^n)
      WP_PETSC(VecWAXPY(trial_.water, -1.0, F_, state_->water()));
      trial_balance(res, e, true);
    }
    trial_.water_local = Xloc_; // V^n: the balance reads only the fluxes here
  }
  load(trial_.water);
  res.converged = all_ok(comm_, in_domain(Xloc_));
  res.reason = res.converged ? "EXPLICIT" : "STATE_OUTSIDE_(0,1)";
  if (!res.converged)
    return res;
  // Bridge state (θ^{n+1}, V_br^{n+1}) of the new water, committed by accept().
  {
    StageGuard stage(stage_residual_);
    op_->evaluate_suction(state_->base(), Xloc_, trial_.eval, TestFault::Kind::None,
                          Derivatives::Without);
  }
  trial_.water_local = Xloc_;
  trial_.dt = dt;
  trial_.ready = true;
  trial_.fluxes = false;
  return res;
}

void FlowProblem::literal_step(StepResult& res, const FlowEval& e) {
  // Instead of the forward-Euler update and its balance (trial_balance): every owned entry of
  // trial_.water and every balance field of res is written here.
  const geometry::CellGraph& g = *graph_;
  const std::size_t n = g.n_owned;
  literal_transfers_.clear();
  for (const LiteralFace& lf : literal_faces_)
    if (const double q = e.faces.Q[lf.face]; q != 0.0)
      literal_transfers_.push_back({lf.i, lf.j, q});
  std::vector<double>& V = literal_water_;
  V.assign(Xloc_.begin(), Xloc_.begin() + static_cast<std::ptrdiff_t>(n));
  const LiteralOutcome o = literal_pass(V, std::span<const double>(g.void_volume.data(), n),
                                        literal_transfers_, dt_, params_.limits);
  // Sources (homogeneous loading, which the authors' code has commented out) add dt B_i after
  // the pass, unlimited.
  double sourced = 0.0;
  if (!e.faces.source.empty())
    for (std::size_t i = 0; i < n; ++i) {
      V[i] += dt_ * e.faces.source[i];
      sourced += dt_ * e.faces.source[i];
    }
  PetscScalar* x = nullptr;
  WP_PETSC(VecGetArray(trial_.water, &x));
  double max_dS = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    max_dS = std::max(max_dS, std::abs(V[i] - Xloc_[i]) / g.void_volume[i]);
    x[i] = V[i];
  }
  WP_PETSC(VecRestoreArray(trial_.water, &x));
  trial_.inflow = o.boundary - o.destroyed + sourced; // what the sample gained
  res.boundary_in = trial_.inflow;
  res.sample_dS = trial_.inflow / op_->void_total();
  res.max_dS = max_dS;
  literal_pending_ = o.destroyed;
}

int FlowProblem::refresh_face_geometry() {
  op_->refresh_geometry();
  state_->refresh_geometry();
  // The committed state's evaluation at the new gaps (the diagnostics' cache, values only).
  const int changed = state_->update_topology(diagnostics_->committed().bridges);
  scratch_key_.valid = false;
  // Moved grains may bring a bridge onto a face J's formable pattern left out (the pattern is
  // the tessellation's; `auto` keeps every face for moving grains).
  if (const long outside = bridges_outside_pattern(); outside > 0)
    throw InputError("option -transport_jacobian_pattern formable: " + std::to_string(outside) +
                     " faces hold a bridge after the grains moved, outside the Jacobian's "
                     "pattern; use -transport_jacobian_pattern all with moving grains");
  return changed;
}

long FlowProblem::bridges_outside_pattern() const {
  long outside = 0;
  if (params_.jacobian_pattern != "formable")
    return 0; // every face (the same answer on every rank: no reduction)
  for (std::size_t f = 0; f < pattern_faces_.size(); ++f)
    outside += !pattern_faces_[f] && state_->bridges().active(f) ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &outside, 1, MPI_LONG, MPI_SUM, comm_);
  return outside;
}

SampleState FlowProblem::sample_within_step(double tau) {
  if (!trial_.ready)
    throw RunError("internal: sample_within_step() without a solved step");
  const auto V0 = state_->water_local();
  const std::vector<double>& V1 = trial_.water_local;
  within_water_.resize(V0.size());
  for (std::size_t i = 0; i < V0.size(); ++i)
    within_water_[i] = V0[i] + tau * (V1[i] - V0[i]);
  StageGuard stage(stage_residual_);
  op_->evaluate_suction(state_->base(), within_water_, within_eval_, TestFault::Kind::None,
                        Derivatives::Without);
  return diagnostics_->sample_of(within_eval_, within_water_, false);
}

void FlowProblem::accept() {
  literal_destroyed_ += literal_pending_;
  literal_pending_ = 0.0;
  const bool changed = state_->commit(trial_);
  trial_.ready = false;
  use_backward_euler(); // a residual between steps is backward Euler's
  scratch_key_.valid = false;
  // With no bridge formed or ruptured anywhere, the trial's evaluation is the committed
  // state's (same W, V_br^n = V_br and θ^n = θ, so ΔX = 0 and θ stays): no re-evaluation.
  if (!changed)
    diagnostics_->adopt(trial_.eval, trial_.fluxes);
}

double FlowProblem::explicit_stability_limit() {
  // J = I − (G D + H) at the committed state (Δt = 1), in matrices of its own: no step state.
  FlowEval e;
  NonfiniteRecord unused;
  op_->evaluate(state_->base(), state_->water_local(), e);
  JacobianFactors f(comm_, *graph_);
  op_->assemble_factors(state_->bridges(), e, f, unused);
  MatHandle M = product_matrix(f);
  FlowOperator::form_jacobian(f, 1.0, M);
  WP_PETSC(MatShift(M, -1.0));
  PetscReal norm = 0.0;
  WP_PETSC(MatNorm(M, NORM_INFINITY, &norm));
  return norm > 0.0 ? 2.0 / norm : std::numeric_limits<double>::infinity();
}

std::vector<double> FlowProblem::predictor_change() const {
  const PetscScalar* d = nullptr;
  WP_PETSC(VecGetArrayRead(state_->predictor_change(), &d));
  std::vector<double> out(d, d + graph_->n_owned);
  WP_PETSC(VecRestoreArrayRead(state_->predictor_change(), &d));
  return out;
}

} // namespace wetpack::transport
