// FlowProblem, stepping and state: one backward-Euler or forward-Euler trial step, accepting
// it (angles, topology, statistics), and the sample numbers of the committed state. The
// residual and Jacobian are in flow_problem.cpp.
#include <algorithm>
#include <cmath>
#include <limits>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/transport/flow_problem.hpp"
#include "wetpack/water/capillary_force.hpp"
#include "wetpack/water/suction.hpp"

namespace wetpack::transport {

FlowProblem::StepResult FlowProblem::try_step(double dt) {
  StepResult res;
  dt_ = dt;
  WP_PETSC(VecCopy(V_, V_old_));
  ghost_update(V_old_);
  local_values(V_old_, Vold_loc_);
  WP_PETSC(VecCopy(V_, trial_));
  // (Not with SNESVI: from an extrapolated start its active-set iteration was seen to stall,
  // so the VI solve starts from V^n.)
  if (params_.predictor && !is_vi_ && last_dt_ > 0.0) {
    // Initial guess by linear extrapolation of the last step, kept well inside (0, V_void):
    // the first Newton update restores the exact water balance whatever the guess.
    PetscScalar* x = nullptr;
    const PetscScalar* d = nullptr;
    WP_PETSC(VecGetArray(trial_, &x));
    WP_PETSC(VecGetArrayRead(last_change_, &d));
    const double ratio = dt / last_dt_;
    for (std::size_t i = 0; i < graph_->n_owned; ++i) {
      const double v = x[i], room = graph_->void_volume[i] - v;
      x[i] = std::clamp(v + ratio * d[i], 0.5 * v, v + 0.5 * room);
    }
    WP_PETSC(VecRestoreArrayRead(last_change_, &d));
    WP_PETSC(VecRestoreArray(trial_, &x));
  }
  WP_PETSC(PetscLogStagePush(stage_solve_));
  WP_PETSC(SNESSolve(snes_, nullptr, trial_));
  WP_PETSC(PetscLogStagePop());
  SNESConvergedReason reason;
  WP_PETSC(SNESGetConvergedReason(snes_, &reason));
  PetscInt its = 0, lits = 0;
  WP_PETSC(SNESGetIterationNumber(snes_, &its));
  WP_PETSC(SNESGetLinearSolveIterations(snes_, &lits));
  res.snes_iterations = static_cast<int>(its);
  res.ksp_iterations = static_cast<int>(lits);
  res.reason = SNESConvergedReasons[reason];
  res.converged = reason > 0;
  if (!res.converged) return res;
  if (fault_ == TestFault::Kind::State) {
    PetscScalar* x = nullptr;
    WP_PETSC(VecGetArray(trial_, &x));
    for (std::size_t i = 0; i < graph_->n_owned; ++i)
      if (graph_->gid[i] == 0) x[i] = std::numeric_limits<double>::quiet_NaN();
    WP_PETSC(VecRestoreArray(trial_, &x));
  }
  // Final residual evaluation: the bridge state and the boundary inflow of the accepted state.
  WP_PETSC(form_function(trial_, F_));
  local_values(X_, Vloc_);
  const bool physical = all_ok(comm_, in_domain(Vloc_));
  if (!physical) {
    for (std::size_t i = 0; i < graph_->n_owned; ++i)
      if (!std::isfinite(Vloc_[i])) note_nonfinite("state", i, eval_);
    res.converged = false;
    res.reason = "STATE_OUTSIDE_(0,1)";
    return res;
  }
  double inflow = 0.0, max_dS = 0.0;
  for (std::size_t i = 0; i < graph_->n_owned; ++i) {
    inflow += flux_[i];
    max_dS = std::max(max_dS, std::abs(Vloc_[i] - Vold_loc_[i]) / graph_->void_volume[i]);
  }
  MPI_Allreduce(MPI_IN_PLACE, &inflow, 1, MPI_DOUBLE, MPI_SUM, comm_);
  MPI_Allreduce(MPI_IN_PLACE, &max_dS, 1, MPI_DOUBLE, MPI_MAX, comm_);
  trial_inflow_ = dt * inflow;
  res.boundary_in = trial_inflow_;
  res.max_dS = max_dS;
  return res;
}

FlowProblem::StepResult FlowProblem::try_explicit_step(double dt) {
  StepResult res;
  dt_ = dt;
  WP_PETSC(VecCopy(V_, V_old_));
  ghost_update(V_old_);
  local_values(V_old_, Vold_loc_);
  WP_PETSC(form_function(V_, F_));  // F = −dt f(V^n)
  WP_PETSC(VecWAXPY(trial_, -1.0, F_, V_));
  double inflow = 0.0, max_dS = 0.0;
  for (std::size_t i = 0; i < graph_->n_owned; ++i) {
    inflow += flux_[i];
    max_dS = std::max(max_dS, dt * std::abs(flux_[i]) / graph_->void_volume[i]);
  }
  MPI_Allreduce(MPI_IN_PLACE, &inflow, 1, MPI_DOUBLE, MPI_SUM, comm_);
  MPI_Allreduce(MPI_IN_PLACE, &max_dS, 1, MPI_DOUBLE, MPI_MAX, comm_);
  std::vector<double> trial;
  WP_PETSC(VecCopy(trial_, X_));
  ghost_update(X_);
  local_values(X_, trial);
  res.converged = all_ok(comm_, in_domain(trial));
  res.reason = res.converged ? "EXPLICIT" : "STATE_OUTSIDE_(0,1)";
  res.max_dS = max_dS;
  trial_inflow_ = dt * inflow;
  res.boundary_in = trial_inflow_;
  if (res.converged) {
    // Bridge state (θ^{n+1}, V_br^{n+1}) of the new water, committed by accept().
    dt_ = dt;
    WP_PETSC(form_function(trial_, F_));
  }
  return res;
}

FlowProblem::BridgeStatistics FlowProblem::bridge_statistics() const {
  long long v[3] = {stats_.bridge_steps, stats_.outside_calibration, stats_.area_fallbacks};
  MPI_Allreduce(MPI_IN_PLACE, v, 3, MPI_LONG_LONG, MPI_SUM, comm_);
  return {v[0], v[1], v[2]};
}

void FlowProblem::accept() {
  WP_PETSC(VecWAXPY(last_change_, -1.0, V_, trial_));
  last_dt_ = dt_;
  // Statistics of the accepted state's bridges, each counted once (lower grain id side).
  for (std::size_t i = 0; i < graph_->n_owned; ++i)
    for (int f = graph_->face_begin[i]; f < graph_->face_begin[i + 1]; ++f) {
      const int j = graph_->face_cell[f];
      if (!bridges_.active(f) || graph_->gid[i] > graph_->gid[j]) continue;
      const double R2 = std::max(graph_->radius[i], graph_->radius[j]);
      ++stats_.bridge_steps;
      if (water::outside_calibration(eval_.V[f] / (R2 * R2 * R2), eval_.theta[f])) ++stats_.outside_calibration;
      if (eval_.area_fallback[f]) ++stats_.area_fallbacks;
    }
  WP_PETSC(VecCopy(trial_, V_));
  ghost_update(V_);
  inflow_cumulative_ += trial_inflow_;
  bridges_.commit(eval_);
  local_values(V_, Vloc_);
  bridges_.update_topology(Vloc_, eval_);
  refresh_topology();
}

void FlowProblem::reject() { committed_eval_valid_ = false; }

const BridgeEval& FlowProblem::committed_bridges() {
  if (!committed_eval_valid_) {
    local_values(V_, Vloc_);
    compute_suction(Vloc_, committed_eval_);
    committed_eval_valid_ = true;
  }
  return committed_eval_;
}

double FlowProblem::explicit_stability_limit() {
  dt_ = 1.0;
  WP_PETSC(form_jacobian(V_, J_, J_));  // J = I − (G D + H)
  Mat M = nullptr;
  WP_PETSC(MatDuplicate(J_, MAT_COPY_VALUES, &M));
  WP_PETSC(MatShift(M, -1.0));
  PetscReal norm = 0.0;
  WP_PETSC(MatNorm(M, NORM_INFINITY, &norm));
  WP_PETSC(MatDestroy(&M));
  return norm > 0.0 ? 2.0 / norm : std::numeric_limits<double>::infinity();
}

void FlowProblem::cell_fields(std::vector<double>& S, std::vector<double>& psi, std::vector<double>& du) {
  committed_bridges();
  S.resize(graph_->n_owned);
  psi.resize(graph_->n_owned);
  du.resize(graph_->n_owned);
  for (std::size_t i = 0; i < graph_->n_owned; ++i) {
    S[i] = Vloc_[i] / graph_->void_volume[i];
    psi[i] = psi_loc_[i];
    du[i] = du_[i];
  }
}

SampleState FlowProblem::sample_state() {
  const BridgeEval& be = committed_bridges();
  compute_fluxes(be, flux_);
  SampleState s;
  double sums[4] = {0, 0, 0, 0};  // water, Σ s F ℓ, Σ Δu V_cell, Σ (Q + B)
  long long bridges = 0;
  double max_S = 0.0, min_S = 1.0;
  for (std::size_t i = 0; i < graph_->n_owned; ++i) {
    sums[0] += Vloc_[i];
    sums[2] += du_[i] * graph_->volume[i];
    sums[3] += flux_[i];
    const double Si = Vloc_[i] / graph_->void_volume[i];
    max_S = std::max(max_S, Si);
    min_S = std::min(min_S, Si);
    for (int f = graph_->face_begin[i]; f < graph_->face_begin[i + 1]; ++f) {
      if (!bridges_.active(f)) continue;
      sums[1] += bridges_.share(f) * be.F[f] * graph_->face_distance[f];
      if (graph_->gid[i] < graph_->gid[graph_->face_cell[f]]) ++bridges;
    }
  }
  MPI_Allreduce(MPI_IN_PLACE, sums, 4, MPI_DOUBLE, MPI_SUM, comm_);
  MPI_Allreduce(MPI_IN_PLACE, &bridges, 1, MPI_LONG_LONG, MPI_SUM, comm_);
  MPI_Allreduce(MPI_IN_PLACE, &max_S, 1, MPI_DOUBLE, MPI_MAX, comm_);
  MPI_Allreduce(MPI_IN_PLACE, &min_S, 1, MPI_DOUBLE, MPI_MIN, comm_);
  s.water = sums[0];
  s.void_volume = void_total_;
  s.cell_volume = cell_total_;
  s.sum_F_ell = sums[1];
  s.sum_du_V = sums[2];
  s.boundary_rate = sums[3];
  s.saturation = s.water / s.void_volume;
  s.psi = water::sample_suction(s.sum_F_ell, s.sum_du_V, s.cell_volume, s.saturation);
  s.max_S = max_S;
  s.min_S = min_S;
  s.bridges = bridges;
  return s;
}

}  // namespace wetpack::transport
