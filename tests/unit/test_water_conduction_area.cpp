// Unit tests of the conduction area (MODEL.md §2): the authors' rule min(V^(2/3), A_face) and
// the toroidal neck π ρ2² (closed-form geometry, independent numerical volume, round trip
// through the 1-D solve, derivatives, fallback).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "wetpack/water/conduction_area.hpp"

using namespace wetpack::water;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

/// Composite Simpson rule on [a, b] with n (even) intervals.
template <class F> double simpson(F f, double a, double b, int n) {
  const double h = (b - a) / n;
  double s = f(a) + f(b);
  for (int k = 1; k < n; ++k)
    s += (k % 2 ? 4.0 : 2.0) * f(a + k * h);
  return s * h / 3.0;
}

/// Volume of the toroidal bridge integrated numerically from its geometry: the circle-arc
/// meridian y(x) = ρ2 + r1 − √(r1² − x²) revolved between the mid-plane and the contact line,
/// minus the part of the sphere (centre R + D/2) inside that slab; times 2 for both halves.
double numerical_toroid_volume(double R, double D, double theta, double beta) {
  const double x_c = R * (1.0 - std::cos(beta)) + 0.5 * D;
  const double r1 = x_c / std::cos(beta + theta);
  const double rho2 = R * std::sin(beta) - r1 * (1.0 - std::sin(beta + theta));
  const double centre = R + 0.5 * D;
  const double meniscus = simpson(
      [&](double x) {
        const double y = rho2 + r1 - std::sqrt(r1 * r1 - x * x);
        return kPi * y * y;
      },
      0.0, x_c, 2000);
  const double sphere =
      simpson([&](double x) { return kPi * std::max(R * R - (x - centre) * (x - centre), 0.0); },
              0.5 * D, x_c, 2000);
  return 2.0 * (meniscus - sphere);
}

} // namespace

TEST_CASE("water: Authors' conduction area", "[water][unit]") {
  const ConductionArea a = authors_conduction_area(0.008, 1.0); // V^(2/3) = 0.04
  CHECK(a.A == Approx(0.04).epsilon(1e-14));
  CHECK(a.dA_dV == Approx((2.0 / 3.0) * std::pow(0.008, -1.0 / 3.0)).epsilon(1e-14));
  const double h = 1e-8;
  CHECK(a.dA_dV == Approx((authors_conduction_area(0.008 + h, 1.0).A -
                           authors_conduction_area(0.008 - h, 1.0).A) /
                          (2 * h))
                       .epsilon(1e-6));
  const ConductionArea capped = authors_conduction_area(0.008, 0.03);
  CHECK(capped.A == 0.03);
  CHECK(capped.dA_dV == 0.0);
  CHECK(authors_conduction_area(0.0, 1.0).A == 0.0);
  CHECK(authors_conduction_area(-1.0, 1.0).dA_dV == 0.0);
  CHECK_FALSE(conduction_area(AreaRule::Authors, 0.5, 0.5, 0.0, 0.1, 0.008, 1.0).fallback);
}

TEST_CASE("water: Toroidal geometry: closed-form case of touching spheres", "[water][unit]") {
  // D = 0, θ = 0, β = 30°, R = 1: r1 = (1 − cos β)/cos β = 2/√3 − 1,
  // ρ2 = sin β − r1 (1 − sin β) = 1 − 1/√3.
  const ToroidalGeometry g = toroidal_geometry(1.0, 0.0, 0.0, 30 * kDeg);
  CHECK(g.r1 == Approx(2.0 / std::sqrt(3.0) - 1.0).epsilon(1e-14));
  CHECK(g.rho2 == Approx(1.0 - 1.0 / std::sqrt(3.0)).epsilon(1e-14));
  // Small filling angles: the wedge between touching spheres (gap y²/R at radius y) filled up
  // to y = Rβ holds (π/2) R³ β⁴; the concave quarter-circle meniscus (r1 ≈ Rβ²/2) removes
  // 2 · 2πRβ · πr1²/4 = (π²/4) R³ β⁵, so V / ((π/2) R³ β⁴) = 1 − (π/2) β + O(β²).
  for (double beta : {1e-3, 3e-3}) {
    const double ratio = toroidal_geometry(1.0, 0.0, 0.0, beta).V / (0.5 * kPi * std::pow(beta, 4));
    CHECK((1.0 - ratio) / beta == Approx(0.5 * kPi).epsilon(0.01));
  }
  // Scaling: V ∝ R³, ρ2 ∝ R at fixed angles and D/R.
  const ToroidalGeometry g2 = toroidal_geometry(2.0, 0.1, 0.3, 0.4);
  const ToroidalGeometry g1 = toroidal_geometry(1.0, 0.05, 0.3, 0.4);
  CHECK(g2.V == Approx(8.0 * g1.V).epsilon(1e-12));
  CHECK(g2.rho2 == Approx(2.0 * g1.rho2).epsilon(1e-12));
}

TEST_CASE("water: Toroidal geometry: volume equals a numerical integration of the profile",
          "[water][unit]") {
  for (double D : {0.0, 0.03, 0.1}) {
    for (double theta_deg : {0.0, 20.0, 45.0}) {
      for (double beta_deg : {10.0, 25.0, 40.0}) {
        const double theta = theta_deg * kDeg, beta = beta_deg * kDeg;
        const ToroidalGeometry g = toroidal_geometry(1.0, D, theta, beta);
        INFO("D=" << D << " theta=" << theta_deg << " beta=" << beta_deg);
        CHECK(g.V == Approx(numerical_toroid_volume(1.0, D, theta, beta)).epsilon(1e-9));
        // Partial derivatives of the closed form.
        const double h = 1e-6;
        CHECK(g.dV_dbeta == Approx((toroidal_geometry(1.0, D, theta, beta + h).V -
                                    toroidal_geometry(1.0, D, theta, beta - h).V) /
                                   (2 * h))
                                .epsilon(1e-6));
        CHECK(g.dV_dtheta == Approx((toroidal_geometry(1.0, D, theta + h, beta).V -
                                     toroidal_geometry(1.0, D, theta - h, beta).V) /
                                    (2 * h))
                                 .epsilon(1e-6)
                                 .margin(1e-12));
        CHECK(g.drho2_dbeta == Approx((toroidal_geometry(1.0, D, theta, beta + h).rho2 -
                                       toroidal_geometry(1.0, D, theta, beta - h).rho2) /
                                      (2 * h))
                                   .epsilon(1e-6));
        CHECK(g.drho2_dtheta == Approx((toroidal_geometry(1.0, D, theta + h, beta).rho2 -
                                        toroidal_geometry(1.0, D, theta - h, beta).rho2) /
                                       (2 * h))
                                    .epsilon(1e-6)
                                    .margin(1e-12));
      }
    }
  }
}

TEST_CASE("water: Toroidal neck area: round trip through the filling-angle solve",
          "[water][unit]") {
  for (double D : {0.0, 0.02, 0.08}) {
    for (double theta_deg : {0.0, 30.0, 60.0}) {
      for (double beta_deg : {12.0, 20.0, 28.0}) {
        const double theta = theta_deg * kDeg, beta = beta_deg * kDeg;
        const ToroidalGeometry g = toroidal_geometry(0.5, D, theta, beta);
        if (g.rho2 <= 0.0)
          continue;
        INFO("D=" << D << " theta=" << theta_deg << " beta=" << beta_deg);
        CHECK(toroidal_filling_angle(0.5, D, theta, g.V) == Approx(beta).epsilon(1e-10));
        const ConductionArea a = toroidal_conduction_area(0.5, 0.5, D, theta, g.V, 10.0);
        if (a.authors_weight > 0.0) // inside the C¹ blend band: tested below
          continue;
        CHECK(a.A == Approx(kPi * g.rho2 * g.rho2).epsilon(1e-10));
      }
    }
  }
}

TEST_CASE("water: Toroidal neck area: derivatives match finite differences", "[water][unit]") {
  const double Ri = 0.48, Rj = 0.52;
  for (double gap : {0.0, 0.03}) {
    for (double V : {1e-3, 5e-3, 2e-2}) {
      for (double theta_deg : {5.0, 30.0, 50.0}) {
        const double theta = theta_deg * kDeg;
        const ConductionArea a = toroidal_conduction_area(Ri, Rj, gap, theta, V, 10.0);
        INFO("gap=" << gap << " V=" << V << " theta=" << theta_deg << " w=" << a.authors_weight);
        const double hV = 1e-6 * V, ht = 1e-6;
        const double fdV = (toroidal_conduction_area(Ri, Rj, gap, theta, V + hV, 10.0).A -
                            toroidal_conduction_area(Ri, Rj, gap, theta, V - hV, 10.0).A) /
                           (2 * hV);
        const double fdt = (toroidal_conduction_area(Ri, Rj, gap, theta + ht, V, 10.0).A -
                            toroidal_conduction_area(Ri, Rj, gap, theta - ht, V, 10.0).A) /
                           (2 * ht);
        CHECK(a.dA_dV == Approx(fdV).epsilon(1e-6));
        CHECK(a.dA_dtheta == Approx(fdt).epsilon(1e-6).margin(1e-10));
        CHECK(a.dA_dV > 0.0);
      }
    }
  }
}

TEST_CASE("water: Toroidal neck area: fallback and caps", "[water][unit]") {
  // Large bridge at 60°: β + θ would pass 90° → authors' rule, flagged.
  const ConductionArea big = toroidal_conduction_area(0.5, 0.5, 0.0, 60 * kDeg, 0.1, 10.0);
  CHECK(big.fallback);
  CHECK(big.A == Approx(std::cbrt(0.1 * 0.1)).epsilon(1e-14));
  // θ ≥ 90°: never a concave toroid.
  CHECK(toroidal_conduction_area(0.5, 0.5, 0.0, 90 * kDeg, 1e-3, 10.0).fallback);
  // Tiny bridge across a wide gap: the neck would close (ρ2 ≤ 0).
  CHECK(toroidal_conduction_area(0.5, 0.5, 0.2, 0.1, 1e-6, 10.0).fallback);
  CHECK(toroidal_filling_angle(0.5, 0.2, 0.1, 1e-6) < 0.0);
  // Capped by the face area.
  const ConductionArea capped = toroidal_conduction_area(0.5, 0.5, 0.0, 0.1, 5e-3, 1e-3);
  CHECK_FALSE(capped.fallback);
  CHECK(capped.A == 1e-3);
  CHECK(capped.dA_dV == 0.0);
  // Dry bridge.
  CHECK(toroidal_conduction_area(0.5, 0.5, 0.0, 0.1, 0.0, 1.0).A == 0.0);
  // Dispatch.
  CHECK(conduction_area(AreaRule::Toroidal, 0.5, 0.5, 0.0, 60 * kDeg, 0.1, 10.0).fallback);
}

TEST_CASE("water: Toroidal neck area: unequal radii use the harmonic radius", "[water][unit]") {
  // R_eff = 2·0.4·0.6/1.0 = 0.48: same as equal spheres of radius 0.48.
  const ConductionArea u = toroidal_conduction_area(0.4, 0.6, 0.01, 0.3, 2e-3, 10.0);
  const ConductionArea e = toroidal_conduction_area(0.48, 0.48, 0.01, 0.3, 2e-3, 10.0);
  CHECK(u.A == Approx(e.A).epsilon(1e-14));
  // V(β) increases monotonically on the concave branch (the solve relies on a bracket).
  double previous = -1.0;
  for (double beta = 0.01; beta < 0.5 * kPi - 0.3 - 1e-3; beta += 0.01) {
    const double V = toroidal_geometry(0.48, 0.0, 0.3, beta).V;
    CHECK(V > previous);
    previous = V;
  }
}

// Issue 13 part 3: the toroidal area blends into the authors' rule with a C¹ weight. Scans
// through both switches (β + θ → 90° by volume or angle, the neck closing by the gap) check
// that A and its derivatives have no jump, and that the derivatives inside the band match
// finite differences.
TEST_CASE("water: Toroidal neck area: C1 across the switch to the authors' rule", "[water][unit]") {
  const double R = 0.5;
  // Gap scan at fixed volume and angle: the neck closes (V_lo rises through V) at some gap.
  // Continuity by refinement: halving the scan step must shrink the largest change between
  // neighbouring points of A, ∂A/∂V and ∂A/∂θ (a jump would stay).
  struct Jumps {
    double A = 0, dV = 0, dt = 0, sA = 0, sdV = 0, sdt = 0;
    bool through = false;
  };
  auto scan = [&](double theta, double V, int n) {
    const double gmax = 0.6;
    Jumps j;
    ConductionArea prev = toroidal_conduction_area(R, R, 0.0, theta, V, 10.0);
    for (int k = 1; k <= n; ++k) {
      const ConductionArea a = toroidal_conduction_area(R, R, gmax * k / n, theta, V, 10.0);
      if (a.authors_weight > 0.0 && a.authors_weight < 1.0)
        j.through = true;
      j.A = std::max(j.A, std::abs(a.A - prev.A));
      j.dV = std::max(j.dV, std::abs(a.dA_dV - prev.dA_dV));
      j.dt = std::max(j.dt, std::abs(a.dA_dtheta - prev.dA_dtheta));
      j.sA = std::max(j.sA, a.A);
      j.sdV = std::max(j.sdV, std::abs(a.dA_dV));
      j.sdt = std::max(j.sdt, std::abs(a.dA_dtheta));
      prev = a;
    }
    return j;
  };
  int through = 0;
  for (double theta_deg : {5.0, 30.0, 60.0}) {
    for (double V : {1e-4, 1e-3, 3e-3}) {
      const Jumps c = scan(theta_deg * kDeg, V, 3000), f = scan(theta_deg * kDeg, V, 6000);
      INFO("theta=" << theta_deg << " V=" << V);
      through += c.through;
      CHECK((f.A < 0.7 * c.A || f.A < 1e-3 * f.sA));
      CHECK((f.dV < 0.7 * c.dV || f.dV < 1e-3 * f.sdV));
      CHECK((f.dt < 0.7 * c.dt || f.dt < 1e-3 * f.sdt));
    }
  }
  CHECK(through >= 7); // (at 60° and V = 3e-3 no concave toroid exists at any gap)
  // Volume and angle scans through β + θ → 90°, derivatives against central differences.
  for (double gap : {0.0, 0.02}) {
    for (double theta_deg : {30.0, 60.0}) {
      const double theta = theta_deg * kDeg;
      int in_band = 0;
      double prevA = -1.0, prev_slope = 0.0;
      for (double lnV = std::log(1e-4); lnV < std::log(0.3); lnV += 0.01) {
        const double V = std::exp(lnV);
        const ConductionArea a = toroidal_conduction_area(R, R, gap, theta, V, 10.0);
        // No jump: the change over a step of 0.01 in ln V stays within the mean-value bound
        // set by the analytic slopes V ∂A/∂V at both ends (a jump would exceed it).
        const double slope = std::abs(V * a.dA_dV);
        if (prevA >= 0.0)
          CHECK(std::abs(a.A - prevA) <= 0.01 * 1.2 * std::max(slope, prev_slope) + 1e-12);
        prevA = a.A;
        prev_slope = slope;
        if (!(a.authors_weight > 0.0 && a.authors_weight < 1.0))
          continue;
        ++in_band;
        const double hV = 1e-6 * V, ht = 1e-6;
        const double fdV = (toroidal_conduction_area(R, R, gap, theta, V + hV, 10.0).A -
                            toroidal_conduction_area(R, R, gap, theta, V - hV, 10.0).A) /
                           (2 * hV);
        const double fdt = (toroidal_conduction_area(R, R, gap, theta + ht, V, 10.0).A -
                            toroidal_conduction_area(R, R, gap, theta - ht, V, 10.0).A) /
                           (2 * ht);
        INFO("gap=" << gap << " theta=" << theta_deg << " V=" << V << " w=" << a.authors_weight);
        CHECK(a.dA_dV == Approx(fdV).epsilon(1e-4).margin(1e-9));
        CHECK(a.dA_dtheta == Approx(fdt).epsilon(1e-4).margin(1e-8)); // FD near β+θ = 90°: 2e-5
      }
      CHECK(in_band > 5);
    }
  }
}
