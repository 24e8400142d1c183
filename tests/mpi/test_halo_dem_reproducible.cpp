// MPI test (1, 2, 3 ranks): random insertion and a short DEM run of 300 grains — growing
// radii, Hertz + Tsuji damping + tangential springs with Coulomb friction, global damping,
// rebuilds with migration — give bit-identical positions, velocities, spin and reproducible
// diagnostics on MPI_COMM_WORLD and in a serial copy run by rank 0 on MPI_COMM_SELF.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "support/grain_gather.hpp"
#include "wetpack/dem/dem_solver.hpp"
#include "wetpack/dem/insertion.hpp"

using namespace wetpack;
using namespace wetpack::dem;

namespace {

using State = test::GrainState;

struct Outcome {
  std::vector<State> inserted, final_state;
  DemStats stats;
  std::int64_t rebuilds = 0;
};

Outcome simulate(MPI_Comm comm) {
  const geometry::Box box{{5.0, 5.0, 12.0}};
  parallel::Decomposition decomp(comm, box, 1.2);
  InsertionParams ip;
  ip.n_grains = 300;
  ip.solid_fraction = 0.3;
  ip.seed = 9;
  Particles p;
  const InsertionResult ins = random_insertion(ip, decomp, p);
  Outcome out;
  out.inserted = test::gather_grains(comm, p);
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const double a = std::sin(78.233 * p.id[i]) * 43758.5453, u = a - std::floor(a);
    p.v[i] = {0.5 * std::cos(6.2832 * u), 0.5 * std::sin(6.2832 * u), u - 0.5};
  }
  DemParams dp;
  dp.global_damping = 0.05;
  dp.contact.restitution = 0.6;
  DemSolver solver(box, decomp, dp);
  double s = ins.radius_scale;
  solver.set_radius_scale(s);
  solver.setup(p);
  for (int k = 0; k < 400; ++k) {
    s *= 1.0004; // ≈ 17 % growth: dense, frictional contacts by the end
    solver.set_radius_scale(s);
    solver.step(p);
  }
  out.final_state = test::gather_grains(comm, p);
  out.stats = solver.stats(p);
  out.rebuilds = solver.n_rebuilds();
  return out;
}

} // namespace

TEST_CASE("A DEM run is bit-identical on 1, 2 and 3 ranks", "[mpi][halo][dem]") {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const Outcome par = simulate(MPI_COMM_WORLD);
  CHECK(par.inserted.size() == 300);
  CHECK(par.final_state.size() == 300);
  CHECK(par.rebuilds > 3);
  CHECK(par.stats.n_contacts > 300);
  if (rank == 0) {
    const Outcome ser = simulate(MPI_COMM_SELF);
    INFO("ranks " << size << ": contacts " << par.stats.n_contacts << ", rebuilds " << par.rebuilds
                  << ", KE " << par.stats.kinetic_energy);
    CHECK(test::bit_identical(par.inserted, ser.inserted));
    CHECK(test::bit_identical(par.final_state, ser.final_state));
    CHECK(par.rebuilds == ser.rebuilds);
    CHECK(par.stats.n_contacts == ser.stats.n_contacts);
    CHECK(par.stats.kinetic_energy == ser.stats.kinetic_energy); // reproducible sum: exact
    CHECK(par.stats.elastic_energy == ser.stats.elastic_energy);
    CHECK(par.stats.max_overlap == ser.stats.max_overlap);
  }
}
