// MPI test (1, 2, 3 ranks): capillary bonds on grains (mech/coupling.hpp, dem::DemSolver
// bonds). Two grains joined by a bridge come to rest where the Hertz repulsion balances the
// Soulié attraction (closed form); a bridge pulled past its rupture distance pulls nothing; the
// bond forces are those of water::soulie_force, bit for bit; the Love–Weber bond sum is −F ℓ;
// and a periodic sample with bonds, contacts and damping keeps its linear momentum.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "wetpack/dem/dem_solver.hpp"
#include "wetpack/dem/insertion.hpp"
#include "wetpack/mech/coupling.hpp"
#include "wetpack/water/bridge_rules.hpp"
#include "wetpack/water/capillary_force.hpp"

using namespace wetpack;
using namespace wetpack::dem;

namespace {

constexpr double kR = 0.5, kV = 0.01, kTheta = 0.3, kGamma = 0.01;

water::WaterParams bridge_params() {
  water::WaterParams wp;
  wp.gamma = kGamma;
  return wp; // Soulié law, paper rupture rule
}

/// Two grains of radius kR on the z axis of a 4 × 4 × 12 box, centred about z = 6 (the slab
/// face at 2 ranks), `gap` apart, each holding the bond to the other. Rank 0 inserts them;
/// setup() migrates them to their owners.
Particles two_grains(MPI_Comm comm, double gap) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  Particles p;
  if (rank == 0) {
    const double m = 4.0 / 3.0 * std::numbers::pi * kR * kR * kR;
    const double z0 = 6.0 - 0.5 * (2 * kR + gap) + 0.01;
    p.push_back(0, {2.0, 2.0, z0}, {}, {}, kR, m);
    p.push_back(1, {2.0, 2.0, z0 + 2 * kR + gap}, {}, {}, kR, m);
    p.bonds[0] = {{1, kV, kTheta}};
    p.bonds[1] = {{0, kV, kTheta}};
    p.n_owned = 2;
  }
  return p;
}

/// Centre distance of grains 0 and 1 and the force on grain 0 (all ranks agree).
struct PairState {
  double distance = 0.0;
  Vec3 force0{};
};

PairState pair_state(MPI_Comm comm, const Particles& p) {
  double local[7] = {0, 0, 0, 0, 0, 0, 0}, global[7];
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const double s = p.id[i] == 0 ? -1.0 : 1.0;
    for (int c = 0; c < 3; ++c)
      local[c] += s * p.x[i][c];
    if (p.id[i] == 0)
      for (int c = 0; c < 3; ++c)
        local[3 + c] = p.force[i][c];
  }
  MPI_Allreduce(local, global, 7, MPI_DOUBLE, MPI_SUM, comm);
  PairState st;
  st.distance = std::sqrt(global[0] * global[0] + global[1] * global[1] + global[2] * global[2]);
  st.force0 = {global[3], global[4], global[5]};
  return st;
}

} // namespace

TEST_CASE("Two bridged grains rest where Hertz balances the capillary force", "[mpi][mech]") {
  const geometry::Box box{{4.0, 4.0, 12.0}};
  parallel::Decomposition decomp(MPI_COMM_WORLD, box, 1.5);
  Particles p = two_grains(MPI_COMM_WORLD, 0.05);
  DemParams dp;
  dp.global_damping = 0.3;
  DemSolver solver(box, decomp, dp);
  solver.setup(p);
  const water::WaterParams wp = bridge_params();
  const double reach = mech::bridge_reach(wp, kV, kTheta, kR, kR);
  solver.set_bonds(p, mech::bridge_bond_law(wp), reach, true);
  int steps = 0;
  for (; steps < 200000; steps += 100) {
    solver.run(p, 100);
    if (solver.kinetic_energy(p) < 1e-26)
      break;
  }
  INFO("steps " << steps);
  REQUIRE(steps < 200000);
  // At rest the grains overlap, so D = 0 in Soulié's law: F0 = π γ R (c + e^b), and Hertz
  // (4/3) E* √R* δ^{3/2} = F0 gives δ* in closed form.
  const double F0 = water::soulie_force(kR, kR, 0.0, kV, kGamma, kTheta).F;
  const double e_star = pair_modulus(1000.0, 1000.0), r_star = reduced_radius(kR, kR);
  const double delta_star = std::pow(3.0 * F0 / (4.0 * e_star * std::sqrt(r_star)), 2.0 / 3.0);
  const PairState st = pair_state(MPI_COMM_WORLD, p);
  const double delta = 2 * kR - st.distance;
  INFO("delta " << delta << " closed form " << delta_star);
  CHECK(std::abs(delta - delta_star) < 1e-6 * delta_star);
}

TEST_CASE("A bond pulls with Soulie's force up to its rupture distance, then nothing",
          "[mpi][mech]") {
  const geometry::Box box{{4.0, 4.0, 12.0}};
  const water::WaterParams wp = bridge_params();
  const double reach = mech::bridge_reach(wp, kV, kTheta, kR, kR);
  REQUIRE(reach == water::rupture_distance(water::RuptureRule::Paper, kV, kTheta));
  for (const double factor : {0.5, 0.999, 1.001, 1.5}) {
    parallel::Decomposition decomp(MPI_COMM_WORLD, box, 1.5);
    const double gap = factor * reach;
    Particles p = two_grains(MPI_COMM_WORLD, gap);
    DemParams dp;
    DemSolver solver(box, decomp, dp);
    solver.setup(p);
    solver.set_bonds(p, mech::bridge_bond_law(wp), reach, false);
    const PairState st = pair_state(MPI_COMM_WORLD, p);
    const double actual_gap = st.distance - 2 * kR;
    const double expected =
        factor < 1.0 ? water::soulie_force(kR, kR, actual_gap, kV, kGamma, kTheta).F : 0.0;
    INFO("gap factor " << factor);
    CHECK(st.force0.x == 0.0);
    CHECK(st.force0.y == 0.0);
    CHECK(st.force0.z == expected); // towards grain 1 (+z), the same bits as the water law
    // Love–Weber bond sum, compression positive: −F ℓ along zz, nothing else.
    const PairStressSums sums = solver.pair_stress_sums(p);
    CHECK(sums.bonds[8] == Approx(-expected * st.distance).epsilon(1e-12).margin(1e-300));
    CHECK(sums.bonds[0] == 0.0);
    CHECK(sums.contact[8] == 0.0);
  }
}

TEST_CASE("Linear momentum of a periodic sample with bonds is conserved", "[mpi][mech]") {
  const geometry::Box box{{5.0, 5.0, 12.0}};
  parallel::Decomposition decomp(MPI_COMM_WORLD, box, 1.5);
  InsertionParams ip;
  ip.n_grains = 250;
  ip.solid_fraction = 0.35;
  ip.seed = 4;
  Particles p;
  const InsertionResult ins = random_insertion(ip, decomp, p);
  // Every rank sees every grain (small sample) so both grains of a pair agree on their bond.
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  std::vector<double> mine;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    mine.insert(mine.end(), {static_cast<double>(p.id[i]), p.x[i].x, p.x[i].y, p.x[i].z,
                             p.radius[i] * ins.radius_scale});
  int n = static_cast<int>(mine.size());
  std::vector<int> counts(size), displs(size, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  for (int k = 1; k < size; ++k)
    displs[k] = displs[k - 1] + counts[k - 1];
  std::vector<double> all(displs[size - 1] + counts[size - 1]);
  MPI_Allgatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE,
                 MPI_COMM_WORLD);
  const std::size_t n_all = all.size() / 5;
  std::size_t local_bonds = 0;
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const double a = std::sin(12.9898 * p.id[i]) * 43758.5453, u = a - std::floor(a);
    p.v[i] = {0.3 * std::cos(6.2832 * u), 0.3 * std::sin(6.2832 * u), 0.6 * (u - 0.5)};
    for (std::size_t k = 0; k < n_all; ++k) {
      const auto other = static_cast<std::int64_t>(all[5 * k]);
      if (other == p.id[i])
        continue;
      const Vec3 d =
          box.minimum_image(Vec3{all[5 * k + 1], all[5 * k + 2], all[5 * k + 3]} - p.x[i]);
      const double gap = std::sqrt(dot(d, d)) - p.radius[i] * ins.radius_scale - all[5 * k + 4];
      if (gap < 0.15)
        p.bonds[i].push_back({other, 0.004 + 0.002 * ((p.id[i] + other) % 3), 0.2});
    }
    std::sort(p.bonds[i].begin(), p.bonds[i].end(),
              [](const GrainBond& x, const GrainBond& y) { return x.other_id < y.other_id; });
    local_bonds += p.bonds[i].size();
  }
  DemParams dp; // viscous contact damping and springs: pairwise, so momentum is kept
  DemSolver solver(box, decomp, dp);
  solver.set_radius_scale(ins.radius_scale);
  solver.setup(p);
  const water::WaterParams wp = bridge_params();
  solver.set_bonds(p, mech::bridge_bond_law(wp), 0.5, true);
  auto momentum = [&](double out[4]) {
    double local[4] = {0, 0, 0, 0};
    for (std::size_t i = 0; i < p.n_owned; ++i) {
      for (int c = 0; c < 3; ++c)
        local[c] += p.mass[i] * p.v[i][c];
      local[3] += p.mass[i] * std::sqrt(dot(p.v[i], p.v[i]));
    }
    MPI_Allreduce(local, out, 4, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  };
  double before[4], after[4];
  momentum(before);
  double pulling = 0.0;
  for (int k = 0; k < 300; ++k) {
    solver.step(p);
    for (double f : solver.bond_forces())
      pulling += f > 0.0;
  }
  momentum(after);
  MPI_Allreduce(MPI_IN_PLACE, &pulling, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  long long bonds = static_cast<long long>(local_bonds);
  MPI_Allreduce(MPI_IN_PLACE, &bonds, 1, MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  CHECK(bonds > 200);
  CHECK(pulling > 1000); // the bonds really pulled during the run
  for (int c = 0; c < 3; ++c) {
    INFO("component " << c << ": " << before[c] << " -> " << after[c]);
    CHECK(std::abs(after[c] - before[c]) < 1e-12 * before[3]);
  }
}

TEST_CASE("Setting the bonds again holds the contact springs; a step advances them",
          "[mpi][mech]") {
  // Grain 1 slides along x over grain 0 (they overlap): the setup's evaluation starts the
  // tangential spring at dt v_t. Re-setting the bonds (what the dynamic coupling does before
  // each hydraulic step's DEM steps) re-evaluates the forces at the same positions, so the
  // spring must stay as it is; before 25 Dec each call added another dt v_t.
  const geometry::Box box{{4.0, 4.0, 12.0}};
  parallel::Decomposition decomp(MPI_COMM_WORLD, box, 1.5);
  Particles p = two_grains(MPI_COMM_WORLD, -0.01);
  for (std::size_t i = 0; i < p.n_owned; ++i)
    if (p.id[i] == 1)
      p.v[i] = {0.01, 0.0, 0.0};
  DemParams dp;
  DemSolver solver(box, decomp, dp);
  solver.setup(p);
  const auto longest_spring = [&] {
    solver.store_springs(p);
    double local = 0.0, global = 0.0;
    for (std::size_t i = 0; i < p.n_owned; ++i)
      for (const ContactSpring& s : p.springs[i])
        local = std::max(local, std::sqrt(dot(s.spring, s.spring)));
    MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    return global;
  };
  const double started = longest_spring();
  REQUIRE(started > 0.0);
  const water::WaterParams wp = bridge_params();
  const double reach = mech::bridge_reach(wp, kV, kTheta, kR, kR);
  solver.set_bonds(p, mech::bridge_bond_law(wp), reach, true);
  solver.set_bonds(p, mech::bridge_bond_law(wp), reach, true);
  CHECK(longest_spring() == started);
  solver.run(p, 1);
  CHECK(longest_spring() > started);
}
