// Water of a cell whose void shrank below it (grains moved, the cell was re-tessellated):
// the excess over (1 − margin) V_void moves to the cell's face neighbours in proportion to
// their free void (1 − margin) V_void,j − V_w,j, in one pass, conserving water (issue
// "coupled mechanics", item 2). Pure function on the owned cells of one rank: a neighbour on
// another rank (a ghost) takes nothing, and what the owned neighbours cannot hold stays
// (reported, so the caller can stop with a message).
#pragma once
#include <cstdint>
#include <span>
#include <vector>

namespace wetpack::mech {

struct OverfillResult {
  std::int64_t cells = 0; ///< owned cells that were above the cap
  double moved = 0.0;     ///< water moved to neighbours [length³]
  double left = 0.0;      ///< excess no owned neighbour could take [length³]
};

/// Moves the excess of every owned cell i (V[i] > (1 − margin) void_volume[i]) to its owned
/// neighbours. CSR faces: face_begin (n_owned + 1), face_cell (local indices; ≥ n_owned is a
/// ghost). V (owned, in/out), void_volume (owned). margin in [0, 1). The cells above the cap
/// are visited in index order; a neighbour's free void is that of the state before the pass
/// minus what earlier cells gave it, so no neighbour is pushed over the cap.
OverfillResult redistribute_overfill(std::span<const int> face_begin,
                                     std::span<const int> face_cell, std::span<double> V,
                                     std::span<const double> void_volume, double margin);

} // namespace wetpack::mech
