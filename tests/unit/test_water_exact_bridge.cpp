// The exact (Young–Laplace) bridge law of issue 13 part 2: the committed table's interpolant
// against direct shooting solves (src/water/young_laplace.cpp) at random points of the table
// range (force and neck within 1 %, rupture gap bracketed within 2 %), the contact limit
// F → 4πγ cos θ R_i R_j/(R_i + R_j), and every derivative against central differences of the
// interpolant. The table itself is never rebuilt here (tools/make_bridge_table.cpp does that).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <utility>

#include "wetpack/water/conduction_area.hpp"
#include "wetpack/water/exact_bridge.hpp"
#include "wetpack/water/young_laplace.hpp"

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
namespace yl = wetpack::water::young_laplace;
using wetpack::water::exact_bridge;
using wetpack::water::ExactBridge;
} // namespace

TEST_CASE("water: exact bridge table against direct Young-Laplace solves", "[water][unit]") {
  std::mt19937 rng(1313);
  std::uniform_real_distribution<double> lv(std::log(1e-6), std::log(1.5)), s(0.0, 0.9),
      th(0.0, 100.0);
  for (int k = 0; k < 8; ++k) {
    const double v = std::exp(lv(rng)), theta = th(rng) * kDeg;
    const double dr = exact_bridge(1.0, 1.0, 0.0, v, 1.0, theta).rupture_gap;
    const double d = s(rng) * dr;
    const ExactBridge t = exact_bridge(1.0, 1.0, d, v, 1.0, theta);
    const yl::Profile p = yl::solve_volume(v, d, theta);
    INFO("v=" << v << " d=" << d << " theta_deg=" << theta / kDeg << " d_rupt=" << dr);
    REQUIRE(p.ok);
    // 1 % of the force, or of 0.2·2π where the force passes through zero (θ near 90°).
    CHECK(std::abs(t.F - p.F) <= 0.01 * std::max(std::abs(p.F), 0.4 * kPi));
    CHECK(t.neck == Approx(p.neck).epsilon(0.01));
  }
  // Rupture gap: a stable meniscus exists at 0.98 d_rupt and none at 1.02 d_rupt.
  for (const auto& [v, theta_deg] : {std::pair{1e-3, 20.0}, std::pair{0.05, 60.0}}) {
    const double theta = theta_deg * kDeg;
    const double dr = exact_bridge(1.0, 1.0, 0.0, v, 1.0, theta).rupture_gap;
    INFO("v=" << v << " theta_deg=" << theta_deg << " d_rupt=" << dr);
    const yl::Fold below = yl::fold(0.98 * dr, theta), above = yl::fold(1.02 * dr, theta);
    CHECK((below.ok && below.V < v));
    CHECK((!above.ok || above.V > v));
  }
}

TEST_CASE("water: exact bridge tends to 4 pi gamma cos(theta) RiRj/(Ri+Rj) at contact",
          "[water][unit]") {
  const double Ri = 0.475, Rj = 0.525, gamma = 0.01;
  // (At 80° the relative errors grow as cos θ shrinks: 1.4 % direct, 4.6 % at the floor.)
  for (double theta_deg : {0.0, 20.0, 45.0, 60.0}) {
    const double theta = theta_deg * kDeg;
    const double limit = 4.0 * kPi * gamma * std::cos(theta) * Ri * Rj / (Ri + Rj);
    INFO("theta_deg=" << theta_deg);
    // Direct solve at v = 1e-9 (filling angle 0.005): within 1 %.
    const yl::Profile p = yl::solve_volume(1e-9, 0.0, theta);
    REQUIRE(p.ok);
    CHECK(p.F / (2.0 * kPi * std::cos(theta)) == Approx(1.0).epsilon(0.01));
    // The table at its volume floor (v = 1e-7, filling angle 0.016): within 2 %, and the
    // same value for smaller volumes (floored).
    const double Rs = wetpack::water::exact_bridge_radius(Ri, Rj);
    const ExactBridge t = exact_bridge(Ri, Rj, 0.0, 1e-7 * Rs * Rs * Rs, gamma, theta);
    CHECK(t.F / limit == Approx(1.0).epsilon(0.02));
    CHECK(exact_bridge(Ri, Rj, -0.01, 1e-12, gamma, theta).F == t.F);
  }
}

TEST_CASE("water: exact bridge derivatives against finite differences", "[water][unit]") {
  const double Ri = 0.48, Rj = 0.52, gamma = 0.01;
  for (double V : {3e-5, 2e-3, 0.04}) {
    for (double theta_deg : {7.0, 33.0, 58.0, 85.0}) {
      const double theta = theta_deg * kDeg;
      const double dr = exact_bridge(Ri, Rj, 0.0, V, gamma, theta).rupture_gap;
      for (double frac : {0.1, 0.5, 0.85}) {
        const double gap = frac * dr;
        const ExactBridge b = exact_bridge(Ri, Rj, gap, V, gamma, theta);
        const double hV = 1e-6 * V, ht = 1e-6, hg = 1e-7 * dr;
        auto at = [&](double g, double v, double t) {
          return exact_bridge(Ri, Rj, g, v, gamma, t);
        };
        const double fdV = (at(gap, V + hV, theta).F - at(gap, V - hV, theta).F) / (2 * hV);
        const double fdt = (at(gap, V, theta + ht).F - at(gap, V, theta - ht).F) / (2 * ht);
        const double fdg = (at(gap + hg, V, theta).F - at(gap - hg, V, theta).F) / (2 * hg);
        const double fnV = (at(gap, V + hV, theta).neck - at(gap, V - hV, theta).neck) / (2 * hV);
        const double fnt = (at(gap, V, theta + ht).neck - at(gap, V, theta - ht).neck) / (2 * ht);
        INFO("V=" << V << " theta_deg=" << theta_deg << " gap=" << gap);
        const double Fs = gamma * (Ri + Rj);
        CHECK(b.dF_dV == Approx(fdV).epsilon(1e-4).margin(1e-6 * Fs / V));
        CHECK(b.dF_dtheta == Approx(fdt).epsilon(1e-4).margin(1e-6 * Fs));
        CHECK(b.dF_dgap == Approx(fdg).epsilon(1e-4).margin(1e-6 * Fs / dr));
        CHECK(b.dneck_dV == Approx(fnV).epsilon(1e-4).margin(1e-8 / V));
        CHECK(b.dneck_dtheta == Approx(fnt).epsilon(1e-4).margin(1e-8));
        const wetpack::water::ConductionArea a = wetpack::water::conduction_area(
            wetpack::water::AreaRule::ExactNeck, Ri, Rj, gap, theta, V, 10.0);
        CHECK(a.A == Approx(kPi * b.neck * b.neck).epsilon(1e-14));
        CHECK(a.dA_dV == Approx(2 * kPi * b.neck * b.dneck_dV).epsilon(1e-12));
      }
    }
  }
}

TEST_CASE("water: unequal-sphere Young-Laplace bridge: symmetric limit, force balance and the "
          "Derjaguin reduction's error",
          "[water][unit]") {
  // rho = 1: the asymmetric shooting (no mid-plane condition) finds solve_beta's bridge.
  for (double theta : {5.0 * kDeg, 40.0 * kDeg})
    for (double d : {0.0, 0.05})
      for (double beta : {0.15, 0.5}) {
        const yl::Profile e = yl::solve_beta(beta, d, theta);
        double beta2 = 0.0;
        const yl::Profile u = yl::solve_beta_unequal(beta, d, theta, 1.0, &beta2);
        REQUIRE(e.ok);
        REQUIRE(u.ok);
        CHECK(u.V == Approx(e.V).epsilon(1e-8));
        CHECK(u.F == Approx(e.F).epsilon(1e-8));
        CHECK(u.h == Approx(e.h).epsilon(1e-7).margin(1e-8));
        CHECK(beta2 == Approx(beta).epsilon(1e-8));
      }
  // Radius ratios of the packings (0.905-1 for radii 0.475-0.525) and below: the force through
  // the plane between the spheres equals the force at sphere 1's contact line,
  // 2π sin β1 sin(β1 + θ) + π sin² β1 h (the profile is a true equilibrium), and the
  // Derjaguin reduction R* = 2 R1 R2 / (R1 + R2) with the equal-sphere law at the same volume
  // and gap gives the force within 5e-4 at ratio 0.905 (3.6e-4 measured over θ 5-60 deg, gaps
  // 0-0.1 R1, filling angles 0.1-0.6) and 3e-3 at 0.8 (2.1e-3 measured). Bridges whose
  // filling angles differ by half (a bridge that has run onto one sphere) are a different
  // family and not compared.
  for (const auto& [rho, bound] : {std::pair{0.905, 5e-4}, std::pair{0.8, 3e-3}}) {
    double worst = 0.0, worst_balance = 0.0;
    int compared = 0;
    for (double theta : {5.0 * kDeg, 30.0 * kDeg, 60.0 * kDeg})
      for (double d : {0.0, 0.05, 0.1})
        for (double beta : {0.15, 0.3, 0.6}) {
          double beta2 = 0.0;
          const yl::Profile u = yl::solve_beta_unequal(beta, d, theta, rho, &beta2);
          if (!u.ok || std::abs(beta2 / beta - 1.0) > 0.5)
            continue;
          const double F_contact = 2.0 * kPi * std::sin(beta) * std::sin(beta + theta) +
                                   kPi * std::sin(beta) * std::sin(beta) * u.h;
          worst_balance = std::max(worst_balance, std::abs(F_contact / u.F - 1.0));
          const double r_star = 2.0 * rho / (1.0 + rho);
          const yl::Profile e =
              yl::solve_volume(u.V / (r_star * r_star * r_star), d / r_star, theta);
          REQUIRE(e.ok);
          worst = std::max(worst, std::abs(e.F * r_star / u.F - 1.0));
          ++compared;
        }
    INFO("ratio " << rho << ": " << compared << " bridges, worst Derjaguin force error " << worst
                  << ", force balance " << worst_balance);
    CHECK(compared >= 24);
    CHECK(worst_balance < 1e-8);
    CHECK(worst < bound);
    CHECK(worst > 1e-3 * bound); // the reduction is not exact: the comparison sees it
  }
}
