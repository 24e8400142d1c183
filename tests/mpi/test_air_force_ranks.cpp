// MPI test (1, 2, 3 ranks): the face-based air force (-mech_air_force faces,
// mech::face_air_forces) of every grain is the same whatever the rank count. Each cell's Δu
// comes from its owner's evaluation and reaches the ranks that hold it as a ghost by an
// exchange; before 25 Dec a ghost's Δu was recomputed from the graph's void volumes, which are
// held for the owned cells only, so on more than one rank the grains next to a rank boundary
// read past that array.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "support/rank_compare.hpp"
#include "support/slab_lattice.hpp"
#include "wetpack/mech/coupling.hpp"

using namespace wetpack;

namespace {

/// Water of every cell from its grain id alone (S in [0.955, 0.99), above S_rc = 0.95), so the
/// distributed and the one-rank samples hold the same water.
std::vector<double> water_by_id(const geometry::CellGraph& g) {
  std::vector<double> V(g.n_owned);
  for (std::size_t i = 0; i < g.n_owned; ++i)
    V[i] = (0.955 + 0.035 * geometry::unit_real(
                                geometry::splitmix64(static_cast<std::uint64_t>(g.gid[i]) + 3))) *
           g.void_volume[i];
  return V;
}

/// Forces by grain id of `comm`'s sample, gathered on its rank 0 (empty elsewhere).
std::map<std::int64_t, Vec3> forces_by_id(MPI_Comm comm) {
  const auto g = test::tessellate_lattice(comm, test::lattice_box(), 0.0);
  water::WaterParams wp;
  wp.s_rc = 0.95;
  transport::FlowProblem flow(comm, g, wp, transport::TransportParams{});
  flow.set_water(water_by_id(*g), true);
  const std::vector<Vec3> F = mech::face_air_forces(flow);
  std::vector<double> mine;
  for (std::size_t i = 0; i < g->n_owned; ++i)
    mine.insert(mine.end(), {static_cast<double>(g->gid[i]), F[i].x, F[i].y, F[i].z});
  const std::vector<double> all = test::gather_to_root(comm, mine);
  std::map<std::int64_t, Vec3> out;
  for (std::size_t k = 0; k + 3 < all.size(); k += 4)
    out[static_cast<std::int64_t>(all[k])] = {all[k + 1], all[k + 2], all[k + 3]};
  return out;
}

} // namespace

TEST_CASE("face air forces agree across rank counts", "[mpi][mech][air]") {
  const std::map<std::int64_t, Vec3> dist = forces_by_id(PETSC_COMM_WORLD);
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  if (rank != 0)
    return; // rank 0 holds the gathered forces and computes the one-rank reference
  const std::map<std::int64_t, Vec3> one = forces_by_id(PETSC_COMM_SELF);
  REQUIRE(dist.size() == static_cast<std::size_t>(test::NX * test::NY * test::NZ));
  REQUIRE(one.size() == dist.size());
  double largest = 0.0, worst = 0.0;
  for (const auto& [id, F] : one) {
    largest = std::max(largest, norm(F));
    worst = std::max(worst, norm(dist.at(id) - F));
  }
  CHECK(largest > 1e-3); // pressure differences across faces push the grains
  CHECK(worst <= 1e-12 * largest);
}
