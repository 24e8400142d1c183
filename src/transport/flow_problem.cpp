// FlowProblem: residual terms, product-form Jacobian, SNES set-up and one step at a time.
// See flow_problem.hpp for the equations (MODEL.md §4–§5).
#include "wetpack/transport/flow_problem.hpp"

#include <petscsnes.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/water/capillary_force.hpp"
#include "wetpack/water/entrapped_air.hpp"
#include "wetpack/water/suction.hpp"

namespace wetpack::transport {
namespace {

PetscErrorCode function_cb(SNES, Vec X, Vec F, void* ctx) {
  return static_cast<FlowProblem*>(ctx)->form_function(X, F);
}
PetscErrorCode jacobian_cb(SNES, Vec X, Mat A, Mat P, void* ctx) {
  return static_cast<FlowProblem*>(ctx)->form_jacobian(X, A, P);
}

/// A matrix on the face graph (row i: i and its face neighbours), preallocated exactly and
/// filled with structural zeros so products and colourings see the whole pattern.
Mat face_graph_matrix(MPI_Comm comm, const geometry::CellGraph& g) {
  const PetscInt n = static_cast<PetscInt>(g.n_owned);
  const PetscInt lo = g.row_begin, hi = g.row_begin + n;
  std::vector<PetscInt> d_nnz(g.n_owned, 1), o_nnz(g.n_owned, 0);
  for (std::size_t i = 0; i < g.n_owned; ++i)
    for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f) {
      const PetscInt c = g.row[g.face_cell[f]];
      (c >= lo && c < hi ? d_nnz[i] : o_nnz[i]) += 1;
    }
  Mat A = nullptr;
  WP_PETSC(MatCreateAIJ(comm, n, n, PETSC_DETERMINE, PETSC_DETERMINE, 0, d_nnz.data(), 0,
                        o_nnz.data(), &A));
  WP_PETSC(MatSetOption(A, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_TRUE));
  std::vector<PetscInt> cols;
  std::vector<PetscScalar> zeros;
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    const PetscInt r = g.row[i];
    cols.assign(1, r);
    for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f) cols.push_back(g.row[g.face_cell[f]]);
    zeros.assign(cols.size(), 0.0);
    WP_PETSC(MatSetValues(A, 1, &r, static_cast<PetscInt>(cols.size()), cols.data(), zeros.data(),
                          INSERT_VALUES));
  }
  WP_PETSC(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY));
  WP_PETSC(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY));
  return A;
}

}  // namespace

FlowProblem::FlowProblem(MPI_Comm comm, const geometry::CellGraph& graph,
                         const water::WaterParams& water, const TransportParams& params)
    : comm_(comm), water_(water), params_(params) {
  stage_bridges_ = log_stage("Bridges");
  stage_residual_ = log_stage("Residual");
  stage_jacobian_ = log_stage("Jacobian");
  stage_solve_ = log_stage("Solve");
  bind(graph);
}

FlowProblem::FlowProblem(MPI_Comm comm, std::shared_ptr<const geometry::CellGraph> graph,
                         const water::WaterParams& water, const TransportParams& params)
    : FlowProblem(comm, *graph, water, params) {
  graph_owner_ = std::move(graph);
}

void FlowProblem::bind(const geometry::CellGraph& graph) {
  // Everything that depends on the graph; the state and the loading are the caller's.
  const MPI_Comm comm = comm_;
  const TransportParams& params = params_;
  graph_ = &graph;
  bridges_ = BridgeNetwork(graph, water_);
  faces_ = BoundaryFaces(graph);
  internal_ = InternalFluxTerm(graph, faces_, params.K0, params.rho_g);
  committed_eval_valid_ = false;
  const PetscInt n = static_cast<PetscInt>(graph.n_owned);
  std::vector<PetscInt> ghosts(graph.row.begin() + static_cast<long>(graph.n_owned), graph.row.end());
  WP_PETSC(VecCreateGhost(comm, n, PETSC_DECIDE, static_cast<PetscInt>(ghosts.size()), ghosts.data(), &V_));
  for (Vec* v : {&V_old_, &X_, &psi_, &W_, &trial_, &F_, &lower_, &upper_, &last_change_})
    WP_PETSC(VecDuplicate(V_, v));
  G_ = face_graph_matrix(comm, graph);
  D_ = face_graph_matrix(comm, graph);
  H_ = face_graph_matrix(comm, graph);
  WP_PETSC(MatMatMult(G_, D_, MAT_INITIAL_MATRIX, PETSC_DEFAULT, &J_));
  double totals[2] = {0.0, 0.0};
  for (std::size_t i = 0; i < graph.n_owned; ++i) {
    totals[0] += graph.void_volume[i];
    totals[1] += graph.volume[i];
  }
  MPI_Allreduce(MPI_IN_PLACE, totals, 2, MPI_DOUBLE, MPI_SUM, comm);
  void_total_ = totals[0];
  cell_total_ = totals[1];
  configure_terms();

  // Bounds strictly inside (0, 1) for the VI strategy.
  {
    PetscScalar *lo = nullptr, *up = nullptr;
    WP_PETSC(VecGetArray(lower_, &lo));
    WP_PETSC(VecGetArray(upper_, &up));
    for (std::size_t i = 0; i < graph.n_owned; ++i) {
      lo[i] = params.bound_margin * graph.void_volume[i];
      up[i] = (1.0 - params.bound_margin) * graph.void_volume[i];
    }
    WP_PETSC(VecRestoreArray(lower_, &lo));
    WP_PETSC(VecRestoreArray(upper_, &up));
  }

  WP_PETSC(SNESCreate(comm, &snes_));
  WP_PETSC(SNESSetOptionsPrefix(snes_, "flow_"));
  WP_PETSC(SNESSetFunction(snes_, F_, function_cb, this));
  WP_PETSC(SNESSetJacobian(snes_, J_, J_, jacobian_cb, this));
  if (params.bounds == BoundStrategy::VI) WP_PETSC(SNESSetType(snes_, SNESVINEWTONRSLS));
  {
    // The critical-point line search needs about half the Newton iterations of backtracking
    // on this residual (angle clamps and the air barrier make it stiff); options override it.
    SNESLineSearch ls = nullptr;
    WP_PETSC(SNESGetLineSearch(snes_, &ls));
    WP_PETSC(SNESLineSearchSetType(ls, SNESLINESEARCHCP));
  }
  WP_PETSC(SNESSetFromOptions(snes_));
  PetscBool is_vi = PETSC_FALSE;
  WP_PETSC(PetscObjectTypeCompareAny((PetscObject)snes_, &is_vi, SNESVINEWTONRSLS, SNESVINEWTONSSLS, ""));
  is_vi_ = is_vi == PETSC_TRUE;
  if (is_vi) {
    WP_PETSC(SNESVISetVariableBounds(snes_, lower_, upper_));
  } else {
    SNESLineSearch ls = nullptr;
    WP_PETSC(SNESGetLineSearch(snes_, &ls));
    WP_PETSC(SNESLineSearchSetPreCheck(ls, precheck, this));
  }
  eval_.resize(graph.n_faces());
  const std::size_t nl = graph.n_local();
  Vloc_.resize(nl);
  Vold_loc_.resize(nl);
  Wloc_.resize(nl);
  psi_loc_.resize(nl);
  dpsi_self_.resize(graph.n_owned);
  du_.resize(graph.n_owned);
  flux_.resize(graph.n_owned);
  dpsi_face_.resize(graph.n_faces());
}

FlowProblem::~FlowProblem() { release(); }

void FlowProblem::release() {
  SNESDestroy(&snes_);
  for (Mat* m : {&G_, &D_, &H_, &J_}) MatDestroy(m);
  for (Vec* v : {&V_, &V_old_, &X_, &psi_, &W_, &trial_, &F_, &lower_, &upper_, &last_change_}) VecDestroy(v);
}

void FlowProblem::ghost_update(Vec v) {
  WP_PETSC(VecGhostUpdateBegin(v, INSERT_VALUES, SCATTER_FORWARD));
  WP_PETSC(VecGhostUpdateEnd(v, INSERT_VALUES, SCATTER_FORWARD));
}

void FlowProblem::local_values(Vec v, std::vector<double>& out) {
  Vec local = nullptr;
  WP_PETSC(VecGhostGetLocalForm(v, &local));
  const PetscScalar* a = nullptr;
  WP_PETSC(VecGetArrayRead(local, &a));
  out.assign(a, a + graph_->n_local());
  WP_PETSC(VecRestoreArrayRead(local, &a));
  WP_PETSC(VecGhostRestoreLocalForm(v, &local));
}

bool FlowProblem::in_domain(const std::vector<double>& V) const {
  bool ok = true;
  for (std::size_t i = 0; i < graph_->n_owned && ok; ++i)
    ok = std::isfinite(V[i]) && V[i] > 0.0 && V[i] < graph_->void_volume[i];
  return ok;
}

void FlowProblem::set_water(std::span<const double> V_owned, bool form) {
  PetscScalar* a = nullptr;
  WP_PETSC(VecGetArray(V_, &a));
  std::copy(V_owned.begin(), V_owned.begin() + static_cast<long>(graph_->n_owned), a);
  WP_PETSC(VecRestoreArray(V_, &a));
  ghost_update(V_);
  local_values(V_, Vloc_);
  if (form) bridges_.form_initial(Vloc_);
  last_dt_ = 0.0;
  refresh_topology();
}

void FlowProblem::set_uniform_saturation(double S) {
  std::vector<double> V(graph_->n_owned);
  for (std::size_t i = 0; i < graph_->n_owned; ++i) V[i] = S * graph_->void_volume[i];
  set_water(V, true);
}

void FlowProblem::refresh_topology() {
  // W from the current topology, exchanged, then V_br^n rebuilt with it (MODEL.md §2).
  local_values(V_, Vloc_);
  {
    PetscScalar* w = nullptr;
    WP_PETSC(VecGetArray(W_, &w));
    bridges_.weight_sums(std::span<double>(w, graph_->n_owned));
    WP_PETSC(VecRestoreArray(W_, &w));
  }
  ghost_update(W_);
  local_values(W_, Wloc_);
  bridges_.rebase(Vloc_, Wloc_);
  WP_PETSC(VecCopy(V_, V_old_));
  ghost_update(V_old_);
  local_values(V_old_, Vold_loc_);
  committed_eval_valid_ = false;
}

void FlowProblem::compute_suction(const std::vector<double>& V, BridgeEval& be) {
  WP_PETSC(PetscLogStagePush(stage_bridges_));
  bridges_.evaluate(V, Wloc_, Vold_loc_, be);
  if (fault_ == TestFault::Kind::Bridge && &be == &eval_) poison_bridges(be);
  WP_PETSC(PetscLogStagePop());
  auto& terms = terms_;
  auto& dother = dpsi_other_;
  PetscScalar* psi = nullptr;
  WP_PETSC(VecGetArray(psi_, &psi));
  for (std::size_t i = 0; i < graph_->n_owned; ++i) {
    terms.clear();
    for (int f = graph_->face_begin[i]; f < graph_->face_begin[i + 1]; ++f)
      if (bridges_.active(f))
        terms.push_back({be.F[f], graph_->face_distance[f], bridges_.share(f), be.dF_i[f],
                         be.dF_j[f], static_cast<std::size_t>(f)});
    dother.assign(terms.size(), 0.0);
    const water::CellWater cw{graph_->volume[i], graph_->void_volume[i], V[i]};
    const water::AirPressure air = water::entrapped_air_pressure(V[i] / cw.V_void, water_.s_rc, water_.u_a);
    const water::CellSuction cs = water::cell_suction(cw, air, terms, dother);
    psi[i] = cs.psi;
    dpsi_self_[i] = cs.dpsi_dVw_self;
    du_[i] = air.du;
    for (int f = graph_->face_begin[i]; f < graph_->face_begin[i + 1]; ++f) dpsi_face_[f] = 0.0;
    for (std::size_t b = 0; b < terms.size(); ++b) dpsi_face_[terms[b].other] = dother[b];
  }
  WP_PETSC(VecRestoreArray(psi_, &psi));
  ghost_update(psi_);
  local_values(psi_, psi_loc_);
}

void FlowProblem::set_loading(const Loading& loading) {
  if (loading.direction != loading_.direction || loading.mode != loading_.mode) last_dt_ = 0.0;
  loading_ = loading;
  configure_terms();
}

void FlowProblem::configure_terms() {
  // Wetting: inflow through the top set; drainage: outflow through the bottom set (MODEL.md §5).
  const Loading& L = loading_;
  const bool wetting = L.direction > 0;
  const BoundaryFaceSet& side = faces_.set(wetting ? "top" : "bottom");
  fixed_flux_ = FixedFluxBoundary(side, params_.K0, L.delta_p, wetting ? +1 : -1);
  reservoir_ = ReservoirBoundary(side, params_.K0, L.psi_reservoir);
  source_ = HomogeneousSource(L.direction * L.rate, void_total_);
}

void FlowProblem::evaluate_terms(const BridgeEval& be) {
  face_fluxes_.reset(graph_->n_faces(), graph_->n_owned);
  const TermState state{*graph_, bridges_, be, psi_loc_};
  internal_.add(state, face_fluxes_);
  switch (loading_.mode) {
    case Loading::Mode::FixedFlux: fixed_flux_.add(state, face_fluxes_); break;
    case Loading::Mode::Reservoir: reservoir_.add(state, face_fluxes_); break;
    case Loading::Mode::Homogeneous: source_.add(*graph_, face_fluxes_); break;
    case Loading::Mode::Closed: break;
  }
}

void FlowProblem::compute_fluxes(const BridgeEval& be, std::vector<double>& flux) {
  // Σ over the faces of each cell in face order, then the source (the order of the sums is
  // the one of the former single loop, so results are bit for bit those of before).
  evaluate_terms(be);
  const std::vector<double>& Q = face_fluxes_.Q;
  for (std::size_t i = 0; i < graph_->n_owned; ++i) {
    double q = 0.0;
    for (int f = graph_->face_begin[i]; f < graph_->face_begin[i + 1]; ++f)
      if (face_fluxes_.used[f]) q += Q[f];
    flux[i] = q + face_fluxes_.source[i];
  }
}

PetscErrorCode FlowProblem::form_function(Vec X, Vec F) {
  PetscFunctionBeginUser;
  try {
    WP_PETSC(PetscLogStagePush(stage_residual_));
    WP_PETSC(VecCopy(X, X_));
    ghost_update(X_);
    local_values(X_, Vloc_);
    const bool ok = in_domain(Vloc_);
    if (!ok) WP_PETSC(SNESSetFunctionDomainError(snes_));
    compute_suction(Vloc_, eval_);
    compute_fluxes(eval_, flux_);
    PetscScalar* r = nullptr;
    const PetscScalar* vo = nullptr;
    WP_PETSC(VecGetArray(F, &r));
    WP_PETSC(VecGetArrayRead(V_old_, &vo));
    bool finite = true;
    {
      // The storage term's entries, and the sum of the terms (the event ends inside the stage).
      static const PetscLogEvent storage_event = term_event("WpStorage");
      EventScope scope(storage_event);
      for (std::size_t i = 0; i < graph_->n_owned; ++i) {
        r[i] = ok ? StorageTerm::residual(Vloc_[i], vo[i]) - dt_ * flux_[i] : std::numeric_limits<double>::quiet_NaN();
        if (ok && fault_ == TestFault::Kind::Residual && graph_->gid[i] == 0)
          r[i] = std::numeric_limits<double>::quiet_NaN();
        if (ok && !std::isfinite(r[i])) {
          finite = false;
          note_nonfinite("residual", i, eval_);
        }
      }
    }
    WP_PETSC(VecRestoreArrayRead(V_old_, &vo));
    WP_PETSC(VecRestoreArray(F, &r));
    if (!finite) WP_PETSC(SNESSetFunctionDomainError(snes_));
    WP_PETSC(PetscLogStagePop());
  } catch (const PetscFailure& e) {
    SETERRQ(comm_, e.code, "%s", e.what());
  }
  PetscFunctionReturn(0);
}

void FlowProblem::assemble_factors(const BridgeEval& be) {
  const FaceFluxes& ff = face_fluxes_;
  for (Mat M : {G_, D_, H_}) WP_PETSC(MatZeroEntries(M));
  std::vector<PetscInt> cols;
  std::vector<PetscScalar> g, d, h;
  for (std::size_t i = 0; i < graph_->n_owned; ++i) {
    const PetscInt r = graph_->row[i];
    const int nf = graph_->degree(i);
    cols.assign(1 + nf, r);
    g.assign(1 + nf, 0.0);
    d.assign(1 + nf, 0.0);
    h.assign(1 + nf, 0.0);
    d[0] = dpsi_self_[i];
    for (int k = 0; k < nf; ++k) {
      const int f = graph_->face_begin[i] + k, j = graph_->face_cell[f];
      cols[1 + k] = graph_->row[j];
      if (!bridges_.active(f)) continue;
      d[1 + k] = dpsi_face_[f];
      if (!ff.used[f]) continue;
      // G = ∂Q/∂ψ, H = ∂Q/∂A · ∂A/∂V (the area of face f depends on the water of i and j).
      g[0] += ff.dQ_dpsi_i[f];
      g[1 + k] += ff.dQ_dpsi_j[f];
      h[0] += ff.dQ_dA[f] * be.dA_i[f];
      h[1 + k] += ff.dQ_dA[f] * be.dA_j[f];
    }
    if (fault_ == TestFault::Kind::Jacobian && graph_->gid[i] == 0) d[0] = std::numeric_limits<double>::quiet_NaN();
    bool finite = true;
    for (int k = 0; k <= nf; ++k) finite = finite && std::isfinite(g[k]) && std::isfinite(d[k]) && std::isfinite(h[k]);
    if (!finite) note_nonfinite("Jacobian", i, be);
    const PetscInt nc = static_cast<PetscInt>(cols.size());
    WP_PETSC(MatSetValues(G_, 1, &r, nc, cols.data(), g.data(), ADD_VALUES));
    WP_PETSC(MatSetValues(D_, 1, &r, nc, cols.data(), d.data(), ADD_VALUES));
    WP_PETSC(MatSetValues(H_, 1, &r, nc, cols.data(), h.data(), ADD_VALUES));
  }
  for (Mat M : {G_, D_, H_}) {
    WP_PETSC(MatAssemblyBegin(M, MAT_FINAL_ASSEMBLY));
    WP_PETSC(MatAssemblyEnd(M, MAT_FINAL_ASSEMBLY));
  }
}

PetscErrorCode FlowProblem::form_jacobian(Vec X, Mat A, Mat P) {
  PetscFunctionBeginUser;
  try {
    WP_PETSC(PetscLogStagePush(stage_jacobian_));
    WP_PETSC(VecCopy(X, X_));
    ghost_update(X_);
    local_values(X_, Vloc_);
    if (!in_domain(Vloc_)) WP_PETSC(SNESSetJacobianDomainError(snes_));
    compute_suction(Vloc_, eval_);
    evaluate_terms(eval_);
    // A non-finite entry is noted (note_nonfinite) and left in: the linear solve then fails
    // on every rank (DIVERGED_LINEAR_SOLVE) and the step is cut.
    assemble_factors(eval_);
    if (P != J_) throw RunError("FlowProblem: the preconditioning matrix must be the product matrix");
    WP_PETSC(MatMatMult(G_, D_, MAT_REUSE_MATRIX, PETSC_DEFAULT, &J_));
    WP_PETSC(MatScale(J_, -dt_));
    WP_PETSC(MatAXPY(J_, -dt_, H_, SUBSET_NONZERO_PATTERN));
    WP_PETSC(MatShift(J_, StorageTerm::diagonal));
    if (A != P) {
      WP_PETSC(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY));
      WP_PETSC(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY));
    }
    WP_PETSC(PetscLogStagePop());
  } catch (const PetscFailure& e) {
    SETERRQ(comm_, e.code, "%s", e.what());
  }
  PetscFunctionReturn(0);
}

PetscErrorCode FlowProblem::precheck(SNESLineSearch, Vec X, Vec Y, PetscBool* changed, void* ctx) {
  // PETSc's line search tries X − λY. Truncate Y so no cell covers more than the fraction-
  // to-boundary of its distance to S = 0 or S = 1 (the update keeps its direction, so the
  // water balance of the Newton step is untouched).
  PetscFunctionBeginUser;
  auto* self = static_cast<FlowProblem*>(ctx);
  const PetscScalar *x = nullptr, *y = nullptr;
  PetscCall(VecGetArrayRead(X, &x));
  PetscCall(VecGetArrayRead(Y, &y));
  double scale = 1.0;
  const double tau = self->params_.fraction_to_boundary;
  for (std::size_t i = 0; i < self->graph_->n_owned; ++i) {
    const double step = -y[i], room = step < 0 ? x[i] : self->graph_->void_volume[i] - x[i];
    if (step != 0.0 && std::abs(step) > tau * room) scale = std::min(scale, tau * room / std::abs(step));
  }
  PetscCall(VecRestoreArrayRead(X, &x));
  PetscCall(VecRestoreArrayRead(Y, &y));
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &scale, 1, MPI_DOUBLE, MPI_MIN, self->comm_));
  *changed = PETSC_FALSE;
  if (scale < 1.0) {
    PetscCall(VecScale(Y, scale));
    *changed = PETSC_TRUE;
  }
  PetscFunctionReturn(0);
}

}  // namespace wetpack::transport
