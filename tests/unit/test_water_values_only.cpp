// The values-only forms of the grain-scale laws give the full laws' numbers bit for bit (issue 10,
// item 5: the explicit step evaluates the laws without their derivatives, and must not change a
// number): the rupture decision against the comparison
// with rupture_distance, Soulié's force, the conduction areas and the cell suction against the
// evaluations with derivatives.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "wetpack/water/bridge_rules.hpp"
#include "wetpack/water/capillary_force.hpp"
#include "wetpack/water/conduction_area.hpp"
#include "wetpack/water/contact_angle.hpp"
#include "wetpack/water/suction.hpp"

using namespace wetpack::water;

namespace {

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

} // namespace

TEST_CASE("water: the rupture test decides as the comparison with rupture_distance",
          "[water][unit]") {
  // ruptures() skips the cube root where the outcome is certain; its answers must be those of
  // gap > D (paper) and gap ≥ D (authors) with D = rupture_distance, including at the boundary
  // (gaps one ulp either side of the computed distance), for dry, negative and NaN volumes.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> lv(std::log(1e-9), std::log(2.0)), u(0.0, 1.0);
  std::size_t bad = 0, n = 0;
  auto check = [&](RuptureRule rule, double gap, double V, double theta) {
    const double d = rupture_distance(rule, V, theta);
    const bool want = rule == RuptureRule::Authors ? gap >= d : gap > d;
    ++n;
    if (ruptures(rule, gap, V, theta) != want)
      ++bad;
  };
  for (RuptureRule rule : {RuptureRule::Paper, RuptureRule::Authors})
    for (int k = 0; k < 200000; ++k) {
      const double V = std::exp(lv(rng)), theta = 1.6 * u(rng);
      const double d = rupture_distance(rule, V, theta);
      for (double gap :
           {d, std::nextafter(d, 0.0), std::nextafter(d, 1.0), d * (1 + 1e-10), d * (1 - 1e-10),
            2.0 * d * u(rng), -0.1 * u(rng), 0.0, 0.5, std::nextafter(0.5, 0.0), 0.7 * u(rng)})
        check(rule, gap, V, theta);
    }
  for (RuptureRule rule : {RuptureRule::Paper, RuptureRule::Authors})
    for (double V : {0.0, -1e-3, std::numeric_limits<double>::quiet_NaN(), 1e-300,
                     std::numeric_limits<double>::infinity()})
      for (double gap : {-0.1, 0.0, 1e-100, 0.2, 0.5, 0.9})
        for (double theta : {0.0, 0.5, std::numeric_limits<double>::quiet_NaN()})
          check(rule, gap, V, theta);
  INFO(bad << " of " << n << " decisions differ");
  CHECK(bad == 0);
}

TEST_CASE("water: the values-only laws are the full laws bit for bit", "[water][unit]") {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::size_t bad = 0;
  for (int k = 0; k < 20000; ++k) {
    const double Ri = 0.45 + 0.1 * u(rng), Rj = 0.45 + 0.1 * u(rng);
    const double gap = -0.05 + 0.15 * u(rng), V = std::exp(std::log(1e-8) * u(rng));
    const double theta = 1.5 * u(rng), gamma = 0.01 + u(rng), A_face = 0.5 * u(rng);
    // Soulié: the force alone from the pair's constants against soulie_force.
    const CapillaryForce full = soulie_force(Ri, Rj, gap, V, gamma, theta);
    const CapillaryForce alone =
        soulie_force_at<false>(soulie_constants(Ri, Rj, gap, gamma), V, theta);
    bad += same_bits(full.F, alone.F) && alone.dF_dV == 0.0 && alone.dF_dtheta == 0.0 ? 0 : 1;
    // Areas of every rule.
    for (AreaRule rule : {AreaRule::Authors, AreaRule::Toroidal}) {
      const ConductionArea a = conduction_area(rule, Ri, Rj, gap, theta, V, A_face);
      const ConductionArea b = conduction_area_value(rule, Ri, Rj, gap, theta, V, A_face);
      bad += same_bits(a.A, b.A) && a.fallback == b.fallback && b.dA_dV == 0.0 ? 0 : 1;
    }
    // The angle update with the pair's rate.
    const double dX = 1e-3 * (u(rng) - 0.5);
    const AngleUpdate a1 = update_contact_angle(theta, dX, Ri, Rj, 10.0, 0.1, 1.0);
    const AngleUpdate a2 = update_contact_angle_at(theta, dX, angle_rate(Ri, Rj, 10.0), 0.1, 1.0);
    bad += same_bits(a1.theta, a2.theta) && same_bits(a1.dtheta_dX, a2.dtheta_dX) ? 0 : 1;
  }
  // Cell suction: ψ from the weights computed once against cell_suction, with and without air.
  for (int k = 0; k < 2000; ++k) {
    const CellWater cell{1.0 + u(rng), 0.4 + 0.2 * u(rng), 0.0};
    CellWater c = cell;
    c.V_w = (k % 10 == 0 ? 0.0 : u(rng)) * c.V_void;
    std::vector<BridgeTerm> terms(k % 7);
    for (auto& t : terms)
      t = {0.01 + u(rng), 0.9 + 0.2 * u(rng), 0.3 + 0.4 * u(rng), u(rng), u(rng), 0};
    std::vector<double> other(terms.size());
    const AirPressure air = entrapped_air_pressure(c.V_w / c.V_void, 0.9, 0.01);
    const CellSuction full = cell_suction(c, air, terms, other);
    double T = 0.0;
    for (const auto& t : terms)
      T += capillary_weight(c.V_cell, t.share, t.ell) * t.F;
    const double psi = cell_suction_value(T, air.du, c.V_w / c.V_void, !terms.empty());
    bad += same_bits(full.psi, psi) ? 0 : 1;
  }
  CHECK(bad == 0);
}
