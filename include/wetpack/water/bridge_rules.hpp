// Bridge formation, rupture and volume rules (MODEL.md §2; paper text after eq. 10, and
// the authors' CapDEM code where the paper is silent).
//
// Formation  (authors' default): Voronoi neighbours with gap δ ≤ f · min(R_i, R_j) and
//            V_w,i + V_w,j ≥ threshold, always when overlapping (δ ≤ 0). f = 0.2, threshold 0.1.
//            Strict contact (paper: "wetted grains in contact"): δ ≤ 0.
// Rupture    paper (Lian 1993, Soulié 2006): δ > (1 + θ/2) V_br^(1/3), θ in radians (default);
//            authors' code: δ ≥ min(V_br^(1/3), 0.5).
// Volume     V_br,ij = w_ij (V_w,i / W_i + V_w,j / W_j), w_ij = R_i R_j (R_i + R_j),
//            W_i = Σ_k w_ik over the bridges of cell i (so each cell's water is split exactly).
//
// Formation and rupture are topology decisions taken on an accepted state (no derivatives).
// Note: a pair formed by the gap rule may already satisfy a rupture test (e.g. a small V_br at
// δ close to 0.2 min R); the caller decides in which order the two tests are applied.
#pragma once
#include <cassert>
#include <cmath>
#include <cstddef>
#include <span>

namespace wetpack::water {

/// Which formation test decides that a pair of Voronoi neighbours holds a bridge.
enum class FormationRule {
  AuthorsGap,   ///< δ ≤ f·min(R_i,R_j) and V_w,i + V_w,j ≥ threshold, or δ ≤ 0 (default)
  StrictContact ///< δ ≤ 0 only (same as AuthorsGap with f = 0)
};

/// The authors' rupture cap: their bridges break at gap ≥ min(V_br^(1/3), this) [length].
inline constexpr double kAuthorsRuptureCap = 0.5;

/// Which rupture distance ends a bridge.
enum class RuptureRule {
  Paper,   ///< rupture when δ > (1 + θ/2) V_br^(1/3) (default)
  Authors, ///< rupture when δ ≥ min(V_br^(1/3), 0.5)
  Exact    ///< rupture when δ exceeds the exact (Young–Laplace) rupture gap (exact_bridge.hpp)
};

/// Defaults of the authors' formation rule (MODEL.md §2), used by WaterParams and its options.
inline constexpr double kDefaultFormationGap = 0.2;   ///< f in δ ≤ f min(R_i, R_j)
inline constexpr double kDefaultFormationWater = 0.1; ///< V_w,i + V_w,j threshold

/// True when a bridge forms between neighbours i and j.
/// @param gap          surface gap δ_ij = ℓ_ij − R_i − R_j (< 0 for overlap)
/// @param V_w_i, V_w_j cell water volumes
/// @param gap_factor   f of the authors' rule (≥ 0)
/// @param water_threshold minimum pair water V_w,i + V_w,j
bool forms_bridge(FormationRule rule, double gap, double R_i, double R_j, double V_w_i,
                  double V_w_j, double gap_factor = kDefaultFormationGap,
                  double water_threshold = kDefaultFormationWater);

/// Rupture distance of a bridge of volume V_br (≥ 0) and contact angle θ [rad].
double rupture_distance(RuptureRule rule, double V_br, double theta);

namespace detail {
/// The sign of gap − k cbrt(V) decided without the cube root where gap³ and k³ V lie more than
/// 1e-9 apart (cbrt is within an ulp of the exact root, so the computed comparison cannot differ
/// there): +1 when the gap is surely larger, −1 surely smaller, 0 undecided (close, or numbers
/// near the under- or overflow range, or not finite). k ≥ 1, gap > 0.
inline int cube_compare(double gap, double k, double V) {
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
bool ruptures_exact(double gap, double V_br, double theta, double R_i, double R_j);
} // namespace detail

/// True when the bridge breaks: δ > D_rupt (paper, exact) or δ ≥ D_rupt (authors).
/// Precondition for RuptureRule::Exact: use the overload with the radii.
/// The decision of rupture_distance's comparison, without the cube root where its outcome is
/// certain (the same answer bit for bit; inline: it runs on every bridge of every commit).
inline bool ruptures(RuptureRule rule, double gap, double V_br, double theta) {
  if (rule == RuptureRule::Authors) {
    if (gap >= kAuthorsRuptureCap && !std::isnan(V_br))
      return true; // min(cbrt V, cap) ≤ cap ≤ gap (a NaN volume never ruptures)
    if (gap < 0.0)
      return false; // min(cbrt V, cap) ≥ 0 > gap
    if (const int s = detail::cube_compare(gap, 1.0, V_br); s != 0)
      return s > 0;
  } else if (rule == RuptureRule::Paper) {
    const double k = 1.0 + 0.5 * theta;
    if (gap <= 0.0 && k >= 0.0)
      return false; // k cbrt V ≥ 0 ≥ gap
    if (k >= 1.0)
      if (const int s = detail::cube_compare(gap, k, V_br); s != 0)
        return s > 0;
  }
  const double d = rupture_distance(rule, V_br, theta);
  return rule == RuptureRule::Authors ? gap >= d : gap > d;
}

/// As above; the exact rule needs the grain radii (Derjaguin radius of the table).
inline bool ruptures(RuptureRule rule, double gap, double V_br, double theta, double R_i,
                     double R_j) {
  if (rule == RuptureRule::Exact)
    return detail::ruptures_exact(gap, V_br, theta, R_i, R_j);
  return ruptures(rule, gap, V_br, theta);
}

/// Bridge weight w_ij = R_i R_j (R_i + R_j) [length³].
double bridge_weight(double R_i, double R_j);

/// Cell i's share of bridge (i,j) in the homogenisation: s_bi = R_i / (R_i + R_j); s_bi+s_bj = 1.
double bridge_share(double R_i, double R_j);

/// One bridge as seen by the weight sum: its two cells and its weight w.
struct BridgeEnds {
  std::size_t i = 0, j = 0;
  double w = 0.0;
};

/// W_k = Σ_{b ∋ k} w_b for every cell k. `W` is overwritten; its size is the number of cells
/// and every index in `bridges` must be < W.size().
void sum_bridge_weights(std::span<const BridgeEnds> bridges, std::span<double> W);

/// A bridge volume and its derivatives with respect to the water of its two cells.
struct BridgeVolume {
  double V = 0.0;      ///< V_br = w (V_w,i/W_i + V_w,j/W_j)
  double dV_dVw_i = 0; ///< w / W_i
  double dV_dVw_j = 0; ///< w / W_j
};

/// Bridge volume from the cells' water. Precondition: W_i ≥ w > 0 and W_j ≥ w > 0 (the
/// bridge itself is part of both weight sums), which holds whenever W comes from
/// sum_bridge_weights over a list containing this bridge. (Inline: it runs once per bridge and
/// evaluation.)
inline BridgeVolume bridge_volume(double w, double V_w_i, double W_i, double V_w_j, double W_j) {
  assert(w > 0.0 && W_i >= w * (1.0 - 1e-12) && W_j >= w * (1.0 - 1e-12));
  BridgeVolume out;
  out.dV_dVw_i = w / W_i;
  out.dV_dVw_j = w / W_j;
  out.V = out.dV_dVw_i * V_w_i + out.dV_dVw_j * V_w_j;
  return out;
}

} // namespace wetpack::water
