// Options of the coupled mechanics (mech_params.hpp).
#include "wetpack/mech/mech_params.hpp"

#include "wetpack/core/error.hpp"

namespace wetpack::mech {

MechMode parse_mech_mode(std::string_view name) {
  if (name == "frozen")
    return MechMode::Frozen;
  if (name == "quasistatic")
    return MechMode::Quasistatic;
  if (name == "dynamic")
    return MechMode::Dynamic;
  throw InputError("option -mech_mode: unknown mode '" + std::string(name) +
                   "' (choose frozen, quasistatic or dynamic)");
}

std::string_view to_string(MechMode m) {
  switch (m) {
  case MechMode::Frozen:
    return "frozen";
  case MechMode::Quasistatic:
    return "quasistatic";
  case MechMode::Dynamic:
    return "dynamic";
  }
  return "?";
}

MechParams read_mech_params(OptionReader& opts) {
  const MechParams d; // the defaults, defined once (mech_params.hpp)
  MechParams p;
  opts.section("Coupled mechanics");
  p.mode = parse_mech_mode(opts.choice(
      "mech_mode", std::string(to_string(d.mode)), {"frozen", "quasistatic", "dynamic"},
      "frozen: grains never move (no DEM work); quasistatic: the DEM relaxes to rest under the "
      "capillary forces after every hydraulic step; dynamic: the DEM follows the hydraulic "
      "clock (same time units)"));
  p.ke_threshold = opts.real("mech_ke_threshold", d.ke_threshold, "energy",
                             "quasistatic: rest when the kinetic energy per grain is below this",
                             Range::positive());
  p.max_substeps =
      opts.integer("mech_max_substeps", d.max_substeps,
                   "quasistatic: DEM steps per hydraulic step at most", IntRange{1, 1000000000});
  p.check_every =
      opts.integer("mech_check_every", d.check_every,
                   "quasistatic: DEM steps between kinetic-energy checks", IntRange{1, 1000000});
  p.force_tolerance = opts.real(
      "mech_force_tol", d.force_tolerance, "",
      "quasistatic: rest also needs the largest unbalanced force (|F|, |T|/R) of a grain below "
      "this times the mean contact force",
      Range::positive());
  p.retess_fraction = opts.real("mech_retess_fraction", d.retess_fraction, "",
                                "re-tessellate once a grain moved this fraction of the mean radius",
                                Range::positive());
  p.retess_every = opts.integer(
      "mech_retess_every", d.retess_every,
      "also re-tessellate after every this many hydraulic steps once a grain moved (0: only "
      "on -mech_retess_fraction; the authors' code: every 50 steps)",
      IntRange{0, 1000000000});
  if (p.mode == MechMode::Frozen && opts.was_set("mech_retess_every"))
    throw InputError("option -mech_retess_every has no effect with -mech_mode frozen");
  p.friction_capillary =
      opts.flag("dem_friction_capillary", d.friction_capillary,
                "the bridge force adds to the normal force of the Coulomb limit (YADE, Scholtes "
                "et al.); the authors' code leaves it off");
  p.air_force = opts.choice("mech_air_force", "none", {"none", "faces"},
                            "none: the entrapped air acts through sigma_air only (MODEL.md); "
                            "faces: each Voronoi face pushes its two grains apart by "
                            "(du_i + du_j)/2 A_ij (after the authors' code)") == "faces";
  p.settle = opts.flag("mech_settle", d.settle,
                       "relax the grains under the initial bridges before the first hydraulic "
                       "step (false: start from the packing as read, as the authors' code does)");
  p.global_damping = opts.real("mech_damping", d.global_damping, "",
                               "Cundall global damping of the quasistatic relaxation, in [0, 1)",
                               Range{0.0, 1.0, false, true});
  p.grain_density = opts.real("mech_grain_density", d.grain_density, "mass/length^3",
                              "grain density of the moving grains (the authors' code: 6/pi = "
                              "1.909859, a grain of unit diameter of unit mass)",
                              Range{0.0, 1e6, true, true});
  if (p.mode == MechMode::Frozen && opts.was_set("mech_grain_density"))
    throw InputError("option -mech_grain_density has no effect with -mech_mode frozen");
  p.fill_margin = opts.real(
      "mech_fill_margin", d.fill_margin, "",
      "after a re-tessellation a cell keeps at most (1 - this) of its void; the excess moves to "
      "its neighbours",
      Range{0.0, 1.0, true, true});
  p.overfill_keep =
      opts.choice("mech_overfill", "redistribute", {"redistribute", "keep"},
                  "a cell a re-tessellation overfilled: redistribute its excess to its neighbours "
                  "(-mech_fill_margin), or keep it, as the authors' code does (needs "
                  "-transport_limit_literal)") == "keep";
  const std::string box = opts.choice(
      "mech_box", "fixed", {"fixed", "stress"},
      "fixed: periodic box at constant volume (the paper); stress: servo-controlled box lengths");
  p.box = box == "stress" ? BoxControl::Stress : BoxControl::Fixed;
  const std::string path =
      opts.choice("mech_stress_path", "isotropic", {"isotropic", "oedometric"},
                  "stress-controlled box: isotropic (every length on the mean stress) or "
                  "oedometric (Lx, Ly fixed, Lz on sigma_zz)");
  p.path = path == "oedometric" ? StressPath::Oedometric : StressPath::Isotropic;
  p.stress_target =
      opts.real("mech_stress_target", d.stress_target, "pressure",
                "stress-controlled box: net stress to hold (compression positive)", Range::any());
  p.stress_tolerance = opts.real("mech_stress_tol", d.stress_tolerance, "pressure",
                                 "stress-controlled box: rest needs |stress - target| below this",
                                 Range::positive());
  p.servo_gain =
      opts.real("mech_servo_gain", d.servo_gain, "1/(pressure time)",
                "stress-controlled box: strain rate per unit stress error", Range::positive());
  p.max_strain_rate =
      opts.real("mech_max_strain_rate", d.max_strain_rate, "1/time",
                "stress-controlled box: largest strain rate of the servo", Range::positive());
  for (const char* name : {"mech_stress_target", "mech_stress_path", "mech_stress_tol",
                           "mech_servo_gain", "mech_max_strain_rate"})
    if (opts.was_set(name) && p.box == BoxControl::Fixed)
      throw InputError(std::string("option -") + name +
                       " needs -mech_box stress (the box is fixed)");
  if (p.box == BoxControl::Stress && p.mode == MechMode::Frozen)
    throw InputError("option -mech_box stress needs moving grains (-mech_mode quasistatic or "
                     "dynamic; frozen grains do not follow a servo)");

  return p;
}

} // namespace wetpack::mech
