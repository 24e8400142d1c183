// Exact (Young–Laplace) capillary bridge between two spheres from a committed table
// (issue 13 part 2). The table (src/water/exact_bridge_table.inc, generated once by
// tools/make_bridge_table.cpp from young_laplace.hpp's shooting solver) holds, for equal
// spheres of radius R, the stable-branch force F/(γR), neck radius ρ/R and Laplace suction
// (u_a − u_w)R/γ on (ln v, u, θ), v = V/R³, u = 1 − √(1 − d/d_rupt), d = gap/R, and the
// rupture gap d_rupt(v, θ)/R (the largest gap with a stable meniscus).
//
// Unequal radii: Derjaguin reduction to equal spheres of R* = 2 R_i R_j / (R_i + R_j), exact
// at contact for vanishing volume (F → 4πγ cos θ R_i R_j/(R_i + R_j)); its error at finite
// volume is stated in README ("Exact bridges").
//
// Interpolation: tensor-product Catmull–Rom cubics (C¹) in (ln v, u, θ); ln d_rupt bicubic
// in (ln v, θ). Outside the table: v below 1e-7 is floored (force finite, ∂/∂V = 0), above 2
// clamped; θ clamped to [0°, 110°]; a gap beyond rupture (inside a hydraulic step, topology
// frozen) is clamped to the rupture point.
#pragma once

#include "wetpack/water/capillary_force.hpp"

namespace wetpack::water {

/// Exact bridge and the derivatives the Jacobian needs (θ in rad, F > 0 attraction).
struct ExactBridge {
  double F = 0.0, dF_dV = 0.0, dF_dtheta = 0.0, dF_dgap = 0.0;
  double neck = 0.0, dneck_dV = 0.0, dneck_dtheta = 0.0; ///< neck radius ρ [length]
  double suction = 0.0;     ///< Laplace suction u_a − u_w of the meniscus [pressure]
  double rupture_gap = 0.0; ///< largest stable gap for this V and θ [length]
};

/// Reduced radius R* = 2 R_i R_j / (R_i + R_j) of the Derjaguin reduction.
double exact_bridge_radius(double R_i, double R_j);

/// Table interpolation (no solve): see the file header.
ExactBridge exact_bridge(double R_i, double R_j, double gap, double V_br, double gamma,
                         double theta);

/// The force part of exact_bridge as a CapillaryForce (same layout as soulie_force).
CapillaryForce exact_force(double R_i, double R_j, double gap, double V_br, double gamma,
                           double theta);

/// Rupture gap of the exact law [length].
double exact_rupture_gap(double R_i, double R_j, double V_br, double theta);

} // namespace wetpack::water
