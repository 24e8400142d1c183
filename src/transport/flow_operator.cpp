// The transport operator: bridges, suction, flux terms, residual entries and the factors of the
// product-form Jacobian (see flow_operator.hpp; MODEL.md §4–§5).
#include "wetpack/transport/flow_operator.hpp"

#include <cmath>
#include <limits>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/parallel/reproducible_sum.hpp"
#include "wetpack/water/bridge_rules.hpp"
#include "wetpack/water/entrapped_air.hpp"
#include "wetpack/water/suction.hpp"

namespace wetpack::transport {

MatHandle face_graph_matrix(MPI_Comm comm, const geometry::CellGraph& g,
                            const std::vector<std::uint8_t>& keep) {
  const PetscInt n = static_cast<PetscInt>(g.n_owned);
  const PetscInt lo = g.row_begin, hi = g.row_begin + n;
  const auto kept = [&](int f) { return keep.empty() || keep[static_cast<std::size_t>(f)]; };
  std::vector<PetscInt> d_nnz(g.n_owned, 1), o_nnz(g.n_owned, 0);
  for (std::size_t i = 0; i < g.n_owned; ++i)
    for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f) {
      if (!kept(f))
        continue;
      const PetscInt c = g.row[g.face_cell[f]];
      (c >= lo && c < hi ? d_nnz[i] : o_nnz[i]) += 1;
    }
  MatHandle A;
  WP_PETSC(MatCreateAIJ(comm, n, n, PETSC_DETERMINE, PETSC_DETERMINE, 0, d_nnz.data(), 0,
                        o_nnz.data(), A.out()));
  WP_PETSC(MatSetOption(A, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_TRUE));
  std::vector<PetscInt> cols;
  std::vector<PetscScalar> zeros;
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    const PetscInt r = g.row[i];
    cols.assign(1, r);
    for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f)
      if (kept(f))
        cols.push_back(g.row[g.face_cell[f]]);
    zeros.assign(cols.size(), 0.0);
    WP_PETSC(MatSetValues(A, 1, &r, static_cast<PetscInt>(cols.size()), cols.data(), zeros.data(),
                          INSERT_VALUES));
  }
  WP_PETSC(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY));
  WP_PETSC(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY));
  return A;
}

void ghost_update(Vec v) {
  WP_PETSC(VecGhostUpdateBegin(v, INSERT_VALUES, SCATTER_FORWARD));
  WP_PETSC(VecGhostUpdateEnd(v, INSERT_VALUES, SCATTER_FORWARD));
}

void local_values(Vec v, std::size_t n_local, std::vector<double>& out) {
  Vec local = nullptr;
  WP_PETSC(VecGhostGetLocalForm(v, &local));
  const PetscScalar* a = nullptr;
  WP_PETSC(VecGetArrayRead(local, &a));
  out.assign(a, a + n_local);
  WP_PETSC(VecRestoreArrayRead(local, &a));
  WP_PETSC(VecGhostRestoreLocalForm(v, &local));
}

void FlowEval::resize(const geometry::CellGraph& g, Derivatives d) {
  const bool with = d == Derivatives::With;
  bridges.resize(g.n_faces(), with);
  psi.assign(g.n_local(), 0.0);
  if (with) {
    dpsi_self.assign(g.n_owned, 0.0);
    dpsi_face.assign(g.n_faces(), 0.0);
  } else {
    std::vector<double>().swap(dpsi_self);
    std::vector<double>().swap(dpsi_face);
  }
  du.assign(g.n_owned, 0.0);
  flux.assign(g.n_owned, 0.0);
  derivatives = false;
}

void FlowEval::assign_values(const FlowEval& e) {
  bridges.assign_values(e.bridges);
  psi = e.psi;
  std::vector<double>().swap(dpsi_self);
  std::vector<double>().swap(dpsi_face);
  du = e.du;
  faces.assign_values(e.faces);
  flux = e.flux;
  water = e.water;
  derivatives = false;
}

JacobianFactors::JacobianFactors(MPI_Comm comm, const geometry::CellGraph& graph,
                                 const std::vector<std::uint8_t>& keep)
    : G(face_graph_matrix(comm, graph, keep)), D(face_graph_matrix(comm, graph, keep)),
      H(face_graph_matrix(comm, graph, keep)) {}

FlowOperator::FlowOperator(MPI_Comm comm, const geometry::CellGraph& graph,
                           const water::WaterParams& water, const TransportParams& params)
    : comm_(comm), graph_(graph), water_(water), params_(params), faces_(graph),
      internal_(graph, faces_, params.K0, params.rho_g, params.limits) {
  stage_bridges_ = log_stage("Bridges");
  // Reproducible sums: the homogeneous source reads the void total, so its bits must not
  // depend on the rank count.
  std::vector<double> terms(2 * graph.n_owned);
  for (std::size_t i = 0; i < graph.n_owned; ++i) {
    terms[2 * i] = graph.void_volume[i];
    terms[2 * i + 1] = graph.volume[i];
  }
  const std::vector<double> totals = parallel::reproducible_sums(comm, terms, 2);
  void_total_ = totals[0];
  cell_total_ = totals[1];
  const PetscInt n = static_cast<PetscInt>(graph.n_owned);
  std::vector<PetscInt> ghosts(graph.row.begin() + static_cast<long>(graph.n_owned),
                               graph.row.end());
  WP_PETSC(VecCreateGhost(comm, n, PETSC_DECIDE, static_cast<PetscInt>(ghosts.size()),
                          ghosts.data(), psi_.out()));
  if (params.limits.on) {
    // The limiters read S_j = V_j / V_void,j of ghost cells too; the graph holds the void
    // volumes of owned cells only (before 24 Dec a ghost's was read out of range: the
    // capdem limiters were wrong on more than one rank). One exchange, through ψ's vector.
    PetscScalar* p = nullptr;
    WP_PETSC(VecGetArray(psi_, &p));
    std::copy(graph.void_volume.begin(), graph.void_volume.begin() + static_cast<long>(n), p);
    WP_PETSC(VecRestoreArray(psi_, &p));
    ghost_update(psi_);
    std::vector<double> v;
    local_values(psi_, graph.n_local(), v);
    internal_.set_void_volumes(std::move(v));
  }
  set_capillary_weights();
  configure_terms();
}

void FlowOperator::set_capillary_weights() {
  const geometry::CellGraph& graph = graph_;
  capillary_weight_.assign(graph.n_faces(), 0.0);
  for (std::size_t i = 0; i < graph.n_owned; ++i)
    for (int f = graph.face_begin[i]; f < graph.face_begin[i + 1]; ++f)
      capillary_weight_[f] = water::capillary_weight(
          graph.volume[i], water::bridge_share(graph.radius[i], graph.radius[graph.face_cell[f]]),
          graph.face_distance[f]);
}

void FlowOperator::refresh_geometry() {
  set_capillary_weights();
  internal_.refresh_geometry(graph_);
}

void FlowOperator::set_loading(const Loading& loading) {
  loading_ = loading;
  ++loading_generation_;
  configure_terms();
}

void FlowOperator::configure_terms() {
  // Wetting: inflow through the top set; drainage: outflow through the bottom set (MODEL.md §5).
  const Loading& L = loading_;
  const bool wetting = L.phase == Phase::Wetting;
  const BoundaryFaceSet& side = faces_.set(wetting ? "top" : "bottom");
  fixed_flux_ = FixedFluxBoundary(side, params_.K0, L.delta_p,
                                  wetting ? Sense::Inflow : Sense::Outflow, params_.limits);
  reservoir_ = ReservoirBoundary(side, params_.K0, L.psi_reservoir);
  source_ = HomogeneousSource(sign(L.phase) * L.rate, void_total_);
}

void FlowOperator::evaluate_suction(const StepBase& base, std::span<const double> V, FlowEval& out,
                                    TestFault::Kind fault, Derivatives d) {
  const bool with = d == Derivatives::With;
  if (out.psi.size() != graph_.n_local() || (with && out.dpsi_face.size() != graph_.n_faces()))
    out.resize(graph_, d);
  {
    StageGuard stage(stage_bridges_);
    if (with)
      base.bridges.evaluate(V, base.W, base.V_old, out.bridges);
    else
      base.bridges.evaluate_values(V, base.W, base.V_old, out.bridges);
    if (fault == TestFault::Kind::Bridge)
      for (std::size_t i = 0; i < graph_.n_owned; ++i)
        if (graph_.gid[i] == 0)
          for (int f = graph_.face_begin[i]; f < graph_.face_begin[i + 1]; ++f)
            if (base.bridges.active(f))
              out.bridges.F[f] = std::numeric_limits<double>::quiet_NaN();
  }
  const BridgeEval& be = out.bridges;
  PetscScalar* psi = nullptr;
  WP_PETSC(VecGetArray(psi_, &psi));
  if (with) {
    for (std::size_t i = 0; i < graph_.n_owned; ++i) {
      terms_.clear();
      for (int f = graph_.face_begin[i]; f < graph_.face_begin[i + 1]; ++f)
        if (base.bridges.active(f))
          terms_.push_back({be.F[f], graph_.face_distance[f], base.bridges.share(f), be.dF_i[f],
                            be.dF_j[f], static_cast<std::size_t>(f)});
      dpsi_other_.assign(terms_.size(), 0.0);
      const water::CellWater cw{graph_.volume[i], graph_.void_volume[i],
                                pressure_water(V[i], graph_.void_volume[i])};
      const water::AirPressure air =
          water::entrapped_air_pressure(cw.V_w / cw.V_void, water_.s_rc, water_.u_a);
      const water::CellSuction cs = water::cell_suction(cw, air, terms_, dpsi_other_);
      psi[i] = cs.psi;
      out.dpsi_self[i] = cs.dpsi_dVw_self;
      out.du[i] = air.du;
      for (int f = graph_.face_begin[i]; f < graph_.face_begin[i + 1]; ++f)
        out.dpsi_face[f] = 0.0;
      for (std::size_t b = 0; b < terms_.size(); ++b)
        out.dpsi_face[terms_[b].other] = dpsi_other_[b];
    }
    out.derivatives = true;
  } else {
    // cell_suction's value: T = Σ weight F over the cell's bridges in face order.
    if (!out.dpsi_face.empty() || !out.dpsi_self.empty()) {
      std::vector<double>().swap(out.dpsi_self);
      std::vector<double>().swap(out.dpsi_face);
    }
    out.derivatives = false;
    const std::span<const int> active = base.bridges.active_faces();
    for (std::size_t i = 0; i < graph_.n_owned; ++i) {
      double T = 0.0;
      const int k0 = base.bridges.active_begin(i), k1 = base.bridges.active_begin(i + 1);
      for (int k = k0; k < k1; ++k) {
        const int f = active[k];
        T += capillary_weight_[f] * be.F[f];
      }
      const bool bridged = k1 > k0;
      const double S = pressure_water(V[i], graph_.void_volume[i]) / graph_.void_volume[i];
      const double du = water::entrapped_air_pressure(S, water_.s_rc, water_.u_a).du;
      psi[i] = water::cell_suction_value(T, du, S, bridged);
      out.du[i] = du;
    }
  }
  WP_PETSC(VecRestoreArray(psi_, &psi));
  ghost_update(psi_);
  local_values(psi_, graph_.n_local(), out.psi);
  if (params_.limits.on)
    out.water.assign(V.begin(), V.end()); // the limiters read the cell water
}

void FlowOperator::evaluate_fluxes(const BridgeNetwork& bridges, FlowEval& out,
                                   Derivatives d) const {
  FaceFluxes& ff = out.faces;
  const TermState state{graph_, bridges, out.bridges, out.psi, out.water};
  const bool values_only = d == Derivatives::Without;
  // The interior term, then the loading's own term (the homogeneous source has no derivative
  // part), with or without the per-face derivatives.
  auto add = [&](const auto& term) {
    if (values_only)
      term.add_values(state, ff);
    else
      term.add(state, ff);
  };
  if (values_only)
    ff.reset_values(graph_.n_faces(), graph_.n_owned);
  else
    ff.reset(graph_.n_faces(), graph_.n_owned, params_.limits.on);
  add(internal_);
  switch (loading_.mode) {
  case Loading::Mode::FixedFlux:
    add(fixed_flux_);
    break;
  case Loading::Mode::Reservoir:
    add(reservoir_);
    break;
  case Loading::Mode::Homogeneous:
    source_.add(graph_, ff);
    break;
  case Loading::Mode::Closed:
    break;
  }
  // Σ over the faces of each cell in face order, then the source (the order of the sums is
  // the one of the former single loop, so results are bit for bit those of before). Values
  // only: every face (one no term acts on holds +0, which leaves the sum as the full
  // evaluation's over its used faces, without reading the `used` flags).
  for (std::size_t i = 0; i < graph_.n_owned; ++i) {
    double q = 0.0;
    for (int f = graph_.face_begin[i]; f < graph_.face_begin[i + 1]; ++f)
      if (values_only || ff.used[f])
        q += ff.Q[f];
    out.flux[i] = q + ff.source[i];
  }
}

bool FlowOperator::factor_row(const BridgeNetwork& bridges, const FlowEval& e, std::size_t i,
                              FactorRow& out, TestFault::Kind fault) const {
  const FaceFluxes& ff = e.faces;
  const BridgeEval& be = e.bridges;
  const PetscInt r = graph_.row[i];
  const int nf = graph_.degree(i);
  out.cols.assign(1 + nf, r);
  out.g.assign(1 + nf, 0.0);
  out.d.assign(1 + nf, 0.0);
  out.h.assign(1 + nf, 0.0);
  auto& g = out.g;
  auto& d = out.d;
  auto& h = out.h;
  d[0] = e.dpsi_self[i];
  for (int k = 0; k < nf; ++k) {
    const int f = graph_.face_begin[i] + k, j = graph_.face_cell[f];
    out.cols[1 + k] = graph_.row[j];
    if (!bridges.active(f))
      continue;
    d[1 + k] = e.dpsi_face[f];
    if (!ff.used[f])
      continue;
    // G = ∂Q/∂ψ, H = ∂Q/∂A · ∂A/∂V (the area of face f depends on the water of i and j).
    g[0] += ff.dQ_dpsi_i[f];
    g[1 + k] += ff.dQ_dpsi_j[f];
    h[0] += ff.dQ_dA[f] * be.dA_i[f];
    h[1 + k] += ff.dQ_dA[f] * be.dA_j[f];
    if (params_.limits.on) { // the limiters' direct dependence on the cell waters
      h[0] += ff.dQ_dV_i[f];
      h[1 + k] += ff.dQ_dV_j[f];
    }
  }
  if (fault == TestFault::Kind::Jacobian && graph_.gid[i] == 0)
    d[0] = std::numeric_limits<double>::quiet_NaN();
  bool finite = true;
  for (int k = 0; k <= nf; ++k)
    finite = finite && std::isfinite(g[k]) && std::isfinite(d[k]) && std::isfinite(h[k]);
  return finite;
}

void FlowOperator::assemble_factors(const BridgeNetwork& bridges, const FlowEval& e,
                                    JacobianFactors& out, NonfiniteRecord& record,
                                    TestFault::Kind fault) const {
  for (Mat M : {out.G.get(), out.D.get(), out.H.get()})
    WP_PETSC(MatZeroEntries(M));
  FactorRow& row = row_;
  for (std::size_t i = 0; i < graph_.n_owned; ++i) {
    if (!factor_row(bridges, e, i, row, fault))
      record.note("Jacobian", i, graph_, bridges, e.bridges);
    const PetscInt r = graph_.row[i];
    const PetscInt nc = static_cast<PetscInt>(row.cols.size());
    WP_PETSC(MatSetValues(out.G, 1, &r, nc, row.cols.data(), row.g.data(), ADD_VALUES));
    WP_PETSC(MatSetValues(out.D, 1, &r, nc, row.cols.data(), row.d.data(), ADD_VALUES));
    WP_PETSC(MatSetValues(out.H, 1, &r, nc, row.cols.data(), row.h.data(), ADD_VALUES));
  }
  for (Mat M : {out.G.get(), out.D.get(), out.H.get()}) {
    WP_PETSC(MatAssemblyBegin(M, MAT_FINAL_ASSEMBLY));
    WP_PETSC(MatAssemblyEnd(M, MAT_FINAL_ASSEMBLY));
  }
}

void FlowOperator::form_jacobian(const JacobianFactors& f, double dt, Mat J) {
  WP_PETSC(MatMatMult(f.G, f.D, MAT_REUSE_MATRIX, PETSC_DEFAULT, &J));
  WP_PETSC(MatScale(J, -dt));
  WP_PETSC(MatAXPY(J, -dt, f.H, SUBSET_NONZERO_PATTERN));
  WP_PETSC(MatShift(J, StorageTerm::diagonal));
}

} // namespace wetpack::transport
