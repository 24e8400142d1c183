// Capillary bridge force between two spheres: the closed-form fit of Soulié et al. (2006)
// to Young–Laplace bridges, used by the paper as F^cap of eq. (2). Signs and the volume floor
// follow MODEL.md §2: F > 0 is attraction along the centre line.
//
//   F = π γ √(R_i R_j) [c + exp(a D / R2 + b)],   R2 = max(R_i, R_j),  D = max(gap, 0),
//   v = max(V_br / R2³, 1e-6),
//   a = −1.1 v^(−0.53),
//   b = (−0.148 ln v − 0.96) θ² − 0.0082 ln v + 0.48,
//   c = 0.0018 ln v + 0.078,            θ in radians.
//
// The fit was calibrated for v ≤ 0.05 and θ ≤ 50°; outside_calibration() flags bridges beyond
// that so a run can report how much of it relied on extrapolation.
#pragma once
#include <cmath>
#include <numbers>

namespace wetpack::water {

/// Floor applied to the reduced volume v = V_br / R2³ (the authors' value): a nearly dry bridge
/// keeps a finite force.
inline constexpr double kMinReducedVolume = 1e-6;
/// Soulié et al.'s calibration range: reduced volume V_br / R2³ up to this …
inline constexpr double kSoulieMaxReducedVolume = 0.05;
/// … and contact angles up to this [deg].
inline constexpr double kSoulieMaxAngleDeg = 50.0;

/// Capillary force and the partial derivatives a Newton Jacobian needs.
struct CapillaryForce {
  double F = 0.0;         ///< attractive force [force units: γ × length]; > 0 always
  double dF_dV = 0.0;     ///< ∂F/∂V_br; 0 where the volume floor is active
  double dF_dtheta = 0.0; ///< ∂F/∂θ [per radian]
  double dF_dgap = 0.0;   ///< ∂F/∂gap; 0 for gap < 0 (overlap: D is clamped to 0)
};

/// The per-pair constants of the law (they change only when the grains move, so a caller that
/// evaluates a fixed pair many times computes them once): R2 = max(R_i, R_j), R2³,
/// D = max(gap, 0), the prefactor π γ √(R_i R_j), and the gap itself.
struct SoulieConstants {
  double R2 = 0.0, R2_cubed = 0.0, D = 0.0, gap = 0.0, prefactor = 0.0;
};
SoulieConstants soulie_constants(double R_i, double R_j, double gap, double gamma);

/// The Soulié force at (V_br, θ) from the pair's constants: with the derivatives
/// (`Derivatives` = true, what soulie_force returns) or the force alone (false: the other
/// fields stay 0, and F is the same number bit for bit). One definition of the law for both.
template <bool Derivatives>
CapillaryForce soulie_force_at(const SoulieConstants& k, double V_br, double theta) {
  const double R2 = k.R2, R2_cubed = k.R2_cubed, D = k.D, prefactor = k.prefactor;
  const double v_raw = V_br / R2_cubed;
  const bool floored = !(v_raw > kMinReducedVolume);
  const double v = floored ? kMinReducedVolume : v_raw;
  const double ln_v = std::log(v);

  // a enters through a D / R2 alone, and dF/dgap for a gap ≥ 0. Where neither needs it (D = 0:
  // grains in contact, or every bridge with -bridge_force_gap contact) the pow is skipped;
  // a finite a times D = 0 adds ±0 to b, so e is the same number bit for bit.
  const bool need_a = D != 0.0 || (Derivatives && k.gap >= 0.0);
  const double a = need_a ? -1.1 * std::pow(v, -0.53) : 0.0;
  const double b_theta = -0.148 * ln_v - 0.96; // coefficient of θ²
  const double b = b_theta * theta * theta - 0.0082 * ln_v + 0.48;
  const double c = 0.0018 * ln_v + 0.078;
  const double e = std::exp(need_a ? a * D / R2 + b : b);

  CapillaryForce out;
  out.F = prefactor * (c + e);
  if constexpr (Derivatives) {
    if (!floored) {
      const double da_dv = 1.1 * 0.53 * std::pow(v, -1.53);
      const double db_dv = (-0.148 * theta * theta - 0.0082) / v;
      const double dc_dv = 0.0018 / v;
      const double dF_dv = prefactor * (dc_dv + e * (da_dv * D / R2 + db_dv));
      out.dF_dV = dF_dv / R2_cubed;
    }
    out.dF_dtheta = prefactor * e * 2.0 * b_theta * theta;
    out.dF_dgap = k.gap >= 0.0 ? prefactor * e * a / R2 : 0.0;
  }
  return out;
}

/// Reduced bridge volume v = V_br / max(R_i, R_j)³, *without* the floor.
double reduced_volume(double V_br, double R_i, double R_j);

/// Soulié et al. (2006) bridge force (paper eq. 2 with MODEL.md §2 conventions).
/// @param R_i, R_j  grain radii (> 0)
/// @param gap       surface gap δ = ℓ − R_i − R_j (negative for overlap; clamped to 0)
/// @param V_br      bridge water volume (≥ 0; values below the floor give the floored force)
/// @param gamma     surface tension (> 0)
/// @param theta     contact angle [rad]
/// At gap = 0 exactly the one-sided (gap → 0⁺) derivative is returned.
CapillaryForce soulie_force(double R_i, double R_j, double gap, double V_br, double gamma,
                            double theta);

/// Which capillary force law the bridges use.
enum class BridgeLaw {
  Soulie, ///< Soulié et al. (2006) closed-form fit (default, as in the paper)
  Exact   ///< tabulated Young–Laplace solution (exact_bridge.hpp)
};

/// Force of the chosen law (one interface for every caller; defined in exact_bridge.cpp).
CapillaryForce bridge_force(BridgeLaw law, double R_i, double R_j, double gap, double V_br,
                            double gamma, double theta);

/// True when (v, θ) is outside the range the Soulié fit was calibrated on:
/// v > 0.05 or θ > 50° (θ in radians). Used only for run statistics and a warning.
bool outside_calibration(double v, double theta);

} // namespace wetpack::water
