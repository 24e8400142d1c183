// The cell adjacency graph of the radical Voronoi tessellation (MODEL.md §1): one cell per
// grain, one face per pair of neighbouring cells. It is what the water transport assembles its
// distributed PETSc matrices from, so it carries a global row numbering and an owned/ghost
// split: rows [row_begin, row_begin + n_owned) belong to this rank.
#pragma once
#include <petscsys.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "wetpack/core/vec3.hpp"

namespace wetpack::geometry {

/// Owned cells are local indices [0, n_owned) in the order of the owned grains; ghost cells
/// [n_owned, n_local()) are face neighbours of owned cells that another rank owns. A periodic
/// image of an owned grain maps to that owned cell, never to a ghost.
struct CellGraph {
  std::int64_t n_global = 0; ///< cells on all ranks
  PetscInt row_begin = 0;    ///< first global row owned here
  std::size_t n_owned = 0;

  // Per local cell (owned then ghost).
  std::vector<std::int64_t> gid; ///< grain id
  std::vector<PetscInt> row;     ///< global row (contiguous per rank)
  std::vector<double> radius;    ///< grain radius [length]

  // Per owned cell.
  std::vector<Vec3> centre;         ///< grain centre, wrapped into the box
  std::vector<double> volume;       ///< V_cell [length^3]
  std::vector<double> grain_volume; ///< part of the grain inside its cell [length^3]
  std::vector<double> void_volume;  ///< V_cell − V_grain [length^3]

  // Faces of owned cells in CSR form: faces of cell i are [face_begin[i], face_begin[i+1]).
  std::vector<int> face_begin{0};
  std::vector<int> face_cell;        ///< local index of the neighbour cell
  std::vector<double> face_area;     ///< A_face [length^2]
  std::vector<double> face_distance; ///< ℓ_ij, centre distance by minimum image [length]
  std::vector<Vec3> face_normal;     ///< unit vector from centre i to centre j (image)
  /// +1: the pair crosses the periodic z cut with j above the top (i is a top boundary cell);
  /// −1: j below the bottom (i is a bottom boundary cell); 0: an interior pair.
  std::vector<int> face_cut;

  /// Named boundary sets of owned local cells: "top" and "bottom" of the z cut now; walls
  /// or porous plates later.
  std::map<std::string, std::vector<int>> boundary;

  std::size_t n_local() const { return gid.size(); }
  std::size_t n_faces() const { return face_cell.size(); }
  int degree(std::size_t i) const { return face_begin[i + 1] - face_begin[i]; }
};

} // namespace wetpack::geometry
