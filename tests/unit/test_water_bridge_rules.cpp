// Unit tests of bridge formation, rupture and volume split (MODEL.md §2).
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "wetpack/water/bridge_rules.hpp"

using namespace wetpack::water;

TEST_CASE("water: Bridge formation rules", "[water][unit]") {
  // Authors' gap rule: δ ≤ 0.2 min(R) = 0.09 and V_w,i + V_w,j ≥ 0.1.
  CHECK(forms_bridge(FormationRule::AuthorsGap, 0.089, 0.45, 0.55, 0.05, 0.05));
  CHECK_FALSE(forms_bridge(FormationRule::AuthorsGap, 0.091, 0.45, 0.55, 0.5, 0.5));
  CHECK_FALSE(forms_bridge(FormationRule::AuthorsGap, 0.05, 0.45, 0.55, 0.04, 0.05));
  // Always when overlapping or touching, even dry.
  CHECK(forms_bridge(FormationRule::AuthorsGap, -0.001, 0.5, 0.5, 0.0, 0.0));
  CHECK(forms_bridge(FormationRule::AuthorsGap, 0.0, 0.5, 0.5, 0.0, 0.0));
  // Custom factor and threshold.
  CHECK(forms_bridge(FormationRule::AuthorsGap, 0.2, 0.5, 0.5, 0.01, 0.0, 0.5, 0.01));
  CHECK_FALSE(forms_bridge(FormationRule::AuthorsGap, 0.2, 0.5, 0.5, 0.01, 0.0, 0.5, 0.02));
  // Strict contact.
  CHECK(forms_bridge(FormationRule::StrictContact, -1e-4, 0.5, 0.5, 0.0, 0.0));
  CHECK_FALSE(forms_bridge(FormationRule::StrictContact, 1e-4, 0.5, 0.5, 1.0, 1.0));
  // Factor 0 makes the authors' rule strict contact.
  for (double gap : {-0.01, 0.0, 1e-6, 0.05})
    CHECK(forms_bridge(FormationRule::AuthorsGap, gap, 0.5, 0.5, 1.0, 1.0, 0.0) ==
          forms_bridge(FormationRule::StrictContact, gap, 0.5, 0.5, 1.0, 1.0));
}

TEST_CASE("water: Bridge rupture distance", "[water][unit]") {
  const double V = 0.008; // V^(1/3) = 0.2
  // Paper: (1 + θ/2) V^(1/3); θ = 1 rad → 0.3.
  CHECK(rupture_distance(RuptureRule::Paper, V, 1.0) == Approx(0.3).epsilon(1e-14));
  CHECK(rupture_distance(RuptureRule::Paper, V, 0.0) == Approx(0.2).epsilon(1e-14));
  CHECK(ruptures(RuptureRule::Paper, 0.3001, V, 1.0));
  CHECK_FALSE(ruptures(RuptureRule::Paper, 0.2999, V, 1.0));
  // Authors: min(V^(1/3), 0.5), rupture when gap ≥ it, independent of θ.
  CHECK(rupture_distance(RuptureRule::Authors, V, 1.0) == Approx(0.2).epsilon(1e-14));
  CHECK(rupture_distance(RuptureRule::Authors, 1.0, 0.0) == 0.5);
  CHECK(ruptures(RuptureRule::Authors, 0.5, 1.0, 0.0));
  CHECK_FALSE(ruptures(RuptureRule::Authors, 0.4999, 1.0, 0.0));
  // Overlapping grains never rupture.
  CHECK_FALSE(ruptures(RuptureRule::Paper, -0.01, 0.0, 0.0));
  CHECK_FALSE(ruptures(RuptureRule::Authors, -0.01, 0.0, 0.0));
}

TEST_CASE("water: Bridge weights, shares and volumes on a small graph", "[water][unit]") {
  // Four cells, bridges 0-1, 1-2, 0-2, 2-3; cell 4 has no bridge.
  const std::vector<double> R = {0.5, 0.47, 0.53, 0.51, 0.49};
  const std::vector<double> Vw = {0.11, 0.07, 0.19, 0.05, 0.3};
  const std::size_t pairs[][2] = {{0, 1}, {1, 2}, {0, 2}, {2, 3}};
  std::vector<BridgeEnds> bridges;
  for (const auto& p : pairs)
    bridges.push_back({p[0], p[1], bridge_weight(R[p[0]], R[p[1]])});
  CHECK(bridges[0].w == Approx(0.5 * 0.47 * 0.97).epsilon(1e-15));

  std::vector<double> W(R.size(), 123.0);
  sum_bridge_weights(bridges, W);
  CHECK(W[4] == 0.0);
  CHECK(W[2] == Approx(bridges[1].w + bridges[2].w + bridges[3].w).epsilon(1e-15));

  std::vector<double> contribution(R.size(), 0.0); // Σ over a cell's bridges of its part
  double total_bridge_water = 0.0;
  for (const BridgeEnds& b : bridges) {
    const BridgeVolume v = bridge_volume(b.w, Vw[b.i], W[b.i], Vw[b.j], W[b.j]);
    CHECK(v.dV_dVw_i == Approx(b.w / W[b.i]).epsilon(1e-15));
    CHECK(v.dV_dVw_j == Approx(b.w / W[b.j]).epsilon(1e-15));
    CHECK(v.V == Approx(v.dV_dVw_i * Vw[b.i] + v.dV_dVw_j * Vw[b.j]).epsilon(1e-15));
    contribution[b.i] += v.dV_dVw_i * Vw[b.i];
    contribution[b.j] += v.dV_dVw_j * Vw[b.j];
    total_bridge_water += v.V;
    // Shares of a bridge add to one.
    CHECK(bridge_share(R[b.i], R[b.j]) + bridge_share(R[b.j], R[b.i]) ==
          Approx(1.0).epsilon(1e-15));
  }
  for (std::size_t k = 0; k < 4; ++k)
    CHECK(contribution[k] == Approx(Vw[k]).epsilon(1e-14));
  CHECK(contribution[4] == 0.0);
  // Bridge water equals the water of the cells that have bridges (cell 4 keeps its own).
  CHECK(total_bridge_water == Approx(Vw[0] + Vw[1] + Vw[2] + Vw[3]).epsilon(1e-14));
  // A cell with a single bridge gives it all its water: cell 3.
  CHECK(bridges[3].w / W[3] == Approx(1.0).epsilon(1e-15));
}
