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

bool ruptures(RuptureRule rule, double gap, double V_br, double theta, double R_i, double R_j) {
  if (rule == RuptureRule::Exact)
    return gap > exact_rupture_gap(R_i, R_j, V_br, theta);
  return ruptures(rule, gap, V_br, theta);
}

bool ruptures(RuptureRule rule, double gap, double V_br, double theta) {
  const double d = rupture_distance(rule, V_br, theta);
  return rule == RuptureRule::Authors ? gap >= d : gap > d;
}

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

BridgeVolume bridge_volume(double w, double V_w_i, double W_i, double V_w_j, double W_j) {
  assert(w > 0.0 && W_i >= w * (1.0 - 1e-12) && W_j >= w * (1.0 - 1e-12));
  BridgeVolume out;
  out.dV_dVw_i = w / W_i;
  out.dV_dVw_j = w / W_j;
  out.V = out.dV_dVw_i * V_w_i + out.dV_dVw_j * V_w_j;
  return out;
}

} // namespace wetpack::water
