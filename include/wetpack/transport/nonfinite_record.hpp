// The record of non-finite values (NaN, Inf) met in residuals, Jacobians or solved states:
// the places, the cells (grain ids) and the bridges (grain-id pairs), gathered over all ranks
// into one diagnostic line (README "Stopping and restarting").
#pragma once
#include <mpi.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "wetpack/geometry/cell_graph.hpp"
#include "wetpack/transport/bridge_network.hpp"

namespace wetpack::transport {

class NonfiniteRecord {
public:
  /// Records owned cell i (and its non-finite bridges in `be`) under `where` ("residual",
  /// "Jacobian" or "state"). Local; keeps the first few cells and bridges.
  void note(const char* where, std::size_t i, const geometry::CellGraph& graph,
            const BridgeNetwork& bridges, const BridgeEval& be);
  /// One line naming the places, cells and bridges of every rank; empty when none. Collective;
  /// clears the record.
  std::string take_report(MPI_Comm comm);

private:
  std::string where_; ///< places seen (" residual Jacobian"), "" none
  std::vector<std::int64_t> cells_;
  std::vector<std::pair<std::int64_t, std::int64_t>> bridges_;
};

} // namespace wetpack::transport
