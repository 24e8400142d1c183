// Options of the water transport and their validation.
#include "wetpack/transport/transport_params.hpp"

#include <cmath>

#include <petscsys.h>

#include <string>

#include "wetpack/core/error.hpp"
#include "wetpack/core/format.hpp"
#include "wetpack/core/petsc_error.hpp"

namespace wetpack::transport {

namespace {

/// The capdem limiters (flux_limits.hpp): -transport_limit and its settings.
void read_flux_limits(OptionReader& opts, FluxLimits& L) {
  L.on = opts.flag(
      "transport_limit", false,
      "the authors' explicit-code limiters as smooth flux limiters (capdem scene; not conservative "
      "of the unlimited model's fluxes, but water is conserved exactly)");
  L.link_cap = opts.real("transport_limit_link", L.link_cap, "volume/time",
                         "limiter: |Q| of one face saturates here", Range::positive());
  const auto fill =
      opts.reals("transport_limit_fill", {L.fill_begin, L.fill_end}, "",
                 "limiter: inflow into a cell is switched off between these saturations S0,S1",
                 Range::open_unit());
  if (fill.size() != 2 || !(fill[0] < fill[1]))
    throw InputError(
        "option -transport_limit_fill needs two saturations S0,S1 with 0 < S0 < S1 < 1");
  L.fill_begin = fill[0];
  L.fill_end = fill[1];
  L.floor = opts.real("transport_limit_floor", L.floor, "volume",
                      "limiter: boundary outflow stops at this cell water", Range::non_negative());
  L.floor_band = opts.real("transport_limit_floor_band", L.floor_band, "volume",
                           "limiter: the outflow switch opens over this much water above the floor",
                           Range::positive());
  L.blend = opts.real("transport_limit_blend", L.blend, "volume/time",
                      "limiter: flux scale over which the receiving cell's switch takes over",
                      Range::positive());
  L.literal = opts.flag(
      "transport_limit_literal", false,
      "the authors' limiters taken literally instead (CapDEM's pass, pair by pair in grain-id "
      "order: hard link cap, giver floor, receiver cap at the fill end, boundary inflow cut "
      "back there with the excess destroyed; explicit scheme, one rank; replaces "
      "-transport_limit)");
  if (L.literal)
    L.on = false; // the pass limits the unlimited fluxes
}

} // namespace

TransportParams read_transport_params(OptionReader& opts) {
  TransportParams p;
  const TransportParams d; // the defaults, defined once (transport_params.hpp)
  opts.section("Water transport");
  p.K0 = opts.real("transport_K0", d.K0, "1/(pressure time)",
                   "conductivity K0 per unit wet area (Table 1)", Range::positive());
  p.rho_g = opts.real("transport_rho_g", d.rho_g, "pressure/length",
                      "rho g of the water (0: no gravity)", Range::non_negative());
  p.scheme = opts.choice("transport_scheme", d.scheme, {"implicit", "explicit"},
                         "backward Euler with SNES, or the forward-Euler baseline");
  const std::string bounds =
      opts.choice("transport_bounds", "precheck", {"precheck", "vi"},
                  "how 0 < S < 1 is kept: truncated update or SNESVI bounds");
  p.bounds = bounds == "vi" ? BoundStrategy::VI : BoundStrategy::PreCheck;
  p.bound_margin = opts.real("transport_bound_margin", d.bound_margin, "",
                             "VI bounds: S within [margin, 1-margin]", Range{0.0, 0.1, true, true});
  p.fraction_to_boundary =
      opts.real("transport_fraction_to_boundary", d.fraction_to_boundary, "",
                "pre-check: max share of the distance to S=0 or S=1 one update may cover",
                Range::open_unit());
  p.chop_air = opts.real("transport_chop_air", d.chop_air, "",
                         "pre-check: how far past S_rc one update may carry a cell (share of "
                         "the air region; 0: no chop)",
                         Range{0.0, 1.0, false, true});
  p.dt_initial =
      opts.real("dt_initial", d.dt_initial, "time", "first hydraulic time step", Range::positive());
  p.dt_min = opts.real("dt_min", d.dt_min, "time", "smallest time step", Range::positive());
  p.dt_max = opts.real("dt_max", d.dt_max, "time",
                       "largest time step (moving grains: 500 unless given)", Range::positive());
  p.target_dSr = opts.real("dt_target_dSr", d.target_dSr, "",
                           "largest |dS_r| of the sample per step (0: no limit; moving grains: "
                           "0.035 unless given)",
                           Range{0.0, 1.0, false, true});
  p.target_dS = opts.real("dt_target_dS", d.target_dS, "",
                          "target max |dS| of a cell per step (moving grains: 0.1 unless given)",
                          Range::open_unit());
  p.hard_iterations = static_cast<int>(
      opts.integer("dt_hard_iterations", d.hard_iterations,
                   "Newton iterations above which the next step shrinks", IntRange{1, 10000}));
  p.max_retries = static_cast<int>(
      opts.integer("dt_max_retries", d.max_retries,
                   "halvings of dt after a failed solve before the run stops", IntRange{0, 60}));

  p.predictor =
      opts.flag("dt_predictor", d.predictor, "start Newton from the extrapolated last step");
  p.time_scheme = opts.choice("transport_time_scheme", "auto", {"auto", "be", "bdf2"},
                              "implicit step: backward Euler (be) or variable-step BDF2 (bdf2; "
                              "backward Euler at the start and after turning points); auto: "
                              "bdf2 with frozen grains, be with moving ones");
  p.adapt = opts.flag(
      "dt_adapt", d.adapt,
      "adapt the time step (false: every step is -dt_initial, shortened only to land on a "
      "turning point; for convergence studies)");
  p.jacobian =
      opts.choice("transport_jacobian", d.jacobian, {"auto", "product", "direct"},
                  "assembly of the Jacobian: matrices G, D, H and their product, or "
                  "directly into J (any rank count; one rank: the same numbers); auto: direct");
  p.jacobian_pattern = opts.choice(
      "transport_jacobian_pattern", "auto", {"auto", "formable", "all"},
      "pattern of J: the faces whose gap allows a bridge (formable; "
      "the other faces' entries stay zero while the grains are frozen), every face (all), or "
      "auto: formable with frozen grains, all with moving ones");
  p.pc_reuse = opts.real(
      "transport_pc_reuse", d.pc_reuse, "",
      "reuse the preconditioner across the Newton iterations of a step (built at its first) "
      "until a linear solve needs more than this many times the Krylov iterations of the first "
      "one after its set-up (0: rebuilt every Newton iteration, or as "
      "-flow_snes_lag_preconditioner says; a direct solve, -flow_ksp_type preonly, is rebuilt "
      "every Newton iteration)",
      Range::non_negative());
  p.pc_matrix = opts.choice(
      "transport_pc_matrix", d.pc_matrix, {"full", "faces"},
      "matrix the preconditioner is built on: J (full), or J's entries on the face graph alone "
      "(faces: its neighbours-of-neighbours entries left out)");
  // The VI bounds are on the water volume, so with them (-transport_bounds vi, or a VI type
  // chosen by -flow_snes_type) the volume is the default unknown.
  char snes_type[64] = "";
  PetscBool type_set = PETSC_FALSE;
  WP_PETSC(PetscOptionsGetString(nullptr, "flow_", "-snes_type", snes_type, sizeof snes_type,
                                 &type_set));
  const bool vi_type = type_set && std::string(snes_type).rfind("vinewton", 0) == 0;
  const bool vi = p.bounds == BoundStrategy::VI || vi_type;
  p.primary = opts.choice(
      "transport_unknown", vi ? "volume" : d.primary, {"volume", "air"},
      "unknown of the implicit solve per cell: the water volume, or above S_rc a variable "
      "linear in the entrapped-air pressure (air; volume with -transport_bounds vi)");
  p.reproducible = opts.flag(
      "transport_reproducible", d.reproducible,
      "the same numbers bit for bit on any rank count: every Newton step solved by a direct "
      "solve of the whole system on each rank (-flow_ksp_type preonly -flow_pc_type redundant, "
      "LU in grain-id order); for checking results across rank counts, not for large samples");
  read_flux_limits(opts, p.limits);
  if (!(p.K0 > 0.0))
    throw InputError("option -transport_K0 must be positive");
  if (!(p.rho_g >= 0.0))
    throw InputError("option -transport_rho_g must be non-negative");
  if (!(p.dt_initial > 0.0))
    throw InputError("option -dt_initial must be positive");
  if (!(p.dt_min > 0.0))
    throw InputError("option -dt_min must be positive");
  if (!(p.dt_max >= p.dt_min))
    throw InputError("option -dt_max " + format_g(p.dt_max) + ": is below -dt_min " +
                     format_g(p.dt_min));
  if (!(p.dt_initial <= p.dt_max && p.dt_initial >= p.dt_min))
    throw InputError("option -dt_initial " + format_g(p.dt_initial) +
                     ": must lie within [-dt_min, -dt_max] = [" + format_g(p.dt_min) + ", " +
                     format_g(p.dt_max) + "]");
  if (!(p.target_dS > 0.0 && p.target_dS < 1.0))
    throw InputError("option -dt_target_dS must lie in (0, 1)");
  if (!(p.bound_margin > 0.0 && p.bound_margin < 0.1))
    throw InputError("option -transport_bound_margin must lie in (0, 0.1)");
  if (!(p.fraction_to_boundary > 0.0 && p.fraction_to_boundary < 1.0))
    throw InputError("option -transport_fraction_to_boundary must lie in (0, 1)");
  if (p.hard_iterations < 1)
    throw InputError("option -dt_hard_iterations must be at least 1");
  if (p.pc_reuse > 0.0 && p.pc_reuse < 1.0)
    throw InputError("option -transport_pc_reuse " + format_g(p.pc_reuse) +
                     ": must be 0 (off) or at least 1");
  if (p.primary == "air" && vi)
    throw InputError(std::string("option -transport_unknown air: not with ") +
                     (vi_type ? "-flow_snes_type " + std::string(snes_type)
                              : std::string("-transport_bounds vi")) +
                     " (the VI bounds are on the water volume; use -transport_unknown volume)");
  if (p.max_retries < 0)
    throw InputError("option -dt_max_retries must be non-negative");
  if (p.limits.literal && p.scheme != "explicit")
    throw InputError("option -transport_limit_literal: needs -transport_scheme explicit (it is a "
                     "sequence of hard limits on one forward-Euler step)");
  if (p.reproducible && p.jacobian == "product")
    throw InputError("option -transport_reproducible: not with -transport_jacobian product (the "
                     "product sums in global row order, which depends on the rank count; use "
                     "direct or auto)");
  if (p.reproducible && vi)
    throw InputError(std::string("option -transport_reproducible: not with ") +
                     (vi_type ? "-flow_snes_type " + std::string(snes_type)
                              : std::string("-transport_bounds vi")) +
                     " (the VI solver's reduced systems have no grain-id ordering)");
  return p;
}

} // namespace wetpack::transport
