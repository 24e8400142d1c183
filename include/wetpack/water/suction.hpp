// Water potential (suction ψ = u_a − u_w, positive when dry), paper eq. (7) as fixed by
// MODEL.md §3.
//
// Per cell:  ψ_i = [ (1/(3 V_cell,i)) Σ_{b∋i} s_bi F_b ℓ_b − Δu_i ] / S_i,
//            s_bi = R_i/(R_i+R_j), S_i = V_w,i / V_void,i, Δu_i from eq. (4);
//            a cell with no bridge: ψ_i = −Δu_i / S_i (0 when S_i = 0).
// Sample:    ψ = [ (1/(3 V_box)) Σ_b F_b ℓ_b − (1/V_box) Σ_i Δu_i V_cell,i ] / S_r,
//            normalised ψ̄ = ψ d̄ / γ.
// The two are tied by Σ_i V_cell,i S_i ψ_i = V_box S_r ψ when Σ_i V_cell,i = V_box.
#pragma once
#include <cstddef>
#include <span>

#include "wetpack/water/bridge_rules.hpp"
#include "wetpack/water/capillary_force.hpp"
#include "wetpack/water/contact_angle.hpp"
#include "wetpack/water/entrapped_air.hpp"

namespace wetpack::water {

/// Volumes of one cell (all > 0 except V_w ≥ 0).
struct CellWater {
  double V_cell = 0.0; ///< Voronoi cell volume
  double V_void = 0.0; ///< V_cell − V_grain
  double V_w = 0.0;    ///< water volume (S = V_w / V_void)
};

/// One bridge of the cell, seen from the cell ("self"). The force derivatives are *total*
/// derivatives with respect to the two cells' water, including the volume split, and, when
/// the contact angle depends on the water through eq. (3), the chain through θ (use
/// bridge_force_water_gradient to build them).
struct BridgeTerm {
  double F = 0.0;            ///< capillary force (> 0 attractive)
  double ell = 0.0;          ///< centre distance ℓ_b
  double share = 0.5;        ///< s_bi = R_self / (R_self + R_other)
  double dF_dVw_self = 0.0;  ///< dF/dV_w,self
  double dF_dVw_other = 0.0; ///< dF/dV_w,other
  std::size_t other = 0;     ///< index of the other cell (passed through for the caller)
};

/// Total derivatives of a bridge force with respect to the water of its cells i and j.
struct ForceWaterGradient {
  double dF_dVw_i = 0.0;
  double dF_dVw_j = 0.0;
};

/// dF/dV_w,k = ∂F/∂V_br · ∂V_br/∂V_w,k + ∂F/∂θ · ∂θ/∂ΔX · ∂ΔX/∂V_w,k for k = i, j.
/// @param force      soulie_force at (V_br, θ^{n+1})
/// @param volume     bridge_volume of the bridge (oriented i → j)
/// @param angle      update_contact_angle result (dtheta_dX = 0 for a fixed angle)
/// @param driver     angle driver: ∂ΔX/∂V_w,k = ∂V_br/∂V_w,k (Bridge) or 1 (Pair)
ForceWaterGradient bridge_force_water_gradient(const CapillaryForce& force,
                                               const BridgeVolume& volume, const AngleUpdate& angle,
                                               AngleDriver driver);

/// Suction of one cell and its derivative with respect to the cell's own water.
struct CellSuction {
  double psi = 0.0;           ///< ψ_i
  double dpsi_dVw_self = 0.0; ///< ∂ψ_i/∂V_w,i (through S_i, Δu_i and the bridge forces)
};

/// Per-cell suction with its sparse gradient.
/// @param cell       the cell's volumes
/// @param air        Δu_i and ∂Δu_i/∂S_i at S_i (entrapped_air_pressure)
/// @param bridges    the cell's bridges (may be empty)
/// @param dpsi_dVw_other  output, size ≥ bridges.size(): entry b receives ∂ψ_i/∂V_w,other(b)
///                   (entries of bridges to the same other cell must be added by the caller)
/// At S_i = 0: ψ_i = 0 without bridges, +infinity with bridges (MODEL.md §3 barrier; the
/// transport keeps S_i > 0 in bridged cells); derivatives are then 0.
CellSuction cell_suction(const CellWater& cell, const AirPressure& air,
                         std::span<const BridgeTerm> bridges, std::span<double> dpsi_dVw_other);

/// The weight of bridge b in cell i's capillary term T = Σ_b weight_b F_b:
/// weight_b = s_bi ℓ_b / (3 V_cell,i) (a constant of the face, computed once per graph by a
/// caller that evaluates the same cell many times; cell_suction uses the same expression).
double capillary_weight(double V_cell, double share, double ell);

/// ψ_i alone from the capillary term T (Σ_b weight_b F_b in the cell's bridge order), the air
/// pressure Δu_i and S_i, as cell_suction computes it (the same number bit for bit).
/// `bridged`: the cell has a bridge (a dry bridged cell has ψ = +infinity).
double cell_suction_value(double T, double du, double S, bool bridged);

/// Same, computing Δu_i from eq. (4) with S_rc and u_a.
CellSuction cell_suction(const CellWater& cell, double S_rc, double u_a,
                         std::span<const BridgeTerm> bridges, std::span<double> dpsi_dVw_other);

/// Sample suction from the two sums of eq. (7):
/// @param sum_F_ell      Σ_b F_b ℓ_b over all bridges of the sample
/// @param sum_du_V_cell  Σ_i Δu_i V_cell,i over all cells
/// @param V_box          sample volume (= Σ V_cell)
/// @param S_r            sample saturation Σ V_w / Σ V_void (> 0)
double sample_suction(double sum_F_ell, double sum_du_V_cell, double V_box, double S_r);

/// Normalised suction ψ̄ = ψ d̄ / γ (d̄ mean grain diameter).
double normalised_suction(double psi, double d_mean, double gamma);

} // namespace wetpack::water
