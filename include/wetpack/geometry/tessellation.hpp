// Radical (power / Laguerre) Voronoi tessellation of the owned grains with voro++, periodic in
// x and y by the container and in z by ghost images (MODEL.md §1). Each rank tessellates only
// the grains it owns, using ghosts within `halo`; a check proves that no grain outside the halo
// could cut an owned cell, so the result does not depend on the rank count.
#pragma once
#include <mpi.h>

#include "wetpack/core/error.hpp"
#include "wetpack/geometry/box.hpp"
#include "wetpack/geometry/cell_graph.hpp"
#include "wetpack/geometry/grain_view.hpp"

namespace wetpack::geometry {

/// The box of space whose grains a rank owns, and the ghost halo around it [length]. Along a
/// split direction the ghosts cover `halo` beyond both faces (z: with z shifted across the
/// periodic cut; x, y: at their owners' wrapped coordinates); an unsplit x or y is periodic.
struct Subdomain {
  Subdomain() = default;
  /// Not an aggregate: a brace list of the old slab extent {z_lo, z_hi, halo} must not compile.
  Subdomain(const Vec3& lo_, const Vec3& hi_, double halo_, bool split_x, bool split_y)
      : lo(lo_), hi(hi_), halo(halo_), split{split_x, split_y, true} {}
  Vec3 lo, hi;                          ///< owned box [lo, hi) [length]
  double halo = 0.0;                    ///< ghost width [length]
  bool split[3] = {false, false, true}; ///< x, y have ghosts (else periodic); z always has
};

/// The whole box as one subdomain (a serial run: x and y periodic, z images within `halo`).
inline Subdomain whole_box(const Box& box, double halo) {
  return Subdomain({0.0, 0.0, 0.0}, box.length, halo, false, false);
}

/// The ghost halo was too thin to prove every owned cell exact. `needed` [length] is the halo
/// that would have sufficed for every owned cell on every rank (the same value on all ranks).
struct HaloTooThin : RunError {
  HaloTooThin(const std::string& what, double needed_halo) : RunError(what), needed(needed_halo) {}
  double needed;
};

/// Tessellates the owned grains of `grains` (e.g. dem::Particles::view(); ghosts must cover
/// `extent.halo` around the subdomain along its split directions).
/// Collective on `comm` (row numbering).
/// Throws HaloTooThin (on every rank) when the halo is too thin to make every owned cell exact.
CellGraph tessellate(MPI_Comm comm, const GrainView& grains, const Box& box,
                     const Subdomain& extent);

/// Volume of the part of sphere i beyond the radical plane shared with sphere j at centre
/// distance `ell` (0 when the spheres do not overlap) [length^3].
double radical_cap_volume(double r_i, double r_j, double ell);

} // namespace wetpack::geometry
