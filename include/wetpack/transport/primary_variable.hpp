// The implicit solve's unknown per cell (README "The unknown"). With "volume" the SNES
// solves for the water volume V itself. With "air" a cell above the air-entrapment saturation
// S_rc is solved for a variable linear in its entrapped-air pressure (eq. 4,
// Δu = u_a (S − S_rc)/(1 − S)) instead: the barrier 1/(1 − S) that makes Newton crawl in the
// cells the inflow holds near S = 1 becomes a straight line, and S < 1 holds for every finite
// value. Below S_rc the unknown is V, bit for bit.
//
//   y = V                                        for s = V / V_void ≤ S_rc,
//   y = V_void (S_rc + (1 − S_rc) w),  w = (s − S_rc)/(1 − s) = Δu / u_a,   above;
//   inverse: s = (S_rc + w)/(1 + w),  w = (y / V_void − S_rc)/(1 − S_rc);   dV/dy = 1/(1 + w)².
//
// The map is continuous with a continuous first derivative (dV/dy = 1 on both sides of S_rc),
// strictly increasing, and sends (−∞, ∞) onto (−∞, V_void).
#pragma once

namespace wetpack::transport {

struct PrimaryMap {
  double s_rc = 0.98;

  /// The unknown of a cell with water V and void volume Vv (V < Vv).
  double to_unknown(double V, double Vv) const {
    if (!(V > s_rc * Vv))
      return V;
    const double s = V / Vv;
    return Vv * (s_rc + (1.0 - s_rc) * (s - s_rc) / (1.0 - s));
  }
  /// The water of a cell with unknown y.
  double to_water(double y, double Vv) const {
    if (!(y > s_rc * Vv))
      return y;
    const double w = (y / Vv - s_rc) / (1.0 - s_rc);
    return Vv * (s_rc + w) / (1.0 + w);
  }
  /// dV/dy at unknown y.
  double slope(double y, double Vv) const {
    if (!(y > s_rc * Vv))
      return 1.0;
    const double w = (y / Vv - s_rc) / (1.0 - s_rc);
    return 1.0 / ((1.0 + w) * (1.0 + w));
  }
};

} // namespace wetpack::transport
