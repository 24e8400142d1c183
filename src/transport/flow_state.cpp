// FlowProblem: its committed state by grain id, restoring it on a graph, and moving onto a new
// tessellation (rebind). The remap rules are in state_remap.hpp (MODEL.md §2). The committed
// state itself lives in the WaterState; a rebind builds a new operator, state, diagnostics and
// solver on the new graph (bind) and fills the new WaterState from the old one by grain id.
#include <string>
#include <utility>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/transport/flow_problem.hpp"

namespace wetpack::transport {

TransportState FlowProblem::state() const {
  TransportState s;
  const std::size_t n = graph_->n_owned;
  s.gid.assign(graph_->gid.begin(), graph_->gid.begin() + static_cast<long>(n));
  const PetscScalar* a = nullptr;
  WP_PETSC(VecGetArrayRead(state_->water(), &a));
  s.water.assign(a, a + n);
  WP_PETSC(VecRestoreArrayRead(state_->water(), &a));
  s.last_change = predictor_change();
  s.last_dt = state_->predictor_dt();
  s.bridges = state_->bridges().directed_state();
  return s;
}

void FlowProblem::restore_state(const TransportState& state, bool keep_references) {
  const TransportState s = owned_state(comm_, state, *graph_); // grains that changed rank
  const CellValues cells = remap_cells(comm_, s, *graph_);
  const std::vector<DirectedBridge> bridges = surviving_bridges(s, *graph_);
  trial_.ready = false;
  state_->bridges_for_restore().restore_directed(bridges, false);
  set_water(cells.water, false); // W and V_br^n with this topology; drops the predictor
  if (keep_references)
    state_->bridges_for_restore().restore_directed(bridges, true);
  set_predictor(cells.last_change, s.last_dt);
  // A restored bridge outside J's formable pattern (a state written with a larger
  // -bridge_formation_gap) is a bad combination of inputs, refused before any step.
  if (const long outside = bridges_outside_pattern(); outside > 0)
    throw InputError("option -transport_jacobian_pattern formable: restored bridges sit on " +
                     std::to_string(outside) +
                     " faces whose gap rules out forming one with this run's "
                     "-bridge_formation_gap; use -transport_jacobian_pattern all");
}

namespace {

/// What a rebind carries over besides the TransportState: the loading (the operator's) and
/// the inflow and statistics (the WaterState's).
struct Carried {
  Loading loading;
  double inflow = 0.0;
  BridgeStatistics stats;
};

} // namespace

void FlowProblem::rebind(const geometry::CellGraph& graph) {
  const TransportState s = state();
  const Carried c{op_->loading(), state_->inflow_cumulative(), state_->statistics()};
  release();
  bind(graph);
  graph_owner_.reset(); // the old graph, if shared, is no longer needed
  op_->set_loading(c.loading);
  state_->set_inflow_cumulative(c.inflow);
  state_->set_statistics(c.stats);
  restore_state(s);
}

void FlowProblem::rebind(std::shared_ptr<const geometry::CellGraph> graph) {
  // The old graph stays alive (graph_owner_) until the state has left it.
  const TransportState s = state();
  const Carried c{op_->loading(), state_->inflow_cumulative(), state_->statistics()};
  release();
  bind(*graph);
  graph_owner_ = std::move(graph);
  op_->set_loading(c.loading);
  state_->set_inflow_cumulative(c.inflow);
  state_->set_statistics(c.stats);
  restore_state(s);
}

} // namespace wetpack::transport
