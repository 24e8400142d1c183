// Tiled packings: a periodic packing of box L is replicated nx × ny × nz times into the box
// (nx Lx, ny Ly, nz Lz). Copy t = (iz ny + iy) nx + ix of grain id is shifted by
// (ix Lx, iy Ly, iz Lz) and gets id + t · stride (stride = largest id + 1), so ids stay unique
// and follow tile order. Because the packing is periodic, the copies fit together exactly:
// every contact of the tiled packing is a contact of the original (same overlap), so the
// grain count is nx ny nz times, the nominal porosity the same, and no overlap larger.
//
// The copies are exact, so the tiled packing is periodic with the tile's period: its structure
// factor S(k) at the tile wavevectors k = 2π (m_x/Lx, m_y/Ly, m_z/Lz) is nx ny nz times the
// tile's own. An optional relaxation breaks that periodicity: random velocities of a given
// speed (hash of seed and id, rank-independent) and the packing protocol of compaction.hpp
// from radius scale s0 < 1 (the grains shrink, move apart at solid fraction s0³ (1 − φ), grow
// back to the same porosity, and relax with friction).
#pragma once
#include <cstdint>

#include "wetpack/dem/particles.hpp"
#include "wetpack/geometry/box.hpp"
#include "wetpack/parallel/decomposition.hpp"

namespace wetpack::dem {

/// Numbers of copies along x, y, z (each ≥ 1).
struct TileCounts {
  int nx = 1, ny = 1, nz = 1;
  std::int64_t count() const { return static_cast<std::int64_t>(nx) * ny * nz; }
  bool identity() const { return count() == 1; }
};

/// The box of `t` copies of `box` [length].
geometry::Box tiled_box(const geometry::Box& box, const TileCounts& t);

/// Replaces the owned grains of `p` (any rank layout on `comm`, positions in `box`, ghosts
/// dropped) by this rank's copies of them, with their velocities and spin; spring history is
/// dropped (cached and imported packings carry none either). The copies are
/// not yet redistributed: call Decomposition::redistribute on a decomposition of
/// tiled_box(box, t). Returns the id stride. Throws InputError for a count below 1.
/// Collective on `comm`.
std::int64_t tile_packing(Particles& p, const geometry::Box& box, const TileCounts& t,
                          MPI_Comm comm);

/// Sets every owned grain's velocity to `speed` [length/time] in a direction drawn from a hash
/// of (seed, id), spin to zero. Rank-independent.
void random_velocities(Particles& p, double speed, std::uint64_t seed);

} // namespace wetpack::dem
