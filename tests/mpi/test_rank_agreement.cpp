// Agreement across rank counts (run at 1, 2 and 3 ranks): for a given packing, the distributed
// tessellation gives the same cells and faces as a serial one (bit for bit), and with a fixed
// Δt sequence the distributed implicit transport gives the same water field (to 1e-10).
// The serial references run on rank 0 with MPI_COMM_SELF (gathering is allowed in tests).
// The rank grid is the automatic one (z slabs for this column); test_grid_decomposition
// tries every grid.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "support/rank_compare.hpp"

using namespace wetpack;

namespace {

constexpr test::Lattice column{5, 5, 14, 1.06};
constexpr double HALO = 4.4;

} // namespace

TEST_CASE("ranks: distributed tessellation equals the serial one", "[mpi][ranks]") {
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  const auto g = test::tessellate_lattice(PETSC_COMM_WORLD, column, HALO);
  const auto parallel = test::gather_cells(PETSC_COMM_WORLD, g);
  if (rank != 0)
    return;
  const auto serial =
      test::gather_cells(MPI_COMM_SELF, test::tessellate_lattice(MPI_COMM_SELF, column, HALO));
  REQUIRE(parallel.size() == static_cast<std::size_t>(column.nx * column.ny * column.nz));
  REQUIRE(serial.size() == parallel.size());
  const test::CellDifference d = test::compare_cells(parallel, serial);
  CHECK(d.face_mismatch == 0);
  CHECK(d.volume == 0.0); // bit for bit (5e-15 apart before the cut order was fixed)
  CHECK(d.area == 0.0);
}

TEST_CASE("ranks: fixed-dt implicit transport gives the same water field", "[mpi][ranks]") {
  const test::TightSolverOptions tight;
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  const auto g = test::tessellate_lattice(PETSC_COMM_WORLD, column, HALO);
  const auto parallel = test::run_transport(PETSC_COMM_WORLD, g);
  if (rank != 0)
    return;
  const auto serial_graph = test::tessellate_lattice(MPI_COMM_SELF, column, HALO);
  const auto serial = test::run_transport(MPI_COMM_SELF, serial_graph);
  REQUIRE(serial.size() == parallel.size());
  double worst = 0.0, vmax = 0.0, moved = 0.0;
  for (const auto& [id, v] : serial) {
    worst = std::max(worst, std::abs(parallel.at(id) - v));
    vmax = std::max(vmax, std::abs(v));
  }
  // The field must have changed for the comparison to mean something.
  for (std::size_t i = 0; i < serial_graph.n_owned; ++i) {
    const auto id = serial_graph.gid[i];
    moved = std::max(
        moved, std::abs(serial.at(id) - test::initial_water(id, serial_graph.void_volume[i])));
  }
  CHECK(moved > 1e-3 * vmax);
  INFO("max |dV| = " << worst << " of max V " << vmax);
  CHECK(worst < 1e-10 * vmax);
}
