// Read-only diagnostics of the committed transport state (see flow_diagnostics.hpp).
#include "wetpack/transport/flow_diagnostics.hpp"

#include <algorithm>
#include <utility>

#include "wetpack/parallel/reproducible_sum.hpp"
#include "wetpack/water/suction.hpp"

namespace wetpack::transport {

FlowDiagnostics::FlowDiagnostics(MPI_Comm comm, FlowOperator& op, const WaterState& state)
    : comm_(comm), op_(&op), state_(&state) {}

FlowEval& FlowDiagnostics::committed() {
  if (!cache_valid_ || cache_revision_ != state_->revision()) {
    op_->evaluate_suction(state_->base(), state_->water_local(), cache_, TestFault::Kind::None,
                          Derivatives::Without);
    cache_revision_ = state_->revision();
    cache_valid_ = true;
    fluxes_valid_ = false;
  }
  return cache_;
}

FlowEval& FlowDiagnostics::committed_with_fluxes() {
  FlowEval& e = committed();
  if (!fluxes_valid_ || fluxes_loading_ != op_->loading_generation()) {
    op_->evaluate_fluxes(state_->bridges(), e, Derivatives::Without); // the current loading
    fluxes_valid_ = true;
    fluxes_loading_ = op_->loading_generation();
  }
  return e;
}

void FlowDiagnostics::adopt(FlowEval& e, bool with_fluxes) {
  std::swap(cache_, e);
  cache_revision_ = state_->revision();
  cache_valid_ = true;
  fluxes_valid_ = with_fluxes;
  fluxes_loading_ = op_->loading_generation();
}

void FlowDiagnostics::cell_fields(std::vector<double>& S, std::vector<double>& psi,
                                  std::vector<double>& du) {
  cell_fields_of(committed(), state_->water_local(), S, psi, du);
}

void FlowDiagnostics::cell_fields_of(const FlowEval& e, std::span<const double> V,
                                     std::vector<double>& S, std::vector<double>& psi,
                                     std::vector<double>& du) const {
  const geometry::CellGraph& g = state_->graph();
  S.resize(g.n_owned);
  psi.resize(g.n_owned);
  du.resize(g.n_owned);
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    S[i] = V[i] / g.void_volume[i];
    psi[i] = e.psi[i];
    du[i] = e.du[i];
  }
}

SampleState FlowDiagnostics::sample_state() {
  return sample_of(committed_with_fluxes(), state_->water_local(), true);
}

SampleState FlowDiagnostics::sample_of(const FlowEval& e, std::span<const double> V,
                                       bool fluxes) const {
  const geometry::CellGraph& g = state_->graph();
  const BridgeNetwork& net = state_->bridges();
  SampleState s;
  // Sums of water, Σ s F ℓ, Σ Δu V_cell, Σ (Q + B), reproducible (rank-independent bits): one
  // row of four terms per owned cell, s F ℓ summed over the cell's active faces in face order.
  std::vector<double>& terms = sum_terms_;
  terms.assign(4 * g.n_owned, 0.0);
  long long bridges = 0;
  double max_S = 0.0, min_S = 1.0;
  const std::span<const int> active = net.active_faces();
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    double* t = terms.data() + 4 * i;
    t[0] = V[i];
    for (int k = net.active_begin(i); k < net.active_begin(i + 1); ++k) {
      const int f = active[static_cast<std::size_t>(k)];
      t[1] += net.share(f) * e.bridges.F[f] * g.face_distance[f];
    }
    t[2] = e.du[i] * g.volume[i];
    if (fluxes)
      t[3] = e.flux[i];
    const double Si = V[i] / g.void_volume[i];
    max_S = std::max(max_S, Si);
    min_S = std::min(min_S, Si);
  }
  for (const int f : net.counted_faces())
    if (g.gid[net.owner(f)] != g.gid[g.face_cell[f]]) // counted_faces holds gid_i <= gid_j
      ++bridges;
  const std::vector<double> sums = parallel::reproducible_sums(comm_, terms, 4);
  MPI_Allreduce(MPI_IN_PLACE, &bridges, 1, MPI_LONG_LONG, MPI_SUM, comm_);
  MPI_Allreduce(MPI_IN_PLACE, &max_S, 1, MPI_DOUBLE, MPI_MAX, comm_);
  MPI_Allreduce(MPI_IN_PLACE, &min_S, 1, MPI_DOUBLE, MPI_MIN, comm_);
  s.water = sums[0];
  s.void_volume = op_->void_total();
  s.cell_volume = op_->cell_total();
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

BridgeStatistics FlowDiagnostics::bridge_statistics() const {
  const BridgeStatistics& st = state_->statistics();
  long long v[3] = {st.bridge_steps, st.outside_calibration, st.area_fallbacks};
  MPI_Allreduce(MPI_IN_PLACE, v, 3, MPI_LONG_LONG, MPI_SUM, comm_);
  return {v[0], v[1], v[2]};
}

} // namespace wetpack::transport
