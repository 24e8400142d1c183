// Conduction ("wet") area A_ij of a bridge on its Voronoi face, used by the transport of
// paper eq. (10a) (MODEL.md §2). Two rules:
//
//  Authors (default): A = min(V_br^(2/3), A_face).
//  Toroidal: the bridge's neck cross-section π ρ2² in the toroidal (circle-arc meridian)
//    approximation for two equal spheres of radius R, surface gap D, filling angle β and
//    contact angle θ (Fisher 1926; Lian et al. 1993):
//      r1 = (R (1 − cos β) + D/2) / cos(β + θ),   ρ2 = R sin β − r1 (1 − sin(β + θ)),
//      V(β) = 2π[(a² + r1²) x_c − x_c³/3 − a (x_c r1 sin φ + r1² (π/2 − φ))]
//             − (2π/3) h² (3R − h),
//    with φ = β + θ, h = R(1 − cos β), x_c = h + D/2 = r1 cos φ, a = ρ2 + r1 (the volume of
//    revolution of the arc between the two contact lines, minus the two spherical caps).
//    V(β) = V_br is solved for β by a bracketed Newton iteration. For unequal radii the
//    equal-sphere formula is used with the harmonic radius R_eff = 2 R_i R_j / (R_i + R_j)
//    (the radius that gives the same Derjaguin contact force 2πγR_eff); this is an
//    approximation of ours, not from the paper. The toroid is concave only while
//    β + θ < π/2; outside (or when the volume is too small for the gap, so the neck would
//    close, ρ2 ≤ 0) the authors' rule is used. The switch is C¹: inside the concave range,
//    within kToroidBlendBand (in ln V) of either end, A = (1 − w) π ρ2² + w V^(2/3) with a
//    smoothstep weight w(ln V, θ); `fallback` is set whenever w > 0, for the caller to count.
//    The result is capped by A_face (the cross-section cannot exceed the face; that cap is a
//    kink, as in the authors' rule).
//
// Grain positions are frozen during a hydraulic step, so no derivative in the gap is given.
#pragma once
#include <cmath>

namespace wetpack::water {

/// Which conduction-area rule the transport uses.
enum class AreaRule {
  Authors,  ///< min(V_br^(2/3), A_face) (default)
  Toroidal, ///< π ρ2² of the toroidal bridge, authors' rule as fallback
  ExactNeck ///< π ρ² of the tabulated exact neck (exact_bridge.hpp), capped by A_face
};

/// Area and derivatives. dA_dV is 0 where A is capped by A_face or V_br ≤ 0.
struct ConductionArea {
  double A = 0.0;              ///< conduction area [length²]
  double dA_dV = 0.0;          ///< ∂A/∂V_br at fixed θ
  double dA_dtheta = 0.0;      ///< ∂A/∂θ at fixed V_br (toroidal only) [per rad]
  bool fallback = false;       ///< toroidal rule requested and the authors' rule has a share > 0
  double authors_weight = 0.0; ///< share w of the authors' rule in the toroidal blend [0, 1]
};

/// Authors' rule A = min(V_br^(2/3), A_face); V_br ≤ 0 gives A = 0 with zero derivative.
ConductionArea authors_conduction_area(double V_br, double A_face);

/// Toroidal geometry of a symmetric bridge between equal spheres and its β, θ derivatives.
struct ToroidalGeometry {
  double V = 0.0;            ///< bridge volume V(β)
  double dV_dbeta = 0.0;     ///< ∂V/∂β
  double dV_dtheta = 0.0;    ///< ∂V/∂θ
  double rho2 = 0.0;         ///< neck (gorge) radius ρ2
  double drho2_dbeta = 0.0;  ///< ∂ρ2/∂β
  double drho2_dtheta = 0.0; ///< ∂ρ2/∂θ
  double r1 = 0.0;           ///< meridian radius r1
};

/// Margin kept from the limit β + θ = π/2 [rad]: near it r1 → ∞ and the closed form loses
/// precision by cancellation, so the toroid counts as valid only for β + θ ≤ π/2 − margin.
inline constexpr double kToroidAngleMargin = 1e-3;

/// Width of the C¹ blend from the toroid to the authors' rule, in ln V_br: the authors' share
/// rises by a smoothstep from 0 at V_hi e^(−band) to 1 at V_hi (V_hi: the volume where
/// β + θ = π/2 − margin), and from 0 at V_lo e^(band) to 1 at V_lo (V_lo: the neck closes).
inline constexpr double kToroidBlendBand = 0.3;

/// Closed-form toroidal geometry for sphere radius R, surface gap D ≥ 0, contact angle θ and
/// filling angle β [rad]. Precondition: β + θ < π/2 (otherwise cos(β+θ) ≤ 0, not checked).
ToroidalGeometry toroidal_geometry(double R, double D, double theta, double beta);

/// Filling angle β with V(β) = V_br on the concave branch (ρ2 > 0, β + θ ≤ π/2 − margin),
/// or a negative value when no such toroid exists (V_br outside the valid range, θ too large).
double toroidal_filling_angle(double R, double D, double theta, double V_br);

/// Toroidal neck area π ρ2² (capped by A_face) with dA/dV_br and dA/dθ from the implicit
/// function theorem on V(β, θ) = V_br. gap < 0 (overlap) is treated as D = 0.
ConductionArea toroidal_conduction_area(double R_i, double R_j, double gap, double theta,
                                        double V_br, double A_face);

/// Dispatch on the rule.
ConductionArea conduction_area(AreaRule rule, double R_i, double R_j, double gap, double theta,
                               double V_br, double A_face);

namespace detail {
/// The authors' rule with (authors_conduction_area) or without its derivative.
template <bool Derivatives> ConductionArea authors_area(double V_br, double A_face) {
  ConductionArea out;
  if (!(V_br > 0.0))
    return out;
  const double a = std::cbrt(V_br * V_br);
  if (a < A_face) {
    out.A = a;
    if constexpr (Derivatives)
      out.dA_dV = (2.0 / 3.0) * a / V_br;
  } else {
    out.A = A_face;
  }
  return out;
}
/// conduction_area of the other rules with the derivatives dropped.
ConductionArea other_area_value(AreaRule rule, double R_i, double R_j, double gap, double theta,
                                double V_br, double A_face);
} // namespace detail

/// The area alone (A and `fallback`; the derivatives and authors_weight stay 0): the same A
/// bit for bit as conduction_area, without the derivative work of the authors' rule (the
/// other rules are evaluated whole and their derivatives dropped). Inline: it runs once per
/// bridge and explicit step.
inline ConductionArea conduction_area_value(AreaRule rule, double R_i, double R_j, double gap,
                                            double theta, double V_br, double A_face) {
  if (rule == AreaRule::Authors)
    return detail::authors_area<false>(V_br, A_face);
  return detail::other_area_value(rule, R_i, R_j, gap, theta, V_br, A_face);
}

} // namespace wetpack::water
