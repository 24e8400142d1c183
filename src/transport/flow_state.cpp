// FlowProblem: its committed state by grain id, restoring it on a graph, and moving onto a new
// tessellation (rebind). The remap rules are in state_remap.hpp (MODEL.md §2).
#include <utility>

#include "wetpack/core/petsc_error.hpp"
#include "wetpack/transport/flow_problem.hpp"

namespace wetpack::transport {

TransportState FlowProblem::state() const {
  TransportState s;
  const std::size_t n = graph_->n_owned;
  s.gid.assign(graph_->gid.begin(), graph_->gid.begin() + static_cast<long>(n));
  const PetscScalar* a = nullptr;
  WP_PETSC(VecGetArrayRead(V_, &a));
  s.water.assign(a, a + n);
  WP_PETSC(VecRestoreArrayRead(V_, &a));
  s.last_change = predictor_change();
  s.last_dt = last_dt_;
  s.bridges = bridges_.directed_state();
  return s;
}

void FlowProblem::restore_state(const TransportState& s, bool keep_references) {
  const CellValues cells = remap_cells(comm_, s, *graph_);
  const std::vector<DirectedBridge> bridges = surviving_bridges(s, *graph_);
  bridges_.restore_directed(bridges, false);
  set_water(cells.water, false);  // W and V_br^n with this topology; drops the predictor
  if (keep_references) bridges_.restore_directed(bridges, true);
  set_predictor(cells.last_change, s.last_dt);
}

void FlowProblem::rebind(const geometry::CellGraph& graph) {
  const TransportState s = state();
  release();
  bind(graph);
  graph_owner_.reset();  // the old graph, if shared, is no longer needed
  restore_state(s);
}

void FlowProblem::rebind(std::shared_ptr<const geometry::CellGraph> graph) {
  // The old graph stays alive (graph_owner_) until the state has left it.
  const TransportState s = state();
  release();
  bind(*graph);
  graph_owner_ = std::move(graph);
  restore_state(s);
}

}  // namespace wetpack::transport
