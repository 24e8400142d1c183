// Contact-angle dynamics, paper eq. (3): θ̇ = α V̇_br / R_eff³, θ_min ≤ θ ≤ θ_max,
// R_eff = 2 R_i R_j / (R_i + R_j), in the incremental clamped form of MODEL.md §2:
//
//   θ^{n+1} = clamp(θ^n + α ΔX / R_eff³, θ_min, θ_max),
//
// ΔX = V_br^{n+1} − V_br^n (paper driver, default) or Δ(V_w,i + V_w,j) (authors' driver,
// about n ≈ 9 times stronger, n = bridges per cell). θ in radians, α dimensionless.
#pragma once
#include <algorithm>

namespace wetpack::water {

/// What drives the contact angle.
enum class AngleDriver {
  Bridge, ///< ΔX = change of the bridge volume V_br (paper eq. 3; default)
  Pair    ///< ΔX = change of the pair's cell water V_w,i + V_w,j (authors' code)
};

/// Effective radius R_eff = 2 R_i R_j / (R_i + R_j) (harmonic mean of the radii).
double effective_radius(double R_i, double R_j);

/// Updated angle and its derivative with respect to the driver increment ΔX.
struct AngleUpdate {
  double theta = 0.0;     ///< θ^{n+1} [rad]
  double dtheta_dX = 0.0; ///< α / R_eff³ strictly inside (θ_min, θ_max); 0 when clamped
};

/// One clamped step of eq. (3). θ^n is itself clamped first (a re-formed bridge restarts at
/// θ_min, and θ^n outside the range is treated as the nearest limit). The clamp is active
/// (derivative 0) when the unclamped value is < θ_min or ≥ θ_max (the right derivative at
/// the clamps), and θ_min = θ_max gives a fixed angle with zero derivative.
/// @param dX  driver increment (see AngleDriver), volume units
/// Precondition: θ_min ≤ θ_max, α ≥ 0, R_i, R_j > 0.
AngleUpdate update_contact_angle(double theta_n, double dX, double R_i, double R_j, double alpha,
                                 double theta_min, double theta_max);

/// The pair's rate α / R_eff³ of eq. (3) (a constant of the pair: computed once per pair by a
/// caller that updates the same pair many times).
double angle_rate(double R_i, double R_j, double alpha);
/// update_contact_angle with the pair's rate given (update_contact_angle is this with
/// angle_rate(R_i, R_j, α); the same numbers bit for bit).
inline AngleUpdate update_contact_angle_at(double theta_n, double dX, double rate, double theta_min,
                                           double theta_max) {
  const double start = std::clamp(theta_n, theta_min, theta_max);
  const double trial = start + rate * dX;
  AngleUpdate out;
  // At exactly θ_min (e.g. dX = 0 from a bridge resting at θ_min) the right derivative is
  // returned: every driver increases with the water (∂ΔX/∂V_w > 0), so this is the derivative
  // a forward difference sees, and the one a wetting Newton step needs. A fixed angle
  // (θ_min = θ_max) never moves.
  if (theta_min == theta_max) {
    out.theta = theta_min;
  } else if (trial < theta_min) {
    out.theta = theta_min;
  } else if (trial >= theta_max) {
    out.theta = theta_max;
  } else {
    out.theta = trial;
    out.dtheta_dX = rate;
  }
  return out;
}

/// Driver increment ΔX and its derivatives with respect to the two cells' water.
struct AngleDriverIncrement {
  double dX = 0.0;
  double dX_dVw_i = 0.0;
  double dX_dVw_j = 0.0;
};

/// ΔX for the chosen driver. For Bridge: ΔX = V_br^{n+1} − V_br^n with ∂ΔX/∂V_w,i =
/// dVbr_dVw_i (from bridge_volume); for Pair: ΔX = (V_w,i+V_w,j)^{n+1} − (V_w,i+V_w,j)^n with
/// unit derivatives. V_br^n must be rebuilt with the current topology (MODEL.md §2).
inline AngleDriverIncrement angle_driver_increment(AngleDriver driver, double V_br_new,
                                                   double V_br_old, double dVbr_dVw_i,
                                                   double dVbr_dVw_j, double pair_water_new,
                                                   double pair_water_old) {
  if (driver == AngleDriver::Pair)
    return {pair_water_new - pair_water_old, 1.0, 1.0};
  return {V_br_new - V_br_old, dVbr_dVw_i, dVbr_dVw_j};
}

} // namespace wetpack::water
