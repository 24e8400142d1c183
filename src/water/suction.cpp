// Per-cell and sample suction, paper eq. (7) (MODEL.md §3); see suction.hpp.
#include "wetpack/water/suction.hpp"

#include <cassert>
#include <limits>

namespace wetpack::water {

ForceWaterGradient bridge_force_water_gradient(const CapillaryForce& force,
                                               const BridgeVolume& volume, const AngleUpdate& angle,
                                               AngleDriver driver) {
  const double dF_dX = force.dF_dtheta * angle.dtheta_dX;
  const double dX_dVw_i = driver == AngleDriver::Pair ? 1.0 : volume.dV_dVw_i;
  const double dX_dVw_j = driver == AngleDriver::Pair ? 1.0 : volume.dV_dVw_j;
  return {force.dF_dV * volume.dV_dVw_i + dF_dX * dX_dVw_i,
          force.dF_dV * volume.dV_dVw_j + dF_dX * dX_dVw_j};
}

CellSuction cell_suction(const CellWater& cell, const AirPressure& air,
                         std::span<const BridgeTerm> bridges, std::span<double> dpsi_dVw_other) {
  assert(dpsi_dVw_other.size() >= bridges.size());
  for (std::size_t b = 0; b < bridges.size(); ++b)
    dpsi_dVw_other[b] = 0.0;
  const double S = cell.V_w / cell.V_void;
  CellSuction out;
  if (!(S > 0.0)) {
    out.psi = cell_suction_value(0.0, air.du, S, !bridges.empty());
    return out;
  }
  // Capillary term T = (1/(3 V_cell)) Σ s F ℓ and its water derivatives.
  double T = 0.0, dT_dself = 0.0;
  for (std::size_t b = 0; b < bridges.size(); ++b) {
    const BridgeTerm& t = bridges[b];
    const double weight = capillary_weight(cell.V_cell, t.share, t.ell);
    T += weight * t.F;
    dT_dself += weight * t.dF_dVw_self;
    dpsi_dVw_other[b] = weight * t.dF_dVw_other / S;
  }
  const double dS_dVw = 1.0 / cell.V_void;
  const double numerator = T - air.du;
  out.psi = cell_suction_value(T, air.du, S, !bridges.empty());
  out.dpsi_dVw_self = (dT_dself - air.ddu_dS * dS_dVw) / S - numerator / (S * S) * dS_dVw;
  return out;
}

double capillary_weight(double V_cell, double share, double ell) {
  return 1.0 / (3.0 * V_cell) * share * ell;
}

double cell_suction_value(double T, double du, double S, bool bridged) {
  if (!(S > 0.0))
    return bridged ? std::numeric_limits<double>::infinity() : 0.0;
  return (T - du) / S;
}

CellSuction cell_suction(const CellWater& cell, double S_rc, double u_a,
                         std::span<const BridgeTerm> bridges, std::span<double> dpsi_dVw_other) {
  const AirPressure air = entrapped_air_pressure(cell.V_w / cell.V_void, S_rc, u_a);
  return cell_suction(cell, air, bridges, dpsi_dVw_other);
}

double sample_suction(double sum_F_ell, double sum_du_V_cell, double V_box, double S_r) {
  return (sum_F_ell / (3.0 * V_box) - sum_du_V_cell / V_box) / S_r;
}

double normalised_suction(double psi, double d_mean, double gamma) {
  return psi * d_mean / gamma;
}

} // namespace wetpack::water
