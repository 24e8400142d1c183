// Verification of the rolling-resistance sub-model inside the DEM solver (dem_solver.cpp,
// contact_law.hpp rolling spring) on two touching grains, tangential springs off so that the
// torque is the rolling torque alone:
//   - first evaluation: M_i = −k_r dt (ω_i − ω_j)_t, k_r = β_r κ (dF_n/dδ) R*², the twist
//     about n free, M_j = −M_i (each side of the pair from its own evaluation);
//   - a spin too fast for the spring: |M| = μ_r R* F_n;
//   - the history persists: a new solver set up on the grains continues from Particles::rolls
//     (the path a list rebuild and a migration take), and a run with a tiny skin (many list
//     rebuilds) is bit-identical to one with no rebuild;
//   - rolling none leaves the spin untouched (no torque without tangential springs);
//   - twisting (marshall): a spin about n gives M = −k_tw dt (ω_i − ω_j)·n n, k_tw = ½ k_t a²,
//     a² = R* δ, and a fast one the limit ⅔ μ a F_n.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <cmath>

#include "wetpack/dem/dem_solver.hpp"

using namespace wetpack;
using namespace wetpack::dem;

namespace {

constexpr double kGap = 0.99; // centre distance of two grains of radius 0.5: δ = 0.01

Particles two_grains(const Vec3& w0) {
  Particles p;
  p.push_back(0, {2.5, 3.0, 3.0}, {}, w0, 0.5, 4.0 / 3.0 * M_PI * 0.125);
  p.push_back(1, {2.5 + kGap, 3.0, 3.0}, {}, {}, 0.5, 4.0 / 3.0 * M_PI * 0.125);
  p.n_owned = 2;
  return p;
}

DemParams rolling_params(double skin = 0.1) {
  DemParams dp;
  dp.dt = 1e-3;
  dp.skin = skin;
  dp.contact.tangential = TangentialModel::none;
  dp.contact.damping = DampingModel::none;
  dp.contact.rolling = RollingModel::spring;
  dp.contact.rolling_friction = 0.1;
  dp.contact.kr_over_kt = 1.0;
  return dp;
}

/// k_r = β_r κ (dF_n/dδ) R*² and the limit μ_r R* F_n at centre distance `dist`.
std::pair<double, double> rolling_constants(const DemParams& dp, double dist) {
  const ContactModel m = make_contact_model(dp.contact);
  const double r_star = reduced_radius(0.5, 0.5);
  const HertzForce hz = hertz_normal(m.pair_modulus, r_star, 1.0 - dist);
  return {dp.contact.kr_over_kt * dp.contact.kt_over_kn * hz.stiffness * r_star * r_star,
          dp.contact.rolling_friction * r_star * hz.force};
}

} // namespace

TEST_CASE("Rolling torque of two grains: closed form, twist free, saturation",
          "[dem][rolling][verification]") {
  const geometry::Box box{{6.0, 6.0, 6.0}};
  parallel::Decomposition decomp(MPI_COMM_SELF, box, 1.2);
  const DemParams dp = rolling_params();
  const auto [k_r, limit] = rolling_constants(dp, kGap);
  // n = +x; the spin about x is twist (free), about y and z rolling.
  Particles p = two_grains({0.7, 0.3, -0.5});
  DemSolver solver(box, decomp, dp);
  solver.setup(p);
  const Vec3 expected = -k_r * dp.dt * Vec3{0.0, 0.3, -0.5};
  REQUIRE(k_r * dp.dt * std::hypot(0.3, 0.5) < limit); // elastic
  CHECK(p.torque[0].x == Approx(0.0).margin(1e-18));
  CHECK(p.torque[0].y == Approx(expected.y).epsilon(1e-12));
  CHECK(p.torque[0].z == Approx(expected.z).epsilon(1e-12));
  CHECK(p.torque[1].y == Approx(-expected.y).epsilon(1e-12));
  CHECK(p.torque[1].z == Approx(-expected.z).epsilon(1e-12));
  // Normal forces only (no tangential spring, no rolling force): the rolling torque moves no
  // centre sideways.
  CHECK(p.force[0].y == 0.0);
  CHECK(p.force[0].z == 0.0);

  // A spin far beyond the elastic range: the torque sits on the limit μ_r R* F_n.
  Particles q = two_grains({0.0, 0.0, 1e4});
  DemSolver fast(box, decomp, dp);
  fast.setup(q);
  CHECK(norm(q.torque[0]) == Approx(limit).epsilon(1e-12));
  CHECK(q.torque[0].z < 0.0);

  // Rolling none: no torque at all (tangential springs off too).
  DemParams off = dp;
  off.contact.rolling = RollingModel::none;
  Particles o = two_grains({0.7, 0.3, -0.5});
  DemSolver none(box, decomp, off);
  none.setup(o);
  CHECK(norm(o.torque[0]) == 0.0);
}

TEST_CASE("Twisting torque of two grains: closed form and limit", "[dem][rolling][verification]") {
  const geometry::Box box{{6.0, 6.0, 6.0}};
  parallel::Decomposition decomp(MPI_COMM_SELF, box, 1.2);
  DemParams dp = rolling_params();
  dp.contact.rolling = RollingModel::none;
  dp.contact.twisting = TwistingModel::marshall;
  const ContactModel m = make_contact_model(dp.contact);
  const double r_star = reduced_radius(0.5, 0.5), delta = 1.0 - kGap, a2 = r_star * delta;
  const HertzForce hz = hertz_normal(m.pair_modulus, r_star, delta);
  const double k_tw = 0.5 * dp.contact.kt_over_kn * hz.stiffness * a2;
  const double limit = 2.0 / 3.0 * dp.contact.friction * std::sqrt(a2) * hz.force;
  // Twist about n = +x, plus a rolling spin that (rolling none) must give nothing.
  Particles p = two_grains({0.4, 0.3, 0.0});
  DemSolver solver(box, decomp, dp);
  solver.setup(p);
  REQUIRE(k_tw * dp.dt * 0.4 < limit);
  CHECK(p.torque[0].x == Approx(-k_tw * dp.dt * 0.4).epsilon(1e-12));
  CHECK(p.torque[0].y == 0.0);
  CHECK(p.torque[0].z == 0.0);
  CHECK(p.torque[1].x == Approx(k_tw * dp.dt * 0.4).epsilon(1e-12)); // −M on the other grain
  Particles q = two_grains({-1e4, 0.0, 0.0});
  DemSolver fast(box, decomp, dp);
  fast.setup(q);
  CHECK(q.torque[0].x == Approx(limit).epsilon(1e-12));
}

TEST_CASE("Rolling history persists through Particles::rolls and list rebuilds",
          "[dem][rolling][verification]") {
  const geometry::Box box{{6.0, 6.0, 6.0}};
  parallel::Decomposition decomp(MPI_COMM_SELF, box, 1.2);
  const DemParams dp = rolling_params();
  Particles p = two_grains({0.0, 0.03, -0.05});
  {
    DemSolver solver(box, decomp, dp);
    solver.setup(p);
    solver.run(p, 20); // run() writes the history back to p.springs / p.rolls
  }
  REQUIRE(p.rolls[0].size() == 1);
  REQUIRE(p.rolls[1].size() == 1);
  CHECK(p.rolls[0][0].other_id == 1);
  const Vec3 theta0 = p.rolls[0][0].theta;
  CHECK(norm(theta0) > 0.0);
  CHECK(norm(p.rolls[1][0].theta + theta0) == Approx(0.0).margin(1e-15)); // θ_ji = −θ_ij
  // A new solver continues the spring: M = −k_r (θ + dt (ω_0 − ω_1)_t) at the current state.
  const double dist = p.x[1].x - p.x[0].x;
  const Vec3 n{1.0, 0.0, 0.0};
  const Vec3 theta = rotate_spring(theta0, n) + dp.dt * rolling_spin(p.omega[0] - p.omega[1], n);
  const auto [k_r, limit] = rolling_constants(dp, dist);
  REQUIRE(k_r * norm(theta) < limit); // elastic: the closed form −k_r θ holds
  const Vec3 expected = -k_r * theta;
  DemSolver next(box, decomp, dp);
  next.setup(p);
  CHECK(p.torque[0].y == Approx(expected.y).epsilon(1e-10));
  CHECK(p.torque[0].z == Approx(expected.z).epsilon(1e-10));

  // Many list rebuilds (skin 1e-5, which the grains' motion exceeds every few steps) against
  // none (skin 0.1): bit-identical, as the rebuilds pass the history through p.rolls.
  auto evolve = [&](double skin, std::int64_t& rebuilds) {
    Particles g = two_grains({0.0, 0.3, -0.5});
    DemSolver s(box, decomp, rolling_params(skin));
    s.setup(g);
    s.run(g, 300);
    rebuilds = s.n_rebuilds();
    return g;
  };
  std::int64_t few = 0, many = 0;
  const Particles a = evolve(0.1, few), b = evolve(1e-5, many);
  INFO("rebuilds " << few << " vs " << many);
  CHECK(few == 1);
  CHECK(many > 10);
  for (int i = 0; i < 2; ++i)
    for (int c = 0; c < 3; ++c) {
      CHECK(a.x[i][c] == b.x[i][c]);
      CHECK(a.omega[i][c] == b.omega[i][c]);
    }
  CHECK(a.omega[0].z != 0.0);
  CHECK(std::abs(a.omega[0].z) < 0.5); // the rolling torque slowed the spin
}
