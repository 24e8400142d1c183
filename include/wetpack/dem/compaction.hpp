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
// At the end the radii are multiplied by s_f (Particles::radius then holds the final radii).
// Masses are not changed during growth (they are those of the final grains). Every decision
// uses exact or reproducible reductions, so the packing is the same on any number of ranks.
#pragma once
#include <cstdint>
#include <utility>

#include "wetpack/dem/dem_solver.hpp"
#include "wetpack/dem/particles.hpp"
#include "wetpack/parallel/slab_decomposition.hpp"

namespace wetpack::dem {

struct CompactionParams {
  double target_porosity = 0.37;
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
  double radius_scale = 1.0;             ///< s_f applied to the radii [-]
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
/// `dem` sets contact law, damping and dt (its tangential model and friction are overridden
/// per phase). Throws InputError for a target porosity outside (0.2, 1) and RunError when
/// max_steps is exceeded. Collective on decomp.comm().
CompactionReport compact(Particles& p, parallel::SlabDecomposition& decomp, const DemParams& dem,
                         const CompactionParams& params);

} // namespace wetpack::dem
