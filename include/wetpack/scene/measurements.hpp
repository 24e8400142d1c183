// Comparison of a simulated retention loop with measured data (paper §"Comparison with
// experiments", Table 2; MODEL.md §7).
//
// Normalisation, as in the paper's Fig. 4(d):
//   ψ̄     = ψ d̄ / γ                              (normalised suction)
//   ψ     = h ρ g                                (suction from matric head h, g = 9.81 m/s²)
//   S_eff = (Θ − Θ_min) / (Θ_max − Θ_min)        (effective saturation from water content)
// The simulated loop is dimensionless (no gravity), so one run serves every Table 2 material:
// ψ = ψ̄ γ / d̄ and head = ψ / (ρ g) convert it back (psi_si, head_m).
//
// Per-branch agreement is the Pearson correlation r_c between measured ψ̄ and the simulated
// branch interpolated (linearly in S) at the measured S_eff.
//
// Measured-data CSV format (read_measurements):
//   - Lines whose first non-blank character is '#' are comments; blank lines are skipped.
//   - The first other line is the header: comma-separated column names (surrounding blanks
//     are ignored, names are case-sensitive). Every following line is one measured point
//     with as many fields as the header.
//   - Exactly one suction column:  `psi`     suction ψ [Pa], positive in an unsaturated sample
//                                  `head`    matric (suction) head h [m of liquid], ψ = h ρ g
//                                  `psi_bar` already normalised ψ̄ = ψ d̄ / γ [-]
//   - Exactly one water column:    `S`       effective saturation S_eff [-], used as is
//                                  `Theta`   volumetric water content Θ [-], normalised with
//                                            the Θ_min and Θ_max given to read_measurements
//   - `branch`: `wetting` or `drainage` (case-insensitive).
//   - Other columns are ignored. Values of the columns used must be finite numbers.
//   Example:
//     # Heinse et al. (2007), Mix
//     head,Theta,branch
//     0.12,0.71,drainage
//     0.05,0.40,wetting
#pragma once

#include <span>
#include <string>
#include <vector>

namespace wetpack::scene {

/// Gravitational acceleration used to turn a matric head into a suction [m/s²].
inline constexpr double kGravity = 9.81;

/// Branch codes of MeasuredPoint::branch.
inline constexpr int kWetting = +1;
inline constexpr int kDrainage = -1;

/// One measured point, normalised: S_eff [-], ψ̄ = ψ d̄/γ [-], branch kWetting or kDrainage.
struct MeasuredPoint {
  double S_eff;
  double psi_bar;
  int branch; ///< +1 wetting, -1 drainage
};

/// Properties of an experimental system (paper Table 2), SI units.
struct Material {
  std::string name;     ///< identifier, e.g. "heinse_mix"
  double rho;           ///< liquid density [kg/m³]
  double gamma;         ///< surface tension [N/m]
  double d_mean;        ///< effective grain diameter d̄ [m]
  double theta_min_deg; ///< receding contact angle [deg]
  double theta_max_deg; ///< advancing contact angle [deg]
};

/// A simulated branch: saturation S_r and normalised suction ψ̄, paired by index, any order.
struct Branch {
  std::vector<double> S, psi_bar;
};

/// Reads the measured-data CSV at `path` (format in the file header above) and normalises it
/// with `material` (ρ for `head`, γ and d̄ for `psi`/`head`) and Θ_min/Θ_max (used only for a
/// `Theta` column, then Θ_max > Θ_min is required).
/// Throws InputError "PATH: ..." when the file cannot be read, has no header or no rows, or
/// the columns are missing or ambiguous; "PATH:LINE: ..." for a malformed row (wrong field
/// count, non-numeric or non-finite value, unknown branch).
std::vector<MeasuredPoint> read_measurements(const std::string& path, const Material& material,
                                             double Theta_min, double Theta_max);

/// Pearson correlation between the measured ψ̄ of the points of `measured` on `branch`
/// (kWetting or kDrainage) and the simulated ψ̄ interpolated linearly at their S_eff.
/// The simulated branch is sorted by S (non-finite pairs dropped, equal S averaged); only
/// measured points with S_eff inside [min S, max S] count. Returns NaN when fewer than
/// 3 points count, the simulated branch has fewer than 2 distinct S, or either series is
/// constant. Throws std::invalid_argument when S and psi_bar differ in length.
double branch_correlation(const Branch& simulated, std::span<const MeasuredPoint> measured,
                          int branch);

/// The seven systems of the paper's Table 2: heinse_profile, heinse_turface, heinse_mix,
/// dury_water, dury_butanol2, dury_butanol6, culligan_soltrol. The oil–water angles are
/// Table 2's 72–105° (Fig. 6's caption says 70–100°).
std::vector<Material> table2_materials();

/// The Table 2 material called `name`; throws InputError listing the valid names otherwise.
/// The reference stays valid for the life of the program.
const Material& find_material(const std::string& name);

/// Suction [Pa] from normalised suction: ψ = ψ̄ γ / d̄.
double psi_si(double psi_bar, const Material& material);

/// Matric head [m of liquid] from normalised suction: h = ψ / (ρ g), g = kGravity.
double head_m(double psi_bar, const Material& material);

/// Normalised suction from suction [Pa]: ψ̄ = ψ d̄ / γ (inverse of psi_si).
double psi_bar_from_si(double psi, const Material& material);

} // namespace wetpack::scene
