// Exact (axisymmetric Young–Laplace) liquid bridge between two equal spheres, by shooting
// (Lian, Thornton & Adams 1993; Willett et al. 2000). Reduced units: sphere radius R = 1,
// surface tension γ = 1; a bridge between unequal spheres uses R* = 2 R_i R_j / (R_i + R_j)
// (Derjaguin reduction, see exact_bridge.hpp), whose error solve_beta_unequal (the asymmetric
// profile, shot from one sphere to the other) measures.
//
// Meridian y(x) of the free surface, tangent inclination ψ (y' = tan ψ), reduced suction
// h = (u_a − u_w) R / γ (constant along the surface):
//   dψ/dx = 1/y + h / cos ψ   (mean curvature 1/r_meridian − 1/(y √(1+y'²)) = h).
// The half profile is integrated in arc length from the contact line on the right sphere
// (centre x = 1 + d/2, filling angle β: x_c = 1 + d/2 − cos β, y_c = sin β,
// ψ_c = π/2 − β − θ) toward the mid-plane x = 0; h is shot so that ψ = 0 there (symmetry).
//   Volume  V = 2 [π ∫₀^{x_c} y² dx − π h_c² (3 − h_c)/3],  h_c = 1 − cos β.
//   Force   F = 2π y_n + π y_n² h  (gorge method at the neck y_n = y(0); > 0 attraction).
// At fixed gap d and θ, V(β) has a minimum V_min(d) at β*(d); bridges with β > β* are the
// stable (larger-neck) branch, and the largest gap with a stable meniscus of volume V is the
// d at which V_min(d) = V (rupture gap).
#pragma once
#include <limits>

namespace wetpack::water::young_laplace {

/// One solved bridge profile (reduced units R = γ = 1). ok = false when no profile exists.
struct Profile {
  bool ok = false;
  double beta = 0.0; ///< filling angle [rad]
  double h = 0.0;    ///< reduced suction (u_a − u_w) R/γ
  double V = 0.0;    ///< bridge volume / R³
  double F = 0.0;    ///< attractive force / (γ R)
  double neck = 0.0; ///< neck radius / R
};

/// Profile for filling angle β, gap d ≥ 0 (in R) and contact angle θ [rad]: shoots h,
/// starting from h_guess (NaN: the toroidal estimate).
Profile solve_beta(double beta, double d, double theta,
                   double h_guess = std::numeric_limits<double>::quiet_NaN());

/// Profile between unequal spheres of radii 1 and rho (reduced by the first radius): filling
/// angle beta1 on the first, gap d, contact angle θ on both. The meridian is shot from the
/// first sphere's contact line to the second sphere, where h makes the contact angle θ again
/// (no mid-plane symmetry). F is the axial force through the plane x = 0 between the spheres,
/// 2π y₀ cos ψ₀ + π y₀² h; `neck` holds y₀ there (not the narrowest radius when rho < 1);
/// V excludes both spherical caps. The second filling angle goes to *beta2 if given. For
/// rho = 1 it is solve_beta's bridge. Used to measure the error of the Derjaguin reduction.
Profile solve_beta_unequal(double beta1, double d, double theta, double rho,
                           double* beta2 = nullptr);

/// Stable-branch bridge of volume v at gap d: ok = false above the rupture gap.
/// beta_fold (optional, > 0): the fold's filling angle at d if known (skips its search).
Profile solve_volume(double v, double d, double theta, double beta_fold = -1.0);

/// Minimum volume and its filling angle of a bridge at gap d > 0 (the fold).
struct Fold {
  bool ok = false;
  double beta = 0.0, V = 0.0;
};
Fold fold(double d, double theta);

/// Rupture gap (largest d with a stable meniscus) of volume v, by bisection on fold(d).
double rupture_gap(double v, double theta);

} // namespace wetpack::water::young_laplace
