// The committed water and bridge state and its one way forward, commit(trial)
// (see water_state.hpp; MODEL.md §2 for the topology rules).
#include "wetpack/transport/water_state.hpp"

#include <algorithm>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/water/capillary_force.hpp"

namespace wetpack::transport {

WaterState::WaterState(MPI_Comm comm, const geometry::CellGraph& graph,
                       const water::WaterParams& water)
    : comm_(comm), graph_(&graph), bridges_(graph, water) {
  const PetscInt n = static_cast<PetscInt>(graph.n_owned);
  std::vector<PetscInt> ghosts(graph.row.begin() + static_cast<long>(graph.n_owned),
                               graph.row.end());
  WP_PETSC(VecCreateGhost(comm, n, PETSC_DECIDE, static_cast<PetscInt>(ghosts.size()),
                          ghosts.data(), V_.out()));
  W_ = duplicate(V_);
  last_change_ = duplicate(V_);
  Vloc_.assign(graph.n_local(), 0.0);
  Wloc_.assign(graph.n_local(), 0.0);
}

void WaterState::set_water(std::span<const double> V_owned, bool form) {
  PetscScalar* a = nullptr;
  WP_PETSC(VecGetArray(V_, &a));
  std::copy(V_owned.begin(), V_owned.begin() + static_cast<long>(graph_->n_owned), a);
  WP_PETSC(VecRestoreArray(V_, &a));
  ghost_update(V_);
  local_values(V_, graph_->n_local(), Vloc_);
  if (form)
    bridges_.form_initial(Vloc_);
  last_dt_ = 0.0;
  refresh_topology();
}

void WaterState::refresh_topology() {
  local_values(V_, graph_->n_local(), Vloc_);
  {
    PetscScalar* w = nullptr;
    WP_PETSC(VecGetArray(W_, &w));
    bridges_.weight_sums(std::span<double>(w, graph_->n_owned));
    WP_PETSC(VecRestoreArray(W_, &w));
  }
  ghost_update(W_);
  local_values(W_, graph_->n_local(), Wloc_);
  bridges_.rebase(Vloc_, Wloc_);
  ++revision_;
}

void WaterState::count_bridges(const BridgeEval& eval) {
  // Statistics of the accepted state's bridges, each counted once (lower grain id side).
  for (const int f : bridges_.counted_faces()) {
    ++stats_.bridge_steps;
    if (water::outside_calibration(eval.V[f] / bridges_.reduced_volume_scale(f), eval.theta[f]))
      ++stats_.outside_calibration;
    if (eval.area_fallback[f])
      ++stats_.area_fallbacks;
  }
}

bool WaterState::commit(const TrialState& trial) {
  if (!trial.ready)
    throw RunError("WaterState::commit: no solved trial step to commit");
  WP_PETSC(VecWAXPY(last_change_, -1.0, V_, trial.water));
  last_dt_ = trial.dt;
  count_bridges(trial.eval.bridges);
  WP_PETSC(VecCopy(trial.water, V_));
  ghost_update(V_);
  inflow_cumulative_ += trial.inflow;
  bridges_.commit(trial.eval.bridges);
  local_values(V_, graph_->n_local(), Vloc_);
  const int changed = bridges_.update_topology(Vloc_, trial.eval.bridges);
  if (all_ok(comm_, changed == 0)) {
    ++revision_;
    return false;
  }
  refresh_topology();
  return true;
}

void WaterState::refresh_geometry() {
  bridges_.refresh_geometry();
  ++revision_;
}

int WaterState::update_topology(const BridgeEval& eval) {
  const int changed = bridges_.update_topology(Vloc_, eval);
  if (!all_ok(comm_, changed == 0))
    refresh_topology();
  return changed;
}

void WaterState::set_predictor(std::span<const double> change_owned, double last_dt) {
  PetscScalar* d = nullptr;
  WP_PETSC(VecGetArray(last_change_, &d));
  std::copy(change_owned.begin(), change_owned.begin() + static_cast<long>(graph_->n_owned), d);
  WP_PETSC(VecRestoreArray(last_change_, &d));
  last_dt_ = last_dt;
}

} // namespace wetpack::transport
