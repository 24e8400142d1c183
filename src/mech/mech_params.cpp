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
      "capillary forces after every hydraulic step"));
  p.ke_threshold = opts.real("mech_ke_threshold", d.ke_threshold, "energy",
                             "quasistatic: rest when the kinetic energy per grain is below this",
                             Range::positive());
  p.max_substeps =
      opts.integer("mech_max_substeps", d.max_substeps,
                   "quasistatic: DEM steps per hydraulic step at most", IntRange{1, 1000000000});
  p.check_every =
      opts.integer("mech_check_every", d.check_every,
                   "quasistatic: DEM steps between kinetic-energy checks", IntRange{1, 1000000});
  p.retess_fraction = opts.real("mech_retess_fraction", d.retess_fraction, "",
                                "re-tessellate once a grain moved this fraction of the mean radius",
                                Range::positive());
  p.friction_capillary =
      opts.flag("dem_friction_capillary", d.friction_capillary,
                "the bridge force adds to the normal force of the Coulomb limit (YADE, Scholtes "
                "et al.); the authors' code leaves it off");
  p.global_damping = opts.real("mech_damping", d.global_damping, "",
                               "Cundall global damping of the quasistatic relaxation, in [0, 1)",
                               Range{0.0, 1.0, false, true});
  const std::string box = opts.choice(
      "mech_box", "fixed", {"fixed", "stress"},
      "fixed: periodic box at constant volume (the paper); stress: servo-controlled box");
  const double target =
      opts.real("mech_stress_target", 0.0, "pressure",
                "stress-controlled box: target stress (compression positive)", Range::any());
  if (opts.was_set("mech_stress_target") && box == "fixed")
    throw InputError("option -mech_stress_target needs -mech_box stress (the box is fixed)");
  if (box == "stress")
    throw InputError("option -mech_box stress: the stress-controlled box is not implemented in "
                     "this version (only -mech_box fixed)");
  (void)target;
  if (p.mode == MechMode::Dynamic)
    throw InputError("option -mech_mode dynamic: the time-coupled mode is not implemented in this "
                     "version (use frozen or quasistatic)");
  return p;
}

} // namespace wetpack::mech
