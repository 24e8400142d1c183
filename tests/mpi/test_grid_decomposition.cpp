// The 3-D rank grid (run at 1, 2, 3 and 4 ranks): on a cubic box and on a wide, short box
// (one rank along z, so the ranks' own periodic z images meet x and y neighbours at edges and
// corners), every rank grid that fits tessellates as one rank does bit for bit (the cells are
// cut in a rank-independent order, src/geometry/tessellation.cpp), the grid
// split along most directions gives the same fixed-Δt water field (to 1e-10), and a DEM run on
// every grid is bit-identical to a serial one.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "support/grain_gather.hpp"
#include "support/rank_compare.hpp"
#include "wetpack/dem/dem_solver.hpp"
#include "wetpack/dem/insertion.hpp"
#include "wetpack/mech/coupling.hpp"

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
  if (size == 1)
    return; // one rank has one grid, the serial one itself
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
      CHECK(d.volume == 0.0); // bit for bit (5e-15 apart before the cut order was fixed)
      CHECK(d.area == 0.0);
    }
  }
}

TEST_CASE("grid: fixed-dt transport on the most split rank grid equals the serial one",
          "[mpi][grid]") {
  int size = 1;
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  if (size == 1)
    return; // one rank has one grid, the serial one itself
  const test::TightSolverOptions tight;
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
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
  // Flavours: plain growth; capillary bonds; bonds with the owners kept between rebuilds (the
  // coupled mechanics' mode: grains that leave their subdomain stay with their rank).
  enum class Flavour { growth, bonds, kept_owners };
  auto simulate = [&](MPI_Comm comm, parallel::RankGrid grid, Flavour flavour) {
    const bool bonded = flavour != Flavour::growth;
    parallel::Decomposition decomp(comm, box, 1.2, grid);
    dem::InsertionParams ip;
    ip.n_grains = 250;
    ip.solid_fraction = 0.3;
    ip.seed = 21;
    dem::Particles p;
    const dem::InsertionResult ins = dem::random_insertion(ip, decomp, p);
    for (std::size_t i = 0; i < p.n_owned; ++i) {
      const double a = std::sin(78.233 * p.id[i]) * 43758.5453, u = a - std::floor(a);
      // Kept owners: slower, so that a grain stays within the halo's slack of its subdomain
      // (the mechanics re-tessellates long before), yet some leave it.
      const double c = flavour == Flavour::kept_owners ? 0.2 : 1.0;
      p.v[i] = {c * 0.5 * std::cos(6.2832 * u), c * 0.5 * std::sin(6.2832 * u), c * (u - 0.5)};
    }
    dem::DemParams dp;
    dp.global_damping = 0.05;
    dp.contact.restitution = 0.6;
    dem::DemSolver solver(box, decomp, dp);
    double s = ins.radius_scale;
    solver.set_radius_scale(s);
    solver.set_keep_owners(flavour == Flavour::kept_owners);
    solver.setup(p);
    std::vector<std::int64_t> owned_at_start(p.id.begin(), p.id.begin() + p.n_owned);
    if (bonded) {
      // Capillary bonds between the grains closer than 0.15 (each grain holds its own), as
      // the coupled mechanics sets them from the bridges.
      const auto all = test::gather_grains(comm, p);
      for (std::size_t i = 0; i < p.n_owned; ++i) {
        for (const auto& g : all) {
          const Vec3 d = box.minimum_image(g.x - p.x[i]);
          if (g.id != p.id[i] && std::sqrt(dot(d, d)) < 2.0 * 0.5 * s + 0.15)
            p.bonds[i].push_back({g.id, 0.004 + 0.002 * ((p.id[i] + g.id) % 3), 0.2});
        }
      }
      water::WaterParams wp;
      wp.gamma = 0.01;
      solver.set_bonds(p, mech::bridge_bond_law(wp), 0.5, true);
    }
    for (int k = 0; k < 300; ++k) {
      if (!bonded)
        s *= 1.0005;
      solver.set_radius_scale(s);
      solver.step(p);
    }
    // Kept owners: the same ids on each rank as after set-up, though grains moved across faces.
    const bool kept =
        std::vector<std::int64_t>(p.id.begin(), p.id.begin() + p.n_owned) == owned_at_start;
    CHECK((flavour != Flavour::kept_owners || kept));
    long long outside = 0; // grains whose centre is now in another rank's subdomain
    for (std::size_t i = 0; i < p.n_owned; ++i)
      outside += decomp.owner_of(p.x[i]) != decomp.rank();
    MPI_Allreduce(MPI_IN_PLACE, &outside, 1, MPI_LONG_LONG, MPI_SUM, comm);
    if (flavour == Flavour::kept_owners && decomp.size() > 1)
      CHECK(outside > 0); // the case tests something: grains did leave their subdomains
    return std::pair{test::gather_grains(comm, p), solver.n_rebuilds()};
  };
  for (const Flavour flavour : {Flavour::growth, Flavour::bonds, Flavour::kept_owners}) {
    std::pair<std::vector<test::GrainState>, std::int64_t> serial;
    if (rank == 0)
      serial = simulate(MPI_COMM_SELF, {}, flavour);
    const auto grids = parallel::valid_grids(size, box, 1.2);
    REQUIRE(!grids.empty());
    for (const parallel::RankGrid& grid : grids) {
      // Kept owners need subdomains wider than the DEM range plus twice the slack (the largest
      // distance a kept grain strays outside): grids of 3-wide subdomains here.
      if (flavour == Flavour::kept_owners && *std::max_element(grid.n.begin(), grid.n.end()) > 2)
        continue;
      const auto par = simulate(MPI_COMM_WORLD, grid, flavour);
      CHECK(par.first.size() == 250);
      if (rank != 0)
        continue;
      INFO("grid " << grid.str() << ", flavour " << static_cast<int>(flavour) << ", rebuilds "
                   << par.second);
      CHECK(par.second > (flavour == Flavour::growth ? 2 : 0));
      double worst = 0.0; // largest position difference [length]
      for (std::size_t k = 0; k < par.first.size() && k < serial.first.size(); ++k) {
        const Vec3 d = box.minimum_image(par.first[k].x - serial.first[k].x);
        worst = std::max(worst, std::sqrt(dot(d, d)));
      }
      INFO("largest position difference " << worst);
      if (flavour == Flavour::kept_owners && grid.n[2] > 1) {
        // A kept grain that crossed the periodic z cut is held at its unwrapped z by a rank at
        // the top or bottom of the grid (serially it is wrapped): equal up to rounding.
        CHECK(worst < 1e-10);
        continue;
      }
      CHECK(par.second == serial.second);
      CHECK(test::bit_identical(par.first, serial.first));
    }
  }
}
