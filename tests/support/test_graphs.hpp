// Small cell graphs for tests: hand-built ones with known geometry, and tessellated jittered
// lattices (serial, with periodic z images made here so no decomposition is needed).
#pragma once
#include <mpi.h>

#include <cmath>
#include <random>

#include "wetpack/dem/particles.hpp"
#include "wetpack/geometry/cell_graph.hpp"
#include "wetpack/geometry/tessellation.hpp"

namespace wetpack::test {

/// Adds the face i→j (and nothing else) to a graph under construction.
inline void add_face(geometry::CellGraph& g, int j, double area, double ell, Vec3 normal,
                     int cut = 0) {
  g.face_cell.push_back(j);
  g.face_area.push_back(area);
  g.face_distance.push_back(ell);
  g.face_normal.push_back(normal);
  g.face_cut.push_back(cut);
}

/// A closed vertical chain of n cells (rank-local, serial): cell k at z = k·spacing, faces to
/// k−1 and k+1 only, each cell of volume `v_cell` with `v_void` void, grain radius r.
inline geometry::CellGraph chain_graph(int n, double spacing, double r, double v_cell,
                                       double v_void, double area = 1.0) {
  geometry::CellGraph g;
  g.n_owned = static_cast<std::size_t>(n);
  g.n_global = n;
  g.face_begin.assign(1, 0);
  for (int k = 0; k < n; ++k) {
    g.gid.push_back(k);
    g.row.push_back(k);
    g.radius.push_back(r);
    g.centre.push_back({0.0, 0.0, k * spacing});
    g.volume.push_back(v_cell);
    g.grain_volume.push_back(v_cell - v_void);
    g.void_volume.push_back(v_void);
    if (k > 0)
      add_face(g, k - 1, area, spacing, {0, 0, -1});
    if (k + 1 < n)
      add_face(g, k + 1, area, spacing, {0, 0, 1});
    g.face_begin.push_back(static_cast<int>(g.face_cell.size()));
  }
  g.boundary["top"];
  g.boundary["bottom"];
  return g;
}

/// Appends the periodic z images (shifted by ±Lz) of the owned grains within `halo` of the
/// bottom and top of the box, as ghosts: the serial stand-in for the slab decomposition.
inline void add_z_images(dem::Particles& p, const geometry::Box& box, double halo) {
  for (std::size_t k = 0; k < p.n_owned; ++k) {
    const Vec3 x = p.x[k];
    if (x.z < halo)
      p.push_back(p.id[k], {x.x, x.y, x.z + box.length.z}, {}, {}, p.radius[k], 1.0);
    if (x.z > box.length.z - halo)
      p.push_back(p.id[k], {x.x, x.y, x.z - box.length.z}, {}, {}, p.radius[k], 1.0);
  }
}

/// Grains on a jittered nx×ny×nz cubic lattice of spacing `a` with radii uniform in
/// [r_lo, r_hi], in a periodic box; ghosts are the periodic z images within `halo`.
inline dem::Particles lattice_grains(int nx, int ny, int nz, double a, double r_lo, double r_hi,
                                     double jitter, unsigned seed, geometry::Box& box,
                                     double halo) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  box.length = {nx * a, ny * a, nz * a};
  dem::Particles p;
  std::int64_t id = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        Vec3 x{(i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a};
        for (int d = 0; d < 3; ++d)
          x[d] += jitter * (2.0 * u(rng) - 1.0);
        const double r = r_lo + (r_hi - r_lo) * u(rng);
        p.push_back(id++, box.wrap(x), {}, {}, r, 1.0);
      }
  p.n_owned = p.size();
  add_z_images(p, box, halo);
  return p;
}

/// Tessellated lattice sample on one rank (MPI_COMM_SELF).
inline geometry::CellGraph lattice_graph(int nx, int ny, int nz, unsigned seed, geometry::Box& box,
                                         double a = 1.06, double jitter = 0.01) {
  const double halo = 3.5 * a;
  dem::Particles p = lattice_grains(nx, ny, nz, a, 0.475, 0.525, jitter, seed, box, halo);
  return geometry::tessellate(MPI_COMM_SELF, p.view(), box, geometry::whole_box(box, halo));
}

} // namespace wetpack::test
