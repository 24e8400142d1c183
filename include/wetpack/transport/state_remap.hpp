// The committed transport state by grain id, independent of any cell graph, and its remap onto
// a new tessellation (MODEL.md §2). Cell water belongs to a grain and moves with it; a bridge
// belongs to a pair of grains and keeps its contact angle θ^n as long as the two grains stay
// Voronoi neighbours. What does not survive a change of topology: a pair that is no longer a
// face loses its bridge (and its angle), a new face starts without a bridge (formation is
// checked on the next accepted state, as after any step), and V_br^n of every bridge is rebuilt
// with the new weights W_i, so the jump of the other bridges of i and j does not turn their
// angles. On an unchanged tessellation the remap reproduces the state bit for bit.
#pragma once
#include <mpi.h>

#include <cstdint>
#include <span>
#include <vector>

#include "wetpack/geometry/cell_graph.hpp"
#include "wetpack/transport/bridge_network.hpp"

namespace wetpack::transport {

/// What the next step depends on, keyed by grain ids (the owned grains of this rank).
struct TransportState {
  std::vector<std::int64_t> gid;       ///< owned grains
  std::vector<double> water;           ///< V_w per grain [length^3]
  std::vector<double> last_change;     ///< predictor memory V^n − V^{n−1} per grain [length^3]
  double last_dt = 0.0;                ///< Δt of that change (0: no predictor)
  std::vector<DirectedBridge> bridges; ///< active directed faces with θ^n and V_br^n
};

/// Per-cell values of a state in the owned-cell order of a graph.
struct CellValues {
  std::vector<double> water, last_change;
};

/// `state` with every grain's record (water, predictor and the bridges of its own side,
/// gid_i) moved to the rank that owns the grain in `graph`: grains that changed rank bring
/// their state with them. Records of grains owned here stay where they are, in their order.
/// When no grain changed rank (one reduction says so) `state` is returned as it is; otherwise
/// the records go through a rendezvous rank (gid mod P), which matches each record with the
/// rank that asks for it, so no rank holds more than its own grains' records. A grain that
/// nobody owns in `graph`, or one that several ranks' states hold, is a RunError naming it,
/// agreed on every rank. Collective.
TransportState owned_state(MPI_Comm comm, TransportState state, const geometry::CellGraph& graph);

/// Water and predictor of `state` for the owned cells of `graph`, by grain id. A grain of
/// `graph` that `state` does not hold on this rank (call owned_state first when grains may
/// have changed rank, or it is not the same packing) is a RunError naming it, agreed on every
/// rank of `comm`. Collective.
CellValues remap_cells(MPI_Comm comm, const TransportState& state,
                       const geometry::CellGraph& graph);

/// The bridges of `state` whose pair is still a face of an owned cell of `graph` (the others
/// are dropped: their grains no longer touch the same Voronoi face). Pure function.
std::vector<DirectedBridge> surviving_bridges(const TransportState& state,
                                              const geometry::CellGraph& graph);

/// Σ V_w of a state over all ranks, in the order of the owned grains (collective).
double total_water(MPI_Comm comm, const TransportState& state);

} // namespace wetpack::transport
