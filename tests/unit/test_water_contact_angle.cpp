// Unit tests of the contact-angle dynamics, paper eq. (3) in the clamped incremental form of
// MODEL.md §2.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <random>

#include "wetpack/water/contact_angle.hpp"

using namespace wetpack::water;

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
}

TEST_CASE("water: Contact angle: one step of eq. (3)", "[water][unit]") {
  // R_i = R_j = 0.5: R_eff = 0.5, R_eff³ = 0.125; α = 10 → rate 80 per volume unit.
  CHECK(effective_radius(0.5, 0.5) == Approx(0.5));
  CHECK(effective_radius(0.4, 0.6) == Approx(0.48));
  const AngleUpdate u = update_contact_angle(0.5, 1e-3, 0.5, 0.5, 10.0, 5 * kDeg, 60 * kDeg);
  CHECK(u.theta == Approx(0.5 + 0.08).epsilon(1e-14));
  CHECK(u.dtheta_dX == Approx(80.0).epsilon(1e-14));
  // Finite-difference derivative in the interior.
  const double h = 1e-7;
  const double fd =
      (update_contact_angle(0.5, 1e-3 + h, 0.5, 0.5, 10.0, 5 * kDeg, 60 * kDeg).theta -
       update_contact_angle(0.5, 1e-3 - h, 0.5, 0.5, 10.0, 5 * kDeg, 60 * kDeg).theta) /
      (2 * h);
  CHECK(u.dtheta_dX == Approx(fd).epsilon(1e-6));
  // Drying drives θ down to θ_min, wetting up to θ_max; clamped derivative is 0.
  const AngleUpdate lo = update_contact_angle(0.2, -1.0, 0.5, 0.5, 10.0, 5 * kDeg, 60 * kDeg);
  CHECK(lo.theta == 5 * kDeg);
  CHECK(lo.dtheta_dX == 0.0);
  const AngleUpdate hi = update_contact_angle(0.2, 1.0, 0.5, 0.5, 10.0, 5 * kDeg, 60 * kDeg);
  CHECK(hi.theta == 60 * kDeg);
  CHECK(hi.dtheta_dX == 0.0);
}

TEST_CASE("water: Contact angle: random sequences stay within [theta_min, theta_max]",
          "[water][unit]") {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> dv(-5e-3, 5e-3), radius(0.45, 0.55);
  const double th_min = 5 * kDeg, th_max = 60 * kDeg;
  for (int seq = 0; seq < 50; ++seq) {
    const double Ri = radius(rng), Rj = radius(rng);
    double theta = th_min;
    for (int step = 0; step < 400; ++step) {
      theta = update_contact_angle(theta, dv(rng), Ri, Rj, 10.0, th_min, th_max).theta;
      REQUIRE(theta >= th_min);
      REQUIRE(theta <= th_max);
    }
  }
}

TEST_CASE("water: Contact angle: theta_min = theta_max never changes", "[water][unit]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> dv(-0.1, 0.1);
  const double fixed = 45 * kDeg;
  double theta = fixed;
  for (int step = 0; step < 1000; ++step) {
    const AngleUpdate u = update_contact_angle(theta, dv(rng), 0.5, 0.52, 10.0, fixed, fixed);
    REQUIRE(u.theta == fixed);
    REQUIRE(u.dtheta_dX == 0.0);
    theta = u.theta;
  }
  // Zero increment at a limit counts as clamped too.
  CHECK(update_contact_angle(fixed, 0.0, 0.5, 0.5, 10.0, fixed, fixed).theta == fixed);
}

TEST_CASE("water: Contact angle: driver increments", "[water][unit]") {
  const AngleDriverIncrement b =
      angle_driver_increment(AngleDriver::Bridge, 0.12, 0.1, 0.3, 0.25, 0.9, 0.8);
  CHECK(b.dX == Approx(0.02));
  CHECK(b.dX_dVw_i == 0.3);
  CHECK(b.dX_dVw_j == 0.25);
  const AngleDriverIncrement p =
      angle_driver_increment(AngleDriver::Pair, 0.12, 0.1, 0.3, 0.25, 0.9, 0.8);
  CHECK(p.dX == Approx(0.1));
  CHECK(p.dX_dVw_i == 1.0);
  CHECK(p.dX_dVw_j == 1.0);
}
