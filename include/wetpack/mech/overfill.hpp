// Water of a cell whose void shrank below it (grains moved, the cell was re-tessellated):
// the excess over (1 − margin) V_void moves to the cell's face neighbours in proportion to
// their free void (1 − margin) V_void,j − V_w,j, in one pass, conserving water (issue
// "coupled mechanics", item 2); when the neighbours are full (a saturated region), what they
// cannot hold goes on to the next ring of cells, up to kOverfillRings rings out.
// redistribute_overfill is a pure function on the owned cells of one rank: a neighbour on
// another rank (a ghost) takes nothing there and is not passed through, and what the owned
// rings cannot hold stays (reported). redistribute_overfill_across then offers that rest
// to the neighbours on other ranks (collective); what no neighbour can hold is reported, so
// the caller can stop with a message.
#pragma once
#include <mpi.h>

#include <cstdint>
#include <span>
#include <vector>

namespace wetpack::mech {

/// Rings of cells (face neighbours, their neighbours, …) an overfilled cell's excess may reach.
inline constexpr int kOverfillRings = 8;

struct OverfillResult {
  std::int64_t cells = 0; ///< owned cells that were above the cap
  double moved = 0.0;     ///< water moved to neighbours [length³]
  double left = 0.0;      ///< excess no owned neighbour could take [length³]
};

/// Moves the excess of every owned cell i (V[i] > (1 − margin) void_volume[i]) to its owned
/// neighbours, and what they cannot hold to the next ring of owned cells (up to
/// kOverfillRings). CSR faces: face_begin (n_owned + 1), face_cell (local indices; ≥ n_owned is
/// a ghost). V (owned, in/out), void_volume (owned). margin in [0, 1). The cells above the cap
/// are visited in index order; a cell's free void is that of the state before the pass minus
/// what earlier cells gave it, so no cell is pushed over the cap.
OverfillResult redistribute_overfill(std::span<const int> face_begin,
                                     std::span<const int> face_cell, std::span<double> V,
                                     std::span<const double> void_volume, double margin);

/// The second pass, after redistribute_overfill on every rank: the excess still above the cap
/// of each owned cell moves to its ghost neighbours (cells of other ranks; `gid` holds the
/// grain id of every local cell, owned then ghost) in proportion to their free void, which each
/// owner reports after its own first pass. An owner asked for more than its free void by
/// several cells accepts the same fraction of every request, so no cell is pushed over its
/// cap; each sender removes exactly what was accepted (water conserved). Returns this rank's
/// moved (sent) water and what stays above the caps (`cells` counts the owned cells that
/// sent). Collective.
OverfillResult redistribute_overfill_across(MPI_Comm comm, std::span<const int> face_begin,
                                            std::span<const int> face_cell,
                                            std::span<const std::int64_t> gid, std::span<double> V,
                                            std::span<const double> void_volume, double margin);

} // namespace wetpack::mech
