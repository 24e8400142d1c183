// Test helper (MPI cases): a jittered lattice packing spread over a decomposition, its
// tessellation, a short fixed-Δt transport run, and per-cell results gathered on rank 0 by
// grain id, so that distributed runs can be compared with a serial one (test_rank_agreement,
// test_grid_decomposition). Gathering everything is allowed in tests only.
#pragma once
#include <catch2/catch.hpp>
#include <mpi.h>
#include <petscvec.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "support/scoped_options.hpp"
#include "wetpack/core/hash.hpp"
#include "wetpack/dem/particles.hpp"
#include "wetpack/geometry/tessellation.hpp"
#include "wetpack/parallel/decomposition.hpp"
#include "wetpack/transport/flow_problem.hpp"

namespace wetpack::test {

/// A jittered nx × ny × nz lattice of spacing a (radii 0.475–0.525, deterministic by id).
struct Lattice {
  int nx, ny, nz;
  double a;
  geometry::Box box() const { return geometry::Box{{nx * a, ny * a, nz * a}}; }
};

/// The lattice grains whose centres `decomp` gives to this rank.
inline dem::Particles lattice_grains(const Lattice& l, const parallel::Decomposition& decomp) {
  dem::Particles p;
  const auto& box = decomp.box();
  for (int k = 0; k < l.nz; ++k)
    for (int j = 0; j < l.ny; ++j)
      for (int i = 0; i < l.nx; ++i) {
        const std::int64_t id = (static_cast<std::int64_t>(k) * l.ny + j) * l.nx + i;
        std::uint64_t h = splitmix64(static_cast<std::uint64_t>(id) + 99);
        Vec3 x{(i + 0.5) * l.a, (j + 0.5) * l.a, (k + 0.5) * l.a};
        for (int d = 0; d < 3; ++d) {
          x[d] += 0.03 * (2.0 * unit_real(h) - 1.0);
          h = splitmix64(h);
        }
        x = box.wrap(x);
        const double r = 0.475 + 0.05 * unit_real(h);
        if (decomp.owner_of(x) == decomp.rank())
          p.push_back(id, x, {}, {}, r, 1.0);
      }
  p.n_owned = p.size();
  return p;
}

/// Tessellation of the lattice on `comm` with ghost width `halo` and rank grid `grid`.
inline geometry::CellGraph tessellate_lattice(MPI_Comm comm, const Lattice& l, double halo,
                                              parallel::RankGrid grid = {}) {
  parallel::Decomposition decomp(comm, l.box(), halo, grid);
  dem::Particles p = lattice_grains(l, decomp);
  decomp.migrate(p);
  decomp.build_ghosts(p, halo);
  return geometry::tessellate(comm, p.view(), l.box(), decomp.subdomain(halo));
}

struct CellRecord {
  double volume, void_volume;
  std::vector<std::pair<std::int64_t, double>> faces; // (neighbour id, area)
};

/// Gathers every rank's flat double array on rank 0 (test-only), in rank order.
inline std::vector<double> gather_to_root(MPI_Comm comm, const std::vector<double>& flat) {
  int size = 1, rank = 0;
  MPI_Comm_size(comm, &size);
  MPI_Comm_rank(comm, &rank);
  int n = static_cast<int>(flat.size());
  std::vector<int> counts(size), displs(size);
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm);
  for (int r = 1; r < size; ++r)
    displs[r] = displs[r - 1] + counts[r - 1];
  std::vector<double> all(rank == 0 ? displs[size - 1] + counts[size - 1] : 0);
  MPI_Gatherv(flat.data(), n, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, 0,
              comm);
  return all;
}

/// Gathers per-cell records by grain id to rank 0 (test-only).
inline std::map<std::int64_t, CellRecord> gather_cells(MPI_Comm comm,
                                                       const geometry::CellGraph& g) {
  std::vector<double> flat;
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    flat.push_back(static_cast<double>(g.gid[i]));
    flat.push_back(g.volume[i]);
    flat.push_back(g.void_volume[i]);
    flat.push_back(g.degree(i));
    for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f) {
      flat.push_back(static_cast<double>(g.gid[g.face_cell[f]]));
      flat.push_back(g.face_area[f]);
    }
  }
  const std::vector<double> all = gather_to_root(comm, flat);
  std::map<std::int64_t, CellRecord> out;
  for (std::size_t k = 0; k < all.size();) {
    const auto id = static_cast<std::int64_t>(all[k]);
    CellRecord c{all[k + 1], all[k + 2], {}};
    const int nf = static_cast<int>(all[k + 3]);
    k += 4;
    for (int f = 0; f < nf; ++f, k += 2)
      c.faces.emplace_back(static_cast<std::int64_t>(all[k]), all[k + 1]);
    out[id] = c;
  }
  return out;
}

/// How far two gathered tessellations differ: cells whose face lists differ, and the largest
/// volume and face-area differences relative to the cell volume.
struct CellDifference {
  int face_mismatch = 0;
  double volume = 0.0, area = 0.0;
};

inline CellDifference compare_cells(const std::map<std::int64_t, CellRecord>& a,
                                    const std::map<std::int64_t, CellRecord>& b) {
  CellDifference d;
  for (const auto& [id, c] : b) {
    const auto it = a.find(id);
    if (it == a.end()) {
      ++d.face_mismatch;
      continue;
    }
    const CellRecord& p = it->second;
    d.volume = std::max(d.volume, std::abs(p.volume - c.volume) / c.volume);
    d.volume = std::max(d.volume, std::abs(p.void_volume - c.void_volume) / c.volume);
    if (p.faces.size() != c.faces.size()) {
      ++d.face_mismatch;
      continue;
    }
    for (std::size_t f = 0; f < c.faces.size(); ++f) {
      if (p.faces[f].first != c.faces[f].first)
        ++d.face_mismatch;
      d.area = std::max(d.area, std::abs(p.faces[f].second - c.faces[f].second) / c.volume);
    }
  }
  return d;
}

inline std::map<std::int64_t, double> gather_water(MPI_Comm comm, const geometry::CellGraph& g,
                                                   Vec V) {
  const PetscScalar* a = nullptr;
  VecGetArrayRead(V, &a);
  std::vector<double> flat;
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    flat.push_back(static_cast<double>(g.gid[i]));
    flat.push_back(a[i]);
  }
  VecRestoreArrayRead(V, &a);
  const std::vector<double> all = gather_to_root(comm, flat);
  std::map<std::int64_t, double> out;
  for (std::size_t k = 0; k < all.size(); k += 2)
    out[static_cast<std::int64_t>(all[k])] = all[k + 1];
  return out;
}

/// Solver tolerances tight enough that the rank-dependent preconditioner does not matter when a
/// distributed run is compared with a serial one (for the lifetime of the object).
struct TightSolverOptions : ScopedOptions {
  TightSolverOptions()
      : ScopedOptions{{"-flow_snes_rtol", "1e-13"},
                      {"-flow_snes_atol", "1e-16"},
                      {"-flow_ksp_rtol", "1e-14"},
                      {"-flow_snes_max_it", "100"}} {}
};

/// The seeded initial water of cell `id`: 0.3–0.7 of its void volume.
inline double initial_water(std::int64_t id, double void_volume) {
  return (0.3 + 0.4 * unit_real(splitmix64(static_cast<std::uint64_t>(id) + 7))) * void_volume;
}

/// Twelve fixed steps of 2 time units (wetting, then drainage half-way: both boundary sets and
/// angle senses) from initial_water; the water field gathered on rank 0 by grain id.
inline std::map<std::int64_t, double> run_transport(MPI_Comm comm, const geometry::CellGraph& g) {
  water::WaterParams wp;
  transport::TransportParams tp;
  tp.rho_g = 1e-3;
  transport::FlowProblem flow(comm, g, wp, tp);
  std::vector<double> V(g.n_owned);
  for (std::size_t i = 0; i < g.n_owned; ++i)
    V[i] = initial_water(g.gid[i], g.void_volume[i]);
  flow.set_water(V, true);
  transport::Loading L;
  L.mode = transport::Loading::Mode::FixedFlux;
  L.delta_p = 0.01;
  flow.set_loading(L);
  for (int step = 0; step < 12; ++step) {
    if (step == 6) {
      L.phase = transport::Phase::Drainage;
      flow.set_loading(L);
    }
    auto r = flow.try_step(2.0);
    REQUIRE(r.converged);
    flow.accept();
  }
  return gather_water(comm, g, flow.water());
}

} // namespace wetpack::test
