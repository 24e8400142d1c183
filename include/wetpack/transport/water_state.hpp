// The water and bridge state of the transport (MODEL.md §2, §4): the committed state of the
// last accepted step (cell water V^n, bridge topology, θ^n and V_br^n, the weight sums W, the
// predictor memory, the boundary inflow and the bridge statistics) and a trial state (a solved
// V^{n+1} with the evaluation of exactly that water). Only WaterState::commit(trial) changes
// the committed state in a run, and it reads nothing but the trial it is given.
//
// A WaterState belongs to one cell graph. After a re-tessellation a new one is built on the
// new graph and filled from the old (remap by grain id and grain-id pair, issue 9 item 4).
#pragma once
#include <mpi.h>
#include <petscvec.h>

#include <cstdint>
#include <span>
#include <vector>

#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/geometry/cell_graph.hpp"
#include "wetpack/transport/bridge_network.hpp"
#include "wetpack/transport/flow_operator.hpp"

namespace wetpack::transport {

/// Bridge-steps accumulated over accepted steps (each bridge counted once per step).
struct BridgeStatistics {
  std::int64_t bridge_steps = 0;
  std::int64_t outside_calibration = 0; ///< v > 0.05 or θ > 50° (Soulié's fit extrapolated)
  std::int64_t area_fallbacks = 0;      ///< toroidal area rule fell back to the authors'
};

/// A solved step not yet committed: V^{n+1} and the evaluation of exactly this water.
struct TrialState {
  VecHandle water;                 ///< V^{n+1} (ghosted)
  std::vector<double> water_local; ///< its owned and ghost values
  FlowEval eval;                   ///< bridges, suction and fluxes at `water` (made for it)
  double dt = 0.0;                 ///< the step length
  double inflow = 0.0;             ///< water that entered through boundaries/sources in the step
  bool ready = false;              ///< holds a step that may be committed
  bool fluxes = false;             ///< eval holds the flux terms too (not after an explicit step)
};

class WaterState {
public:
  /// No water, no bridge. Not owned: graph.
  WaterState(MPI_Comm comm, const geometry::CellGraph& graph, const water::WaterParams& water);
  WaterState(const WaterState&) = delete;
  WaterState& operator=(const WaterState&) = delete;

  /// Sets the owned water volumes, forms bridges if `form` (θ_min), drops the predictor, and
  /// rebuilds W and V_br^n.
  void set_water(std::span<const double> V_owned, bool form);
  /// Commits a trial: predictor memory, statistics, water, inflow, θ^{n+1} and V_br^{n+1},
  /// rupture and formation, then W and V_br^n of the new topology. Throws RunError when the
  /// trial is not ready. Returns whether a bridge formed or ruptured on some rank (collective).
  /// When none did, W stays and V_br^n is V_br^{n+1} as committed (the rebuild would give the
  /// same numbers: the trial's V_br was computed from this water with this W), so neither is
  /// recomputed.
  bool commit(const TrialState& trial);

  /// The base a trial of the next step is evaluated against.
  StepBase base() const { return {bridges_, Wloc_, Vloc_}; }
  /// Committed water: the ghosted vector and its owned + ghost values.
  Vec water() const { return V_; }
  std::span<const double> water_local() const { return Vloc_; }
  const BridgeNetwork& bridges() const { return bridges_; }
  /// Bridges for restoring a checkpoint (bumps the revision).
  BridgeNetwork& bridges_for_restore() {
    ++revision_;
    return bridges_;
  }
  const geometry::CellGraph& graph() const { return *graph_; }

  /// V^n − V^{n−1} of the last accepted step (owned cells) and its Δt (0: none).
  Vec predictor_change() const { return last_change_; }
  double predictor_dt() const { return last_dt_; }
  void set_predictor(std::span<const double> change_owned, double last_dt);
  void drop_predictor() { last_dt_ = 0.0; }

  double inflow_cumulative() const { return inflow_cumulative_; }
  void set_inflow_cumulative(double v) { inflow_cumulative_ = v; }
  const BridgeStatistics& statistics() const { return stats_; }
  void set_statistics(const BridgeStatistics& s) { stats_ = s; }

  /// The graph's face distances changed (grains moved between tessellations): the bridges'
  /// gaps and gap-dependent constants follow (BridgeNetwork::refresh_geometry). Collective
  /// only through the caller's next evaluation.
  void refresh_geometry();
  /// Rupture and formation by the current gaps at the committed water, `eval` the committed
  /// state's evaluation (values) at those gaps; a change rebuilds W and V_br^n as after an
  /// accepted step's. Returns the faces changed on this rank. Collective.
  int update_topology(const BridgeEval& eval);

  /// Changes whenever the committed water or bridges may have changed (diagnostics' caches).
  std::uint64_t revision() const { return revision_; }

private:
  /// W from the current topology, exchanged, then V_br^n rebuilt with it (MODEL.md §2).
  void refresh_topology();
  void count_bridges(const BridgeEval& eval);

  MPI_Comm comm_;
  const geometry::CellGraph* graph_; // not owned
  BridgeNetwork bridges_;
  VecHandle V_, W_, last_change_;
  std::vector<double> Vloc_, Wloc_;
  double last_dt_ = 0.0;
  double inflow_cumulative_ = 0.0;
  BridgeStatistics stats_;
  std::uint64_t revision_ = 0;
};

} // namespace wetpack::transport
