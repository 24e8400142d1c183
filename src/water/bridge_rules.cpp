// Bridge formation, rupture and volume rules; see bridge_rules.hpp (MODEL.md §2).
#include "wetpack/water/bridge_rules.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "wetpack/water/exact_bridge.hpp"

namespace wetpack::water {

bool forms_bridge(FormationRule rule, double gap, double R_i, double R_j, double V_w_i,
                  double V_w_j, double gap_factor, double water_threshold) {
  if (gap <= 0.0)
    return true; // overlapping or touching grains always hold a bridge
  if (rule == FormationRule::StrictContact)
    return false;
  return gap <= gap_factor * std::min(R_i, R_j) && V_w_i + V_w_j >= water_threshold;
}

double rupture_distance(RuptureRule rule, double V_br, double theta) {
  const double cube_root = std::cbrt(std::max(V_br, 0.0));
  if (rule == RuptureRule::Authors)
    return std::min(cube_root, kAuthorsRuptureCap);
  return (1.0 + 0.5 * theta) * cube_root;
}

namespace detail {
bool ruptures_exact(double gap, double V_br, double theta, double R_i, double R_j) {
  return gap > exact_rupture_gap(R_i, R_j, V_br, theta);
}
} // namespace detail

double bridge_weight(double R_i, double R_j) {
  return R_i * R_j * (R_i + R_j);
}

double bridge_share(double R_i, double R_j) {
  return R_i / (R_i + R_j);
}

void sum_bridge_weights(std::span<const BridgeEnds> bridges, std::span<double> W) {
  std::fill(W.begin(), W.end(), 0.0);
  for (const BridgeEnds& b : bridges) {
    assert(b.i < W.size() && b.j < W.size());
    W[b.i] += b.w;
    W[b.j] += b.w;
  }
}

} // namespace wetpack::water
