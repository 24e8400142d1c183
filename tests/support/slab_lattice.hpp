// A jittered lattice of grains decomposed into slabs, tessellated on every rank, and a wet start
// driven through the top: the distributed sample of the MPI transport tests (1–3 ranks).
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "wetpack/dem/particles.hpp"
#include "wetpack/geometry/packing.hpp"
#include "wetpack/geometry/tessellation.hpp"
#include "wetpack/parallel/decomposition.hpp"
#include "wetpack/transport/flow_problem.hpp"

namespace wetpack::test {

constexpr int NX = 5, NY = 5, NZ = 14; // tall enough for 3 ranks (slab > halo)
constexpr double A = 1.06, HALO = 4.4;

/// Jittered lattice grains of this rank's slab; `sideways` moves every grain in x and y only
/// (by up to that much), so each grain keeps its owner while the tessellation changes;
/// `lift` translates the whole packing along z (periodic), which moves grains across ranks.
inline std::shared_ptr<const geometry::CellGraph>
tessellate_lattice(MPI_Comm comm, const geometry::Box& box, double sideways, double lift = 0.0) {
  parallel::Decomposition decomp(comm, box, HALO);
  dem::Particles p;
  for (int k = 0; k < NZ; ++k)
    for (int j = 0; j < NY; ++j)
      for (int i = 0; i < NX; ++i) {
        const std::int64_t id = (static_cast<std::int64_t>(k) * NY + j) * NX + i;
        std::uint64_t h = geometry::splitmix64(static_cast<std::uint64_t>(id) + 41);
        Vec3 x{(i + 0.5) * A, (j + 0.5) * A, (k + 0.5) * A};
        for (int d = 0; d < 3; ++d) {
          x[d] += 0.03 * (2.0 * geometry::unit_real(h) - 1.0);
          h = geometry::splitmix64(h);
        }
        const double r = 0.475 + 0.05 * geometry::unit_real(h);
        for (int d = 0; d < 2; ++d) {
          h = geometry::splitmix64(h);
          x[d] += sideways * (2.0 * geometry::unit_real(h) - 1.0);
        }
        x.z += lift;
        x = box.wrap(x);
        if (decomp.owner_of(x) == decomp.rank())
          p.push_back(id, x, {}, {}, r, 1.0);
      }
  p.n_owned = p.size();
  decomp.migrate(p);
  decomp.build_ghosts(p, HALO);
  return std::make_shared<const geometry::CellGraph>(
      geometry::tessellate(comm, p.view(), box, decomp.subdomain(HALO)));
}

inline geometry::Box lattice_box() {
  geometry::Box box;
  box.length = {NX * A, NY * A, NZ * A};
  return box;
}

/// A wet start with some spread, driven through the top (fixed flux), as in a scan.
inline void start(transport::FlowProblem& flow, const geometry::CellGraph& g) {
  std::vector<double> V(g.n_owned);
  for (std::size_t i = 0; i < g.n_owned; ++i)
    V[i] = (0.3 + 0.4 * geometry::unit_real(
                            geometry::splitmix64(static_cast<std::uint64_t>(g.gid[i]) + 7))) *
           g.void_volume[i];
  flow.set_water(V, true);
  transport::Loading L;
  L.mode = transport::Loading::Mode::FixedFlux;
  L.delta_p = 0.01;
  flow.set_loading(L);
}

} // namespace wetpack::test
