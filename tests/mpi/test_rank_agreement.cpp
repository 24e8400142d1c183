// Agreement across rank counts (run at 1, 2 and 3 ranks): for a given packing, the distributed
// tessellation gives the same cells and faces as a serial one (to 1e-12), and with a fixed
// Δt sequence the distributed implicit transport gives the same water field (to 1e-10).
// The serial references run on rank 0 with MPI_COMM_SELF (gathering is allowed in tests).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "support/scoped_options.hpp"
#include "wetpack/dem/particles.hpp"
#include "wetpack/geometry/packing.hpp"
#include "wetpack/geometry/tessellation.hpp"
#include "wetpack/parallel/slab_decomposition.hpp"
#include "wetpack/transport/flow_problem.hpp"

using namespace wetpack;

namespace {

constexpr int NX = 5, NY = 5, NZ = 14;
constexpr double A = 1.06, HALO = 4.4;

/// Jittered lattice grains whose centres fall in the slab of `decomp` (deterministic by id).
dem::Particles lattice_slab(const parallel::SlabDecomposition& decomp) {
  dem::Particles p;
  const auto& box = decomp.box();
  for (int k = 0; k < NZ; ++k)
    for (int j = 0; j < NY; ++j)
      for (int i = 0; i < NX; ++i) {
        const std::int64_t id = (static_cast<std::int64_t>(k) * NY + j) * NX + i;
        std::uint64_t h = geometry::splitmix64(static_cast<std::uint64_t>(id) + 99);
        Vec3 x{(i + 0.5) * A, (j + 0.5) * A, (k + 0.5) * A};
        for (int d = 0; d < 3; ++d) {
          x[d] += 0.03 * (2.0 * geometry::unit_real(h) - 1.0);
          h = geometry::splitmix64(h);
        }
        x = box.wrap(x);
        const double r = 0.475 + 0.05 * geometry::unit_real(h);
        if (decomp.owner_of(x.z) == decomp.rank())
          p.push_back(id, x, {}, {}, r, 1.0);
      }
  p.n_owned = p.size();
  return p;
}

geometry::CellGraph tessellate_on(MPI_Comm comm, const geometry::Box& box) {
  parallel::SlabDecomposition decomp(comm, box, HALO);
  dem::Particles p = lattice_slab(decomp);
  decomp.migrate(p);
  decomp.build_ghosts(p, HALO);
  return geometry::tessellate(comm, p.view(), box, {decomp.z_lo(), decomp.z_hi(), HALO});
}

struct CellRecord {
  double volume, void_volume;
  std::vector<std::pair<std::int64_t, double>> faces; // (neighbour id, area)
};

/// Gathers every rank's flat double array on rank 0 (test-only), in rank order.
std::vector<double> gather_to_root(MPI_Comm comm, const std::vector<double>& flat) {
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

/// Gathers per-cell records by grain id to rank 0 (test-only all-gather).
std::map<std::int64_t, CellRecord> gather_cells(MPI_Comm comm, const geometry::CellGraph& g) {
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

std::map<std::int64_t, double> gather_water(MPI_Comm comm, const geometry::CellGraph& g, Vec V) {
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

std::map<std::int64_t, double> run_transport(MPI_Comm comm, const geometry::CellGraph& g) {
  water::WaterParams wp;
  transport::TransportParams tp;
  tp.rho_g = 1e-3;
  transport::FlowProblem flow(comm, g, wp, tp);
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
  for (int step = 0; step < 12; ++step) {
    if (step == 6) {
      L.phase = transport::Phase::Drainage; // half-way: both boundary sets and angle senses
      flow.set_loading(L);
    }
    auto r = flow.try_step(2.0);
    REQUIRE(r.converged);
    flow.accept();
  }
  return gather_water(comm, g, flow.water());
}

} // namespace

TEST_CASE("ranks: distributed tessellation equals the serial one", "[mpi][ranks]") {
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  geometry::Box box;
  box.length = {NX * A, NY * A, NZ * A};
  const auto g = tessellate_on(PETSC_COMM_WORLD, box);
  const auto parallel = gather_cells(PETSC_COMM_WORLD, g);
  if (rank != 0)
    return;
  const auto serial_graph = tessellate_on(MPI_COMM_SELF, box);
  const auto serial = gather_cells(MPI_COMM_SELF, serial_graph);
  REQUIRE(parallel.size() == static_cast<std::size_t>(NX * NY * NZ));
  REQUIRE(serial.size() == parallel.size());
  double worst_volume = 0.0, worst_area = 0.0;
  int face_mismatch = 0;
  for (const auto& [id, c] : serial) {
    const auto& p = parallel.at(id);
    worst_volume = std::max(worst_volume, std::abs(p.volume - c.volume) / c.volume);
    worst_volume = std::max(worst_volume, std::abs(p.void_volume - c.void_volume) / c.volume);
    if (p.faces.size() != c.faces.size()) {
      ++face_mismatch;
      continue;
    }
    for (std::size_t f = 0; f < c.faces.size(); ++f) {
      if (p.faces[f].first != c.faces[f].first)
        ++face_mismatch;
      worst_area = std::max(worst_area, std::abs(p.faces[f].second - c.faces[f].second) / c.volume);
    }
  }
  CHECK(face_mismatch == 0);
  CHECK(worst_volume < 1e-12);
  CHECK(worst_area < 1e-12);
}

TEST_CASE("ranks: fixed-dt implicit transport gives the same water field", "[mpi][ranks]") {
  // Tight tolerances so that the linear solver's rank-dependent preconditioner does not matter.
  test::ScopedOptions o{{"-flow_snes_rtol", "1e-13"},
                        {"-flow_snes_atol", "1e-16"},
                        {"-flow_ksp_rtol", "1e-14"},
                        {"-flow_snes_max_it", "100"}};
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  geometry::Box box;
  box.length = {NX * A, NY * A, NZ * A};
  const auto g = tessellate_on(PETSC_COMM_WORLD, box);
  const auto parallel = run_transport(PETSC_COMM_WORLD, g);
  if (rank != 0)
    return;
  const auto serial_graph = tessellate_on(MPI_COMM_SELF, box);
  const auto serial = run_transport(MPI_COMM_SELF, serial_graph);
  REQUIRE(serial.size() == parallel.size());
  double worst = 0.0, vmax = 0.0, moved = 0.0;
  for (const auto& [id, v] : serial) {
    worst = std::max(worst, std::abs(parallel.at(id) - v));
    vmax = std::max(vmax, std::abs(v));
  }
  // The field must have changed for the comparison to mean something.
  for (std::size_t i = 0; i < serial_graph.n_owned; ++i) {
    const auto id = serial_graph.gid[i];
    const double v0 = (0.3 + 0.4 * geometry::unit_real(
                                       geometry::splitmix64(static_cast<std::uint64_t>(id) + 7))) *
                      serial_graph.void_volume[i];
    moved = std::max(moved, std::abs(serial.at(id) - v0));
  }
  CHECK(moved > 1e-3 * vmax);
  INFO("max |dV| = " << worst << " of max V " << vmax);
  CHECK(worst < 1e-10 * vmax);
}
