// Settings of the coupled mechanics (issue "coupled mechanics"): how the grains respond to the
// capillary forces of the water state. Between hydraulic steps the DEM advances with the water
// held (operator splitting); `frozen` skips the DEM altogether (the paper's scenes).
#pragma once
#include <cstdint>
#include <string>
#include <string_view>

#include "wetpack/core/options.hpp"

namespace wetpack::mech {

enum class MechMode {
  Frozen,      ///< no DEM work at all: grains keep the packing's positions (default)
  Quasistatic, ///< after each accepted hydraulic step the DEM relaxes to rest
  Dynamic      ///< true time coupling: the DEM follows the hydraulic clock
};

MechMode parse_mech_mode(std::string_view name); ///< frozen | quasistatic | dynamic
std::string_view to_string(MechMode m);

/// The mechanical boundary: the periodic box at constant volume, or a servo on its lengths.
enum class BoxControl { Fixed, Stress };
/// The stress path of a stress-controlled box.
enum class StressPath {
  Isotropic, ///< every length servoed on the mean net stress
  Oedometric ///< Lx, Ly fixed, Lz servoed on σ_zz
};

struct MechParams {
  MechMode mode = MechMode::Frozen;
  double ke_threshold = 1e-12;      ///< rest: kinetic energy per grain below this [energy]
  std::int64_t max_substeps = 5000; ///< DEM steps per hydraulic step at most (counted)
  std::int64_t check_every = 25;    ///< DEM steps between kinetic-energy checks
  /// rest: largest unbalanced force of a grain ≤ this × mean contact force [-]
  double force_tolerance = 1e-3;
  double retess_fraction = 0.05; ///< re-tessellate beyond this × mean radius of motion [-]
  /// Also re-tessellate after every this many hydraulic steps while anything moved (0: off;
  /// the authors' code re-tessellates every 50 steps, whatever moved)
  std::int64_t retess_every = 0;
  bool friction_capillary = true; ///< bridge force raises the Coulomb limit μ (F_n + F_cap)
  /// Face-based air force (-mech_air_force faces; the authors' code has one, README): each face
  /// (i,j) of the last tessellation pushes grain i away from j by ½(Δu_i + Δu_j) A_ij.
  bool air_force = false;
  /// Relax the grains under the initial bridges before the first hydraulic step (-mech_settle);
  /// false starts the run from the packing as it was read, at rest with no contact history
  /// (as the authors' code does when restarted from a packing file alone).
  bool settle = true;
  double global_damping = 0.3; ///< Cundall damping of the relaxation [-]
  /// Grain density of the coupled mechanics' DEM (the packing's grains have density 1; the
  /// authors' code 6/π, a grain of unit diameter of unit mass) [mass/length³]
  double grain_density = 1.0;
  double fill_margin = 0.01; ///< after a re-tessellation S_i is kept ≤ 1 − this [-]
  /// -mech_overfill keep: a cell the re-tessellation overfilled keeps its water, as in the
  /// authors' code (only with -transport_limit_literal, whose pass drains such a cell and
  /// whose pressures read S clamped at 0.995); redistribute (false) moves the excess.
  bool overfill_keep = false;
  BoxControl box = BoxControl::Fixed;
  StressPath path = StressPath::Isotropic;
  double stress_target = 0.0;     ///< net stress to hold, compression positive [stress]
  double stress_tolerance = 1e-4; ///< rest also needs |stress − target| below this [stress]
  double servo_gain = 0.02;       ///< ε̇ = gain (σ − σ_target) [1/(stress·time)]
  double max_strain_rate = 1e-3;  ///< |ε̇| cap of the servo [1/time]
};

/// Reads -mech_* and -dem_friction_capillary (validated; one-line InputError naming the option).
MechParams read_mech_params(OptionReader& opts);

} // namespace wetpack::mech
