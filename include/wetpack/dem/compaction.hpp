// Packing protocol (MODEL.md §6: random insertion at low solid fraction, dry compression to
// the target porosity, here by radius growth in the fixed periodic box):
//   1. growth  — friction off, viscous + global damping: every radius is s R with s raised
//      linearly from s0 at `growth_rate` to s_f = ((1 − φ_target) V_box / Σ 4/3 π R³)^{1/3},
//      so the nominal porosity 1 − Σ V_grain / V_box ends exactly at the target. Growth pauses
//      while the largest overlap exceeds `overlap_limit` (keeps the growth quasi-static).
//   2. relax   — friction μ on (tangential spring), same damping, until the kinetic energy per
//      grain is below `ke_threshold` (checked every `check_interval` steps). A packing that
//      has not settled after `stall_steps` relaxation steps is quenched: every velocity and
//      spin is set to zero (again every stall_steps / 5 steps while it has not settled). The
//      Cundall damping acts on |F|, so a rattler spinning or bouncing in its cage with almost
//      no force on it is hardly damped and can hold the kinetic energy above the threshold for
//      ever (`-seed 3` at 2500 grains: 2.2e-9 per grain after 400000 steps); the quench
//      removes it. A packing that settles before stall_steps is not touched, so it is bit for
//      bit what it was without the quench.
// Protocols (CompactionParams::protocol):
//   dense  — as above: frictionless growth, so the packing ends at the target porosity (a
//      monodisperse-ish packing jams near 0.36–0.37, random close packing).
//   loose  — growth with friction μ (tangential spring) and, if the contact law has them,
//      rolling and twisting resistance on, so that contacts stick as they form and the
//      packing jams early. The growth ends when it has stayed paused (max δ above
//      overlap_limit) for `jam_checks` consecutive checks while max δ relaxed by less than
//      the fraction `jam_relax` of its largest value since the pause began — the grains can
//      no longer make room: a load-bearing network holds the overlap — or at s_f, whichever
//      comes first. A pause that the grains' motion undoes is not a jam (stopping there
//      leaves an unjammed packing with almost no contacts after the relaxation); the kinetic
//      energy is not used, since rattlers can keep it up while the network is static.
//      Relaxation is then as above. The target porosity is the lowest the loose protocol may
//      reach; the porosity reached is reported (radius_scale = s_jam ≤ s_f).
// At the end the radii are multiplied by s_f (Particles::radius then holds the final radii).
// Masses are not changed during growth (they are those of the final grains). Every decision
// uses exact or reproducible reductions, so the packing is the same on any number of ranks.
#pragma once
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>

#include "wetpack/dem/dem_solver.hpp"
#include "wetpack/dem/particles.hpp"
#include "wetpack/parallel/decomposition.hpp"

namespace wetpack::dem {

enum class PackingProtocol { dense, loose };
/// Parses "dense" | "loose"; throws InputError otherwise.
PackingProtocol packing_protocol_from_name(std::string_view name);
std::string to_string(PackingProtocol p);

struct CompactionParams {
  PackingProtocol protocol = PackingProtocol::dense;
  int jam_checks = 40;           ///< loose: consecutive held checks that end the growth (jammed)
  double jam_relax = 0.02;       ///< loose: a pause holds while max δ stays above (1 − this) of
                                 ///< its largest value since the pause began [-]
  double target_porosity = 0.37; ///< dense: reached; loose: the lowest allowed [-]
  double initial_radius_scale = 1.0; ///< s0 at which the inserted grains do not overlap [-]
  double growth_rate = 1e-3;         ///< ds/dt during growth [1/time]
  double overlap_limit = 0.005;      ///< growth pauses while max δ exceeds this [length]
  double friction = 0.5;             ///< μ during relaxation [-]
  double ke_threshold = 1e-9;        ///< kinetic energy per grain ending relaxation [energy]
  int check_interval = 50;           ///< steps between checks (growth pause, relaxation end)
  std::int64_t max_steps = 0;        ///< RunError beyond this many steps in total; 0: automatic,
                                     ///< 400000 max(1, (N/2500)^{1/3})
  std::int64_t stall_steps = 0;      ///< relaxation steps before the first quench; 0: automatic,
                                     ///< 50000 max(1, (N/2500)^{1/3})
};

/// The automatic budgets of `params` for N grains: {max_steps, stall_steps}, each the given
/// value when it is positive. Both grow like the column's sound-crossing time, N^{1/3}.
std::pair<std::int64_t, std::int64_t> compaction_budgets(const CompactionParams& params,
                                                         std::int64_t n_grains);

struct CompactionReport {
  double porosity = 0.0;                 ///< nominal 1 − Σ V_grain / V_box after growth [-]
  double radius_scale = 1.0;             ///< scale applied to the radii: s_f, or s_jam [-]
  double target_radius_scale = 1.0;      ///< s_f of the target porosity [-]
  bool jammed = false;                   ///< loose: the growth jammed before s_f
  double coordination = 0.0;             ///< mean contacts per grain, rattlers included [-]
  double coordination_no_rattlers = 0.0; ///< over grains with ≥ 4 contacts [-]
  double max_overlap = 0.0;              ///< [length]
  double ke_per_grain = 0.0;             ///< at the end [energy]
  std::int64_t steps_growth = 0;
  std::int64_t steps_relax = 0;
  int quenches = 0;  ///< kinetic quenches applied during relaxation
  double time = 0.0; ///< simulated time [time]
  double dt = 0.0;   ///< DEM step used [time]
};

/// Runs growth then relaxation on the grains in `p` (owned, any rank layout; migrated here).
/// `dem` sets contact law, damping and dt (its tangential, rolling and twisting models and
/// friction are overridden per phase: growth frictionless for dense, with friction, rolling
/// and twisting for loose; relaxation with all of them). With the loose protocol the radii end
/// scaled by s_jam. Throws InputError for a target porosity outside (0.2, 1) and RunError when
/// max_steps is exceeded. Collective on decomp.comm().
CompactionReport compact(Particles& p, parallel::Decomposition& decomp, const DemParams& dem,
                         const CompactionParams& params);

} // namespace wetpack::dem
