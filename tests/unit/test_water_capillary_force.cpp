// Unit tests of the Soulié et al. (2006) capillary force (paper eq. 2, MODEL.md §2): values
// against an independent transcription of the formula, derivatives against centred finite
// differences, the volume floor and the calibration predicate.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "wetpack/water/capillary_force.hpp"

using namespace wetpack::water;

namespace {

constexpr double kPi = std::numbers::pi;

/// The Soulié formula written again, arranged differently (log10, pow, explicit R2 choice).
double reference_force(double Ri, double Rj, double gap, double V, double gamma, double theta) {
  const double R2 = Ri > Rj ? Ri : Rj;
  double v = V / std::pow(R2, 3.0);
  if (v < 1e-6)
    v = 1e-6;
  const double lnv = std::log10(v) * std::log(10.0);
  const double D = gap < 0.0 ? 0.0 : gap;
  const double a = -1.1 / std::pow(v, 0.53);
  const double b = theta * theta * (-0.148 * lnv - 0.96) + (0.48 - 0.0082 * lnv);
  const double c = 0.078 + 0.0018 * lnv;
  return kPi * gamma * std::sqrt(Ri) * std::sqrt(Rj) *
         (c + std::pow(std::exp(1.0), a * D / R2 + b));
}

/// Centred finite difference of f at x with step h.
template <class F> double centred(F f, double x, double h) {
  return (f(x + h) - f(x - h)) / (2.0 * h);
}

void check_derivative(double analytic, double fd) {
  CHECK(analytic == Approx(fd).epsilon(1e-6).margin(1e-12));
}

} // namespace

TEST_CASE("water: Soulie force equals the formula at a table of points", "[water][unit]") {
  struct Point {
    double Ri, Rj, gap, V, gamma, theta_deg;
  };
  const Point points[] = {
      {0.5, 0.5, 0.0, 1e-3, 0.01, 5.0},       {0.5, 0.5, 0.02, 5e-3, 0.01, 30.0},
      {0.475, 0.525, 0.05, 1e-2, 0.01, 60.0}, {0.525, 0.475, 0.05, 1e-2, 0.01, 60.0},
      {0.5, 0.52, -0.01, 2e-3, 0.01, 45.0},   {1.0, 1.0, 0.1, 5e-2, 1.0, 0.0},
      {0.5, 0.5, 0.08, 1e-9, 0.01, 10.0}, // below the volume floor
      {0.49, 0.51, 0.01, 0.1, 0.072, 90.0},   {2.0, 1.0, 0.3, 0.4, 0.5, 20.0},
      {0.5, 0.5, 0.0, 0.12, 0.01, 5.0},       {0.3, 0.7, 0.15, 3e-4, 0.02, 75.0},
  };
  for (const Point& p : points) {
    const double theta = p.theta_deg * kPi / 180.0;
    const double F = soulie_force(p.Ri, p.Rj, p.gap, p.V, p.gamma, theta).F;
    INFO("Ri=" << p.Ri << " Rj=" << p.Rj << " gap=" << p.gap << " V=" << p.V);
    CHECK(F == Approx(reference_force(p.Ri, p.Rj, p.gap, p.V, p.gamma, theta)).epsilon(1e-13));
    CHECK(F > 0.0);
  }
}

TEST_CASE("water: Soulie force: a known hand value", "[water][unit]") {
  // Touching equal unit spheres, γ = 1, θ = 0, v = e^{-5} (ln v = −5):
  // c = 0.078 − 0.009 = 0.069, b = 0.041 + 0.48 = 0.521, D = 0 so a does not enter.
  const double F = soulie_force(1.0, 1.0, 0.0, std::exp(-5.0), 1.0, 0.0).F;
  CHECK(F == Approx(kPi * (0.069 + std::exp(0.521))).epsilon(1e-14));
}

TEST_CASE("water: Soulie force derivatives match centred finite differences", "[water][unit]") {
  const double Ri = 0.48, Rj = 0.52, gamma = 0.01;
  for (double gap : {0.01, 0.05, 0.09}) {
    for (double V : {2e-4, 3e-3, 0.02, 0.3}) {
      for (double theta_deg : {5.0, 33.0, 60.0}) {
        const double theta = theta_deg * kPi / 180.0;
        const CapillaryForce f = soulie_force(Ri, Rj, gap, V, gamma, theta);
        INFO("gap=" << gap << " V=" << V << " theta=" << theta_deg);
        check_derivative(
            f.dF_dV, centred([&](double x) { return soulie_force(Ri, Rj, gap, x, gamma, theta).F; },
                             V, 1e-5 * V));
        check_derivative(f.dF_dtheta,
                         centred([&](double x) { return soulie_force(Ri, Rj, gap, V, gamma, x).F; },
                                 theta, 1e-5));
        check_derivative(
            f.dF_dgap, centred([&](double x) { return soulie_force(Ri, Rj, x, V, gamma, theta).F; },
                               gap, 1e-6));
      }
    }
  }
}

TEST_CASE("water: Soulie force: floor, overlap and monotonicity", "[water][unit]") {
  const double theta = 0.3;
  // Below the floor the force is constant in V and dF/dV = 0.
  const CapillaryForce dry = soulie_force(0.5, 0.5, 0.02, 1e-10, 0.01, theta);
  CHECK(dry.dF_dV == 0.0);
  CHECK(dry.F == soulie_force(0.5, 0.5, 0.02, 0.0, 0.01, theta).F);
  CHECK(dry.F == Approx(soulie_force(0.5, 0.5, 0.02, 1.25e-7, 0.01, theta).F).epsilon(1e-14));
  // Overlap: D clamped to 0, no gap derivative.
  const CapillaryForce overlap = soulie_force(0.5, 0.5, -0.01, 1e-3, 0.01, theta);
  CHECK(overlap.dF_dgap == 0.0);
  CHECK(overlap.F == soulie_force(0.5, 0.5, 0.0, 1e-3, 0.01, theta).F);
  // Attraction decreases with the gap, and with the contact angle.
  const CapillaryForce f = soulie_force(0.5, 0.5, 0.03, 1e-3, 0.01, theta);
  CHECK(f.dF_dgap < 0.0);
  CHECK(f.dF_dtheta < 0.0);
  // The force scales with γ.
  CHECK(soulie_force(0.5, 0.5, 0.03, 1e-3, 0.07, theta).F == Approx(7.0 * f.F).epsilon(1e-14));
}

TEST_CASE("water: Soulie calibration range predicate", "[water][unit]") {
  const double deg = kPi / 180.0;
  CHECK_FALSE(outside_calibration(0.01, 20.0 * deg));
  CHECK_FALSE(outside_calibration(0.05, 50.0 * deg - 1e-12));
  CHECK(outside_calibration(0.0500001, 10.0 * deg));
  CHECK(outside_calibration(0.01, 50.1 * deg));
  CHECK(reduced_volume(0.008, 0.2, 0.1) == Approx(1.0));
}
