// Verification of the authors' contact sub-models (CapDEM's `contact.cpp` and `config.cpp`)
// inside the DEM solver, each against the authors' own formula written out here (their
// normal law F_n = E a_c δ with a_c = √(R_eff δ), R_eff = 2R*; wetpack's Hertz law
// (4/3) E* √R* δ^{3/2} is the same for E = (4/3) E* / √2):
//   - rolling capdem: M = −E a_c³ dt ω_t on the first evaluation, limit c_r μ a_c F_n;
//   - twisting capdem: M = −E a_c³ dt ω_n, limit c_r a_c F_n (independent of μ);
//   - linear damping: the normal dashpot c v_n on a touching pair (never on the tangential
//     velocity), on a bond pulling at a gap, and once only on a touching bonded pair;
//   - velocity decay: a free grain's velocity and spin fall as (1 − γ dt)^n;
//   - a periodic cluster with all of them on keeps its linear momentum.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <cmath>
#include <random>

#include "wetpack/dem/dem_solver.hpp"

using namespace wetpack;
using namespace wetpack::dem;

namespace {

constexpr double kR = 0.5, kDist = 0.99; // δ = 0.01
const double kMass = 4.0 / 3.0 * M_PI * kR * kR * kR;

Particles two_grains(double dist, const Vec3& v0, const Vec3& w0) {
  Particles p;
  p.push_back(0, {2.5, 3.0, 3.0}, v0, w0, kR, kMass);
  p.push_back(1, {2.5 + dist, 3.0, 3.0}, {}, {}, kR, kMass);
  p.n_owned = 2;
  return p;
}

DemParams capdem_params() {
  DemParams dp;
  dp.dt = 1e-3;
  dp.contact.grain_modulus = 2121.32034; // the authors' E = 1000 in wetpack's Hertz law
  dp.contact.tangential = TangentialModel::none;
  dp.contact.damping = DampingModel::none;
  return dp;
}

/// The authors' E, a_c and elastic normal force at overlap δ of two grains of radius kR.
struct AuthorsContact {
  double e, a_c, f_n;
};
AuthorsContact authors_contact(const DemParams& dp, double delta) {
  const double e_star = pair_modulus(dp.contact.grain_modulus, dp.contact.grain_modulus);
  const double e = (4.0 / 3.0) * e_star / std::sqrt(2.0);
  const double r_eff = 2.0 * reduced_radius(kR, kR);
  const double a_c = std::sqrt(r_eff * delta);
  return {e, a_c, e * a_c * delta};
}

} // namespace

TEST_CASE("capdem rolling and twisting: the authors' stiffness E a_c^3 and their limits",
          "[dem][rolling][verification]") {
  const geometry::Box box{{6.0, 6.0, 6.0}};
  parallel::Decomposition decomp(MPI_COMM_SELF, box, 1.2);
  DemParams dp = capdem_params();
  const AuthorsContact ac = authors_contact(dp, 1.0 - kDist);
  REQUIRE(ac.e == Approx(1000.0).epsilon(1e-8));
  const double k = ac.e * ac.a_c * ac.a_c * ac.a_c;

  SECTION("rolling: elastic, then on c_r mu a_c F_n; the twist free") {
    dp.contact.rolling = RollingModel::capdem;
    Particles p = two_grains(kDist, {}, {0.7, 0.3, -0.5}); // n = +x: x is twist
    DemSolver solver(box, decomp, dp);
    solver.setup(p);
    REQUIRE(k * dp.dt * std::hypot(0.3, 0.5) < dp.contact.friction * ac.a_c * ac.f_n);
    CHECK(p.torque[0].x == Approx(0.0).margin(1e-18));
    CHECK(p.torque[0].y == Approx(-k * dp.dt * 0.3).epsilon(1e-9));
    CHECK(p.torque[0].z == Approx(k * dp.dt * 0.5).epsilon(1e-9));
    CHECK(p.torque[1].y == Approx(k * dp.dt * 0.3).epsilon(1e-9));
    for (const double c_r : {1.0, 0.4}) {
      dp.contact.roll_constant = c_r;
      Particles q = two_grains(kDist, {}, {0.0, 0.0, 1e4});
      DemSolver fast(box, decomp, dp);
      fast.setup(q);
      CHECK(norm(q.torque[0]) == Approx(c_r * dp.contact.friction * ac.a_c * ac.f_n).epsilon(1e-9));
      CHECK(q.torque[0].z < 0.0);
    }
  }
  SECTION("twisting: elastic, then on c_r a_c F_n whatever mu; the rolling free") {
    dp.contact.twisting = TwistingModel::capdem;
    Particles p = two_grains(kDist, {}, {0.4, 0.3, 0.0});
    DemSolver solver(box, decomp, dp);
    solver.setup(p);
    REQUIRE(k * dp.dt * 0.4 < ac.a_c * ac.f_n);
    CHECK(p.torque[0].x == Approx(-k * dp.dt * 0.4).epsilon(1e-9));
    CHECK(p.torque[0].y == 0.0);
    CHECK(p.torque[1].x == Approx(k * dp.dt * 0.4).epsilon(1e-9));
    for (const double mu : {0.5, 0.1}) {
      dp.contact.friction = mu;
      Particles q = two_grains(kDist, {}, {-1e4, 0.0, 0.0});
      DemSolver fast(box, decomp, dp);
      fast.setup(q);
      CHECK(q.torque[0].x == Approx(ac.a_c * ac.f_n).epsilon(1e-9));
    }
  }
}

TEST_CASE("linear damping: the dashpot c v_n on contacts and on bonds pulling at a gap",
          "[dem][verification]") {
  const geometry::Box box{{6.0, 6.0, 6.0}};
  parallel::Decomposition decomp(MPI_COMM_SELF, box, 1.2);
  DemParams dp = capdem_params();
  dp.contact.damping = DampingModel::linear;
  dp.contact.damping_coefficient = 0.1;
  const double c = dp.contact.damping_coefficient;
  const ContactModel m = make_contact_model(dp.contact);
  const double f_h = hertz_normal(m.pair_modulus, reduced_radius(kR, kR), 1.0 - kDist).force;
  // A constant bond force F0 up to a gap of 0.1.
  constexpr double kF0 = 0.02;
  const BondLaw law{[](const GrainBond&, double, double) { return BondCoefficients{}; },
                    [](const BondCoefficients&, double gap) { return gap < 0.1 ? kF0 : 0.0; }};
  auto bond = [](Particles& p) {
    p.bonds[0] = {{1, 0.0, 0.0}};
    p.bonds[1] = {{0, 0.0, 0.0}};
  };

  for (const int width : {1, DemSolver::max_vector_width()}) {
    // Grain 0 approaches grain 1 at 0.3 and slides sideways at 0.2 (tangential springs off).
    Particles p = two_grains(kDist, {0.3, 0.2, 0.0}, {});
    DemSolver solver(box, decomp, dp);
    solver.set_vector_width(width);
    solver.setup(p);
    CHECK(p.force[0].x == Approx(-(f_h + c * 0.3)).epsilon(1e-12));
    CHECK(p.force[0].y == 0.0); // nothing on the sliding
    CHECK(p.force[1].x == Approx(f_h + c * 0.3).epsilon(1e-12));
  }
  {
    // A bond at gap 0.05, grain 0 moving away at 0.4: attraction F0 plus the dashpot.
    Particles p = two_grains(1.05, {-0.4, 0.0, 0.0}, {});
    bond(p);
    DemSolver solver(box, decomp, dp);
    solver.setup(p);
    solver.set_bonds(p, law, 0.1, false);
    CHECK(p.force[0].x == Approx(kF0 + c * 0.4).epsilon(1e-12));
    CHECK(p.force[1].x == Approx(-(kF0 + c * 0.4)).epsilon(1e-12));
    // Past the bond's range it pulls nothing, and the dashpot is gone with it.
    Particles q = two_grains(1.2, {-0.4, 0.0, 0.0}, {});
    bond(q);
    DemSolver far(box, decomp, dp);
    far.setup(q);
    far.set_bonds(q, law, 0.1, false);
    CHECK(q.force[0].x == 0.0);
  }
  {
    // A touching bonded pair is damped once (the contact's dashpot), not twice.
    Particles p = two_grains(kDist, {0.3, 0.0, 0.0}, {});
    bond(p);
    DemSolver solver(box, decomp, dp);
    solver.setup(p);
    solver.set_bonds(p, law, 0.1, false);
    CHECK(p.force[0].x == Approx(-(f_h + c * 0.3) + kF0).epsilon(1e-12));
  }
}

TEST_CASE("velocity decay: a free grain slows as (1 - gamma dt)^n", "[dem][verification]") {
  const geometry::Box box{{6.0, 6.0, 6.0}};
  parallel::Decomposition decomp(MPI_COMM_SELF, box, 1.2);
  DemParams dp = capdem_params();
  dp.velocity_decay = 1.0;
  Particles p;
  p.push_back(0, {3.0, 3.0, 3.0}, {0.2, -0.1, 0.05}, {1.0, 0.0, -2.0}, kR, kMass);
  p.n_owned = 1;
  DemSolver solver(box, decomp, dp);
  solver.setup(p);
  const int n = 500;
  solver.run(p, n);
  const double f = std::pow(1.0 - dp.velocity_decay * dp.dt, n);
  CHECK(p.v[0].x == Approx(0.2 * f).epsilon(1e-12));
  CHECK(p.v[0].y == Approx(-0.1 * f).epsilon(1e-12));
  CHECK(p.omega[0].z == Approx(-2.0 * f).epsilon(1e-12));
  // x advanced by dt Σ v_k with v_k = v0 (1 − γ dt)^k, k = 0 … n−1 (geometric sum).
  const double q = 1.0 - dp.velocity_decay * dp.dt;
  CHECK(p.x[0].x == Approx(3.0 + dp.dt * 0.2 * (1.0 - std::pow(q, n)) / (1.0 - q)).epsilon(1e-12));
  // Refused when it would reverse the velocities.
  DemParams bad = dp;
  bad.velocity_decay = 1.0 / dp.dt;
  Particles b = p;
  DemSolver refuse(box, decomp, bad);
  CHECK_THROWS_AS(refuse.setup(b), InputError);
}

TEST_CASE("the authors' contact law keeps a periodic cluster's linear momentum",
          "[dem][verification]") {
  const geometry::Box box{{4.0, 4.0, 4.0}};
  parallel::Decomposition decomp(MPI_COMM_SELF, box, 1.2);
  DemParams dp = capdem_params();
  dp.contact.tangential = TangentialModel::spring;
  dp.contact.rolling = RollingModel::capdem;
  dp.contact.twisting = TwistingModel::capdem;
  dp.contact.damping = DampingModel::linear;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  Particles p;
  std::int64_t id = 0;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b)
      for (int c = 0; c < 4; ++c) // spacing 0.985 < 1: every neighbour touches
        p.push_back(id++,
                    {0.5 + 0.985 * a + 0.3 * u(rng), 0.5 + 0.985 * b + 0.3 * u(rng),
                     0.5 + 0.985 * c + 0.3 * u(rng)},
                    {u(rng), u(rng), u(rng)}, {10 * u(rng), 10 * u(rng), 10 * u(rng)}, kR, kMass);
  p.n_owned = p.x.size();
  auto momentum = [&] {
    Vec3 s{};
    for (std::size_t i = 0; i < p.n_owned; ++i)
      s += p.mass[i] * p.v[i];
    return s;
  };
  const Vec3 before = momentum();
  DemSolver solver(box, decomp, dp);
  solver.setup(p);
  double f_max = 0.0;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    f_max = std::max(f_max, norm(p.force[i]));
  REQUIRE(f_max > 0.0);
  solver.run(p, 200);
  Vec3 sum_f{};
  for (std::size_t i = 0; i < p.n_owned; ++i)
    sum_f += p.force[i];
  CHECK(norm(sum_f) < 1e-12 * 64 * f_max);
  CHECK(norm(momentum() - before) < 1e-12);
}
