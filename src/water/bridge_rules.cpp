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

namespace {

/// The sign of gap − k cbrt(V) decided without the cube root where gap³ and k³ V lie more than
/// 1e-9 apart (cbrt is within an ulp of the exact root, so the computed comparison cannot differ
/// there): +1 when the gap is surely larger, −1 surely smaller, 0 undecided (close, or numbers
/// near the under- or overflow range, or not finite). k ≥ 1, gap > 0.
int cube_compare(double gap, double k, double V) {
  constexpr double kMargin = 1e-9, kTiny = 1e-90, kHuge = 1e90;
  if (!(gap > kTiny && gap < kHuge && V > kTiny && V < kHuge && k < kHuge))
    return 0;
  const double g3 = gap * gap * gap, kV = k * k * k * V;
  if (g3 > kV * (1.0 + kMargin))
    return 1;
  if (g3 < kV * (1.0 - kMargin))
    return -1;
  return 0;
}

} // namespace

bool ruptures(RuptureRule rule, double gap, double V_br, double theta) {
  // The decision of rupture_distance's comparison, skipping the cube root where its outcome is
  // certain (the same answer bit for bit; the cube root is most of the commit's cost).
  if (rule == RuptureRule::Authors) {
    if (gap >= kAuthorsRuptureCap && !std::isnan(V_br))
      return true; // min(cbrt V, cap) ≤ cap ≤ gap (a NaN volume never ruptures)
    if (gap < 0.0)
      return false; // min(cbrt V, cap) ≥ 0 > gap
    if (const int s = cube_compare(gap, 1.0, V_br); s != 0)
      return s > 0;
  } else if (rule == RuptureRule::Paper) {
    const double k = 1.0 + 0.5 * theta;
    if (gap <= 0.0 && k >= 0.0)
      return false; // k cbrt V ≥ 0 ≥ gap
    if (k >= 1.0)
      if (const int s = cube_compare(gap, k, V_br); s != 0)
        return s > 0;
  }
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

} // namespace wetpack::water
