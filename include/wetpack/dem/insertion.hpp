// Random non-overlapping insertion of spheres at low solid fraction, deterministic for a seed
// and independent of the number of ranks, with only a local cell grid per rank.
//
// Scheme (parallel random sequential addition by colour rounds): the box is cut into
// nx × ny × nz cells of side ≥ the largest inserted diameter, with every n even so that cells
// of one colour (ix mod 2, iy mod 2, iz mod 2) are never neighbours, also across the periodic
// faces. In round r and colour c every cell of colour c draws one candidate (uniform position
// in the cell, uniform radius in [r_min, r_max]) from a counter-based hash of (seed, r, cell);
// it is accepted when it overlaps no grain accepted earlier in its 27 neighbour cells. Two
// candidates of the same colour cannot overlap, so acceptance does not depend on the order
// in which cells are visited, nor on which rank owns them. Ranks own contiguous blocks of
// cell layers and exchange the grains just accepted in their boundary layers with the ranks
// below and above after each colour. Rounds stop after the phase in which the global count
// reaches N; the surplus of that phase is dropped in global cell order. Ids follow global
// (cell, round) order. Grains are then migrated to their slab owner.
//
// Inserted positions are non-overlapping for the radii scaled by `radius_scale` (s0, chosen so
// that the solid fraction is `solid_fraction`); Particles::radius holds the unscaled radii,
// which a compaction then grows into.
#pragma once
#include <cstdint>

#include "wetpack/dem/particles.hpp"
#include "wetpack/parallel/slab_decomposition.hpp"

namespace wetpack::dem {

struct InsertionParams {
  std::int64_t n_grains = 2500;
  double radius_min = 0.475;     ///< [length]
  double radius_max = 0.525;     ///< [length]
  double solid_fraction = 0.25;  ///< expected Σ V(s0 R) / V_box at insertion [-]
  double density = 1.0;          ///< grain mass = density · 4/3 π R³ (unscaled R) [mass/length³]
  std::uint64_t seed = 1;
  int max_rounds = 2000;         ///< RunError when N grains do not fit in this many rounds
};

struct InsertionResult {
  double radius_scale = 1.0;  ///< s0: grains do not overlap with radii s0 R [-]
  int rounds = 0;             ///< rounds used
};

/// Fills `out` (replaced) with this rank's share of the inserted grains: zero velocities,
/// radius R (unscaled), mass from the density. Collective on decomp.comm(). Throws InputError
/// when the box is narrower than two inserted diameters or has fewer cell layers than ranks.
InsertionResult random_insertion(const InsertionParams& params,
                                 const parallel::SlabDecomposition& decomp, Particles& out);

}  // namespace wetpack::dem
