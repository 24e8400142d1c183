// Verification: without damping and friction the velocity-Verlet DEM conserves the total
// energy (kinetic + Hertz elastic (8/15) E* √R* δ^{5/2}) of a periodic granular gas; the
// relative drift over 10⁴ steps stays below 1e-4 (symplectic integrator, conservative forces).
#include <catch2/catch.hpp>
#include <mpi.h>

#include <cmath>

#include "wetpack/dem/dem_solver.hpp"
#include "wetpack/dem/insertion.hpp"

using namespace wetpack;
using namespace wetpack::dem;

TEST_CASE("Energy is conserved in an undamped frictionless periodic gas", "[dem][verification]") {
  const geometry::Box box{{6.0, 6.0, 7.0}};
  parallel::Decomposition decomp(MPI_COMM_SELF, box, 1.5);
  InsertionParams ip;
  ip.n_grains = 150;
  ip.solid_fraction = 0.3;
  ip.seed = 42;
  Particles p;
  const InsertionResult ins = random_insertion(ip, decomp, p);
  REQUIRE(p.n_owned == 150);
  // Grains as inserted (no overlap); deterministic pseudo-random velocities of order 0.3.
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    p.radius[i] *= ins.radius_scale;
    const double a = std::sin(12.9898 * p.id[i]) * 43758.5453;
    const double u = a - std::floor(a);
    p.v[i] = {0.3 * std::cos(6.283 * u), 0.3 * std::sin(6.283 * u), 0.3 * (u - 0.5)};
    p.omega[i] = {u, -u, 0.5};
  }
  DemParams dp;
  dp.contact.tangential = TangentialModel::none;
  dp.contact.damping = DampingModel::none;
  dp.dt_safety = 0.02;
  DemSolver solver(box, decomp, dp);
  solver.setup(p);
  const DemStats s0 = solver.stats(p);
  const double e0 = s0.kinetic_energy + s0.elastic_energy;
  double max_drift = 0.0;
  std::int64_t contacts_seen = 0;
  for (int k = 0; k < 100; ++k) {
    solver.run(p, 100);
    const DemStats s = solver.stats(p);
    contacts_seen += s.n_contacts;
    max_drift = std::max(max_drift, std::abs(s.kinetic_energy + s.elastic_energy - e0) / e0);
  }
  INFO("dt = " << solver.dt() << ", rebuilds = " << solver.n_rebuilds());
  CHECK(solver.n_steps() == 10000);
  CHECK(contacts_seen > 100);     // the gas really collides
  CHECK(solver.n_rebuilds() > 5); // and the list is rebuilt on the way
  CHECK(max_drift < 1e-4);
}
