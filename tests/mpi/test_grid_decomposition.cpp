// The 3-D rank grid (run at 1, 2, 3 and 4 ranks): on a cubic box and on a wide, short box
// (one rank along z, so the ranks' own periodic z images meet x and y neighbours at edges and
// corners), every rank grid that fits tessellates exactly as one rank does (to 1e-12), the grid
// split along most directions gives the same fixed-Δt water field (to 1e-10), and a DEM run on
// every grid is bit-identical to a serial one.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "support/grain_gather.hpp"
#include "support/rank_compare.hpp"
#include "support/scoped_options.hpp"
#include "wetpack/dem/dem_solver.hpp"
#include "wetpack/dem/insertion.hpp"

using namespace wetpack;

namespace {

constexpr double HALO = 2.4; // above the largest cell reach of these lattices (about 2)
constexpr test::Lattice cube{10, 10, 10, 1.06}, flat{16, 16, 4, 1.06};

/// Splits along x or y (what the slab decomposition could not do).
int split_directions(const parallel::RankGrid& g) {
  return (g.n[0] > 1) + (g.n[1] > 1);
}

} // namespace

TEST_CASE("grid: every rank grid tessellates as one rank does", "[mpi][grid]") {
  int rank = 0, size = 1;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  for (const test::Lattice& l : {cube, flat}) {
    const auto grids = parallel::valid_grids(size, l.box(), HALO);
    REQUIRE(!grids.empty());
    if (size > 1) // an x or y split is among them
      CHECK(std::any_of(grids.begin(), grids.end(),
                        [](const auto& g) { return split_directions(g) > 0; }));
    std::map<std::int64_t, test::CellRecord> serial;
    if (rank == 0)
      serial = test::gather_cells(MPI_COMM_SELF, test::tessellate_lattice(MPI_COMM_SELF, l, HALO));
    for (const parallel::RankGrid& grid : grids) {
      const auto parallel = test::gather_cells(
          PETSC_COMM_WORLD, test::tessellate_lattice(PETSC_COMM_WORLD, l, HALO, grid));
      if (rank != 0)
        continue;
      INFO("box " << l.nx << "x" << l.ny << "x" << l.nz << ", grid " << grid.str());
      REQUIRE(parallel.size() == static_cast<std::size_t>(l.nx * l.ny * l.nz));
      const test::CellDifference d = test::compare_cells(parallel, serial);
      CHECK(d.face_mismatch == 0);
      CHECK(d.volume < 1e-12);
      CHECK(d.area < 1e-12);
    }
  }
}

TEST_CASE("grid: fixed-dt transport on the most split rank grid equals the serial one",
          "[mpi][grid]") {
  test::ScopedOptions o{{"-flow_snes_rtol", "1e-13"},
                        {"-flow_snes_atol", "1e-16"},
                        {"-flow_ksp_rtol", "1e-14"},
                        {"-flow_snes_max_it", "100"}};
  int rank = 0, size = 1;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  for (const test::Lattice& l : {cube, flat}) {
    std::map<std::int64_t, double> serial;
    if (rank == 0)
      serial = test::run_transport(MPI_COMM_SELF, test::tessellate_lattice(MPI_COMM_SELF, l, HALO));
    // One grid per box (the transport is the costly part): the one split along most directions.
    const auto grids = parallel::valid_grids(size, l.box(), HALO);
    REQUIRE(!grids.empty());
    const parallel::RankGrid grid =
        *std::max_element(grids.begin(), grids.end(), [](const auto& a, const auto& b) {
          return split_directions(a) < split_directions(b);
        });
    {
      const auto parallel = test::run_transport(
          PETSC_COMM_WORLD, test::tessellate_lattice(PETSC_COMM_WORLD, l, HALO, grid));
      if (rank != 0)
        continue;
      REQUIRE(serial.size() == parallel.size());
      double worst = 0.0, vmax = 0.0;
      for (const auto& [id, v] : serial) {
        worst = std::max(worst, std::abs(parallel.at(id) - v));
        vmax = std::max(vmax, std::abs(v));
      }
      INFO("box " << l.nx << "x" << l.ny << "x" << l.nz << ", grid " << grid.str()
                  << ": max |dV| = " << worst << " of max V " << vmax);
      CHECK(worst < 1e-10 * vmax);
    }
  }
}

TEST_CASE("grid: a DEM run is bit-identical on every rank grid", "[mpi][grid][dem]") {
  // Insertion, growth into dense frictional contacts, rebuilds with migration across x, y and z
  // faces: positions, velocities and spins equal the serial run's bit for bit.
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const geometry::Box box{{6.0, 6.0, 6.0}};
  auto simulate = [&](MPI_Comm comm, parallel::RankGrid grid) {
    parallel::Decomposition decomp(comm, box, 1.2, grid);
    dem::InsertionParams ip;
    ip.n_grains = 250;
    ip.solid_fraction = 0.3;
    ip.seed = 21;
    dem::Particles p;
    const dem::InsertionResult ins = dem::random_insertion(ip, decomp, p);
    for (std::size_t i = 0; i < p.n_owned; ++i) {
      const double a = std::sin(78.233 * p.id[i]) * 43758.5453, u = a - std::floor(a);
      p.v[i] = {0.5 * std::cos(6.2832 * u), 0.5 * std::sin(6.2832 * u), u - 0.5};
    }
    dem::DemParams dp;
    dp.global_damping = 0.05;
    dp.contact.restitution = 0.6;
    dem::DemSolver solver(box, decomp, dp);
    double s = ins.radius_scale;
    solver.set_radius_scale(s);
    solver.setup(p);
    for (int k = 0; k < 300; ++k) {
      s *= 1.0005;
      solver.set_radius_scale(s);
      solver.step(p);
    }
    return std::pair{test::gather_grains(comm, p), solver.n_rebuilds()};
  };
  std::pair<std::vector<test::GrainState>, std::int64_t> serial;
  if (rank == 0)
    serial = simulate(MPI_COMM_SELF, {});
  const auto grids = parallel::valid_grids(size, box, 1.2);
  REQUIRE(!grids.empty());
  for (const parallel::RankGrid& grid : grids) {
    const auto par = simulate(MPI_COMM_WORLD, grid);
    CHECK(par.first.size() == 250);
    if (rank != 0)
      continue;
    INFO("grid " << grid.str() << ", rebuilds " << par.second);
    CHECK(par.second > 2);
    CHECK(par.second == serial.second);
    CHECK(test::bit_identical(par.first, serial.first));
  }
}
