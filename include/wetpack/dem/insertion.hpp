// Random non-overlapping insertion of spheres at low solid fraction, deterministic for a seed
// and independent of the number of ranks, with only a local cell grid per rank.
//
// Scheme (parallel random sequential addition by colour rounds): the box is cut into
// nx × ny × nz cells of side ≥ the largest inserted diameter, with every n even so that cells
// of one colour (ix mod 2, iy mod 2, iz mod 2) are never neighbours, also across the periodic
// faces. The N radii are drawn first, from a counter-based hash of (seed, j) for j < N, and
// queued largest first; the queue is distributed: each rank draws and holds about N/P of it
// (a distributed sort, fixed by the values alone since equal radii are interchangeable), and
// released grains go back to its front held by the ranks that released them, so no rank holds
// O(N) of it and the items taken go from their holders to the cells' ranks. In round r and colour c
// every cell of colour c without a pending grain takes the next queue item (slots by a scan in
// global cell order, scrambled so that size does not follow position), and every cell with a
// pending grain draws a uniform position in the cell from a hash of (seed, r, cell); the
// grain is accepted when it overlaps no grain accepted earlier in its 27 neighbour cells,
// else it stays pending and retries in the next round. Two candidates of the same colour
// cannot overlap, so acceptance does not depend on the order in which cells are visited, nor
// on which rank owns them. Ranks own contiguous blocks of cell layers and exchange the grains
// just accepted in their boundary layers with the ranks below and above after each colour.
// Rounds stop when all N grains are placed, so the packing holds exactly the drawn sample:
// rejections do not thin out the large grains, and large grains go in while there is room.
// Ids follow global (cell, round) order. Grains are then migrated to their slab owner.
//
// Inserted positions are non-overlapping for the radii scaled by `radius_scale` (s0, chosen so
// that the solid fraction is `solid_fraction`); Particles::radius holds the unscaled radii,
// which a compaction then grows into.
#pragma once
#include <cstdint>
#include <functional>

#include "wetpack/dem/particles.hpp"
#include "wetpack/parallel/decomposition.hpp"

namespace wetpack::dem {

/// Maps a 64-bit hash to a radius in [radius_min, radius_max] [length]. Must be a pure
/// function of the hash (no state, same result on every rank), e.g. geometry::radius_from_hash.
using RadiusSampler = std::function<double(std::uint64_t hash)>;

struct InsertionParams {
  std::int64_t n_grains = 2500;
  double radius_min = 0.475;    ///< [length]
  double radius_max = 0.525;    ///< [length]
  RadiusSampler radius_sampler; ///< empty: uniform in [radius_min, radius_max]
  double mean_radius_cubed = 0; ///< E[R³] of the sampler [length³]; 0: mean_radius_power(·, 3)
  double solid_fraction = 0.25; ///< expected Σ V(s0 R) / V_box at insertion [-]
  double density = 1.0;         ///< grain mass = density · 4/3 π R³ (unscaled R) [mass/length³]
  std::uint64_t seed = 1;
  int max_rounds = 2000; ///< RunError when the N grains are not all placed in this many rounds
};

struct InsertionResult {
  double radius_scale = 1.0;        ///< s0: grains do not overlap with radii s0 R [-]
  int rounds = 0;                   ///< rounds used
  std::int64_t queue_items_max = 0; ///< most radius-queue items any rank held at once [-]
  std::int64_t released = 0;        ///< grains sent back to the queue after failed tries [-]
  std::int64_t front_max = 0;       ///< most released grains waiting at the queue's front [-]
};

/// E[R^power] of the radius distribution of `params`: exact for the uniform default, else the
/// average of the sampler over 2^16 fixed hashes (deterministic, rank-independent).
double mean_radius_power(const InsertionParams& params, int power);

/// Fills `out` (replaced) with this rank's share of the inserted grains: zero velocities,
/// radius R (unscaled), mass from the density. Collective on decomp.comm(). Throws InputError
/// when the box is narrower than two inserted diameters or has fewer cell layers than ranks,
/// RunError when the sampler returns a radius outside [radius_min, radius_max].
InsertionResult random_insertion(const InsertionParams& params,
                                 const parallel::Decomposition& decomp, Particles& out);

} // namespace wetpack::dem
