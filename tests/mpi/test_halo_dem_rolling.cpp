// MPI test (1, 2, 3 ranks): the DEM run of test_halo_dem_reproducible with rolling and
// twisting resistance on (rolling spring, μ_r = 0.2; twisting marshall) — growing radii, tangential
// and rolling springs, rebuilds with migration, so that rolling histories move between ranks in the
// migration records — gives bit-identical positions, velocities and spin on MPI_COMM_WORLD and in a
// serial copy on MPI_COMM_SELF; and the resistance changes the run (spins differ from rolling
// none).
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

using Grain = test::GrainState;

struct RollingOutcome {
  std::vector<Grain> final_state;
  std::int64_t rebuilds = 0, roll_histories = 0;
};

RollingOutcome simulate_rolling(MPI_Comm comm, RollingModel rolling, TwistingModel twisting) {
  const geometry::Box box{{5.0, 5.0, 12.0}};
  parallel::Decomposition decomp(comm, box, 1.2);
  InsertionParams ip;
  ip.n_grains = 300;
  ip.solid_fraction = 0.3;
  ip.seed = 9;
  Particles p;
  const InsertionResult ins = random_insertion(ip, decomp, p);
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const double a = std::sin(78.233 * p.id[i]) * 43758.5453, u = a - std::floor(a);
    p.v[i] = {0.5 * std::cos(6.2832 * u), 0.5 * std::sin(6.2832 * u), u - 0.5};
    p.omega[i] = {2.0 * u - 1.0, 1.0 - u, 0.5 * u};
  }
  DemParams dp;
  dp.global_damping = 0.05;
  dp.contact.restitution = 0.6;
  dp.contact.rolling = rolling;
  dp.contact.rolling_friction = 0.2;
  dp.contact.twisting = twisting;
  DemSolver solver(box, decomp, dp);
  double s = ins.radius_scale;
  solver.set_radius_scale(s);
  solver.setup(p);
  for (int k = 0; k < 400; ++k) {
    s *= 1.0004;
    solver.set_radius_scale(s);
    solver.step(p);
  }
  solver.store_springs(p);
  RollingOutcome out;
  out.final_state = test::gather_grains(comm, p);
  out.rebuilds = solver.n_rebuilds();
  std::int64_t local = 0;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    local += static_cast<std::int64_t>(p.rolls[i].size());
  MPI_Allreduce(&local, &out.roll_histories, 1, MPI_INT64_T, MPI_SUM, comm);
  return out;
}

} // namespace

TEST_CASE("A DEM run with rolling and twisting resistance is bit-identical on 1, 2, 3 ranks",
          "[mpi][halo][dem][rolling]") {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  const RollingOutcome par =
      simulate_rolling(MPI_COMM_WORLD, RollingModel::spring, TwistingModel::marshall);
  CHECK(par.final_state.size() == 300);
  CHECK(par.rebuilds > 3);
  CHECK(par.roll_histories > 300); // both sides of > 150 touching pairs
  if (rank == 0) {
    const RollingOutcome ser =
        simulate_rolling(MPI_COMM_SELF, RollingModel::spring, TwistingModel::marshall);
    const RollingOutcome off =
        simulate_rolling(MPI_COMM_SELF, RollingModel::none, TwistingModel::none);
    INFO("rebuilds " << par.rebuilds << ", rolling histories " << par.roll_histories);
    CHECK(test::bit_identical(par.final_state, ser.final_state));
    CHECK(par.rebuilds == ser.rebuilds);
    CHECK(par.roll_histories == ser.roll_histories);
    CHECK(off.roll_histories == 0);
    CHECK(!test::bit_identical(ser.final_state, off.final_state));
  }
}
