// Capillary forces on the grains and the quasistatic relaxation of the DEM between hydraulic
// steps (operator splitting; issue "coupled mechanics").
//
// Every active bridge of the committed water state becomes a bond of its two grains
// (dem::GrainBond: a = V_br of the committed evaluation, b = θ^n): an attractive force along
// the centre line by the run's bridge law (Soulié or exact) at the *current* gap, also between
// grains that do not touch, and zero beyond the rupture distance of the run's rupture rule.
// With -dem_friction_capillary it also raises the Coulomb limit of a touching pair to
// μ (F_n + F_cap). The water is held while the DEM runs: the transport sees the grains again
// only through a re-tessellation (scene), so between re-tessellations the transport keeps the
// gaps, areas and cell volumes of the last tessellation.
#pragma once
#include <array>
#include <cstdint>
#include <unordered_map>

#include "wetpack/dem/dem_solver.hpp"
#include "wetpack/mech/mech_params.hpp"
#include "wetpack/transport/flow_problem.hpp"
#include "wetpack/water/water_params.hpp"

namespace wetpack::mech {

/// The bond law of capillary bridges (a = V_br, b = θ [rad]) under `wp`'s bridge law and
/// rupture rule: bridge_force(...).F while the bridge holds at that gap, 0 once it ruptures.
dem::BondLaw bridge_bond_law(const water::WaterParams& wp);

/// Largest gap at which bridge (V, θ) between radii ri, rj still pulls [length].
double bridge_reach(const water::WaterParams& wp, double V, double theta, double ri, double rj);

/// Replaces p.bonds of the owned grains by the active bridges of `flow`'s committed state, one
/// bond per directed face (V_br of the committed evaluation, θ^n), sorted by the other id. The
/// owned grains of `p` must be the owned cells of flow's graph, in order (RunError otherwise:
/// the scene re-tessellates whenever the DEM moved a grain to another rank). Returns this
/// rank's largest bridge_reach (0 without bridges).
double bonds_from_bridges(transport::FlowProblem& flow, dem::Particles& p,
                          const water::WaterParams& wp);

/// The face-based air force on each owned grain of `flow`'s graph, in cell order, from the
/// committed water (-mech_air_force faces): every face f = (i,j) pushes grain i away from j,
/// F_i = −Σ_f ½(Δu_i + Δu_j) A_f n_f, n_f the unit vector from i to j, Δu of eq. 4 at each
/// cell's S (the committed evaluation's Δu: under -transport_limit_literal S is clamped at the
/// fill end, as for the suction). A uniform Δu gives Σ_f A_f n_f = 0 on a closed radical cell
/// (its faces are normal to the centre lines), and the two directed faces of a pair give
/// opposite forces, so the forces sum to zero (to the rounding of the two face areas). Summed
/// in the order of the neighbours' ids (rank-independent). Collective (the ghosts' Δu).
std::vector<Vec3> face_air_forces(transport::FlowProblem& flow);

/// One quasistatic relaxation.
struct RelaxResult {
  std::int64_t substeps = 0;
  double kinetic_energy_per_grain = 0.0; ///< at the end [energy]
  bool at_rest = false;                  ///< below the threshold before max_substeps
  bool owners_changed = false; ///< a grain changed rank (none should: DemSolver keeps owners)
  bool box_changed = false;    ///< the servo moved the box
  bool retessellated = false;  ///< the scene re-tessellated after it (bridges rebuilt)
  double stress_error = 0.0;   ///< servoed stress − target at the end [stress]
  /// Largest unbalanced force over the mean contact force at the last rest test (−1: none ran)
  double unbalanced = -1.0;
};

/// Mean stresses of a state, compression positive (README "Stresses").
struct MeanStresses {
  double p_eff = 0.0, q_eff = 0.0; ///< contact (effective) stress: mean, √(3/2 s:s)
  double p_cap = 0.0, p_air = 0.0; ///< Σ F ℓ / (3 V), −Σ Δu V_cell / V of the transport
  double p_net = 0.0;              ///< p_eff − p_cap − p_air: what the box carries
  double chi = 0.0;                ///< Bishop: (p_eff − p_net) / ψ
};

/// p and q of a row-major tensor sum divided by `volume`.
std::array<double, 2> mean_and_deviator(const std::array<double, 9>& sum, double volume);

class MechCoupling {
public:
  /// Not owned: grains, decomp (their lifetimes exceed this object's).
  MechCoupling(dem::Particles& grains, parallel::Decomposition& decomp, const geometry::Box& box,
               const dem::DemParams& dem, const MechParams& mech, const water::WaterParams& water);

  /// Sets the DEM up on the grains as they are now (after a tessellation) and takes their
  /// positions as the reference of max_displacement(). Quasistatic: the grains start at rest
  /// (velocities zeroed). Collective.
  void start();
  /// Bonds from `flow`'s committed bridges, then, from rest (velocities zeroed: hydraulic and
  /// DEM times are unrelated in this mode; the mean velocity removed after every DEM step),
  /// DEM steps until, at a check (every check_every steps), the kinetic energy per grain is
  /// below the threshold and the largest unbalanced force is at most force_tolerance times
  /// the mean contact force (DemSolver::unbalanced_force_ratio; and, with a servo, the stress
  /// within its tolerance), or max_substeps. Collective.
  RelaxResult relax(transport::FlowProblem& flow);
  /// Dynamic mode: bonds from `flow`'s committed bridges, then DEM steps (velocities kept, no
  /// rest test) until the DEM clock has caught up with the hydraulic clock advanced by
  /// `duration` [time] (whole DEM steps: the remainder carries over). With a stress-controlled
  /// box the servo acts every check_every DEM steps (counted across calls). Collective.
  RelaxResult advance(transport::FlowProblem& flow, double duration);
  /// Largest displacement of a grain since start() [length] (collective, exact max).
  double max_displacement() const;
  /// Contact and bond f ⊗ ℓ sums at the current positions (collective).
  dem::PairStressSums stress_sums() const { return solver_.pair_stress_sums(grains_); }
  /// Ids of the owned grains with at least `min_contacts` touching neighbours now (the
  /// load-bearing skeleton; the others are rattlers). Needs start() since the last motion.
  std::vector<std::int64_t> grains_with_contacts(int min_contacts) const;
  /// Restart: the DEM set up at the grains' current positions (already restored by the
  /// caller) with `reference` (by grain id) as the positions of the last tessellation, the
  /// dynamic clock lag and the counters. Collective.
  /// The bonds are set from `flow`'s committed bridges and evaluated (forces of the contacts
  /// are not: their histories would advance).
  void resume(transport::FlowProblem& flow, const std::unordered_map<std::int64_t, Vec3>& reference,
              double clock_lag, std::int64_t relaxations, std::int64_t substeps,
              std::int64_t not_at_rest, std::int64_t servo_phase);
  double clock_lag() const { return clock_lag_; }
  /// DEM steps since the last servo update of a dynamic run (restart).
  std::int64_t servo_phase() const { return servo_phase_; }
  /// Drops the DEM's ghosts from the grains (before a tessellation or a snapshot).
  void drop_ghosts();

  const dem::DemSolver& solver() const { return solver_; }
  /// The current box (changed by the servo of a stress-controlled box).
  const geometry::Box& box() const { return box_; }
  /// The box at the last start() (the last tessellation): the cells' box, which a restart
  /// tessellates in before it takes the current box.
  const geometry::Box& tessellation_box() const { return tess_box_; }
  void set_tessellation_box(const geometry::Box& box) { tess_box_ = box; }
  const MechParams& params() const { return mech_; }
  std::int64_t total_substeps() const { return total_substeps_; }
  std::int64_t relaxations() const { return relaxations_; }
  std::int64_t not_at_rest() const { return not_at_rest_; } ///< relaxations that hit the cap

private:
  void at_rest();                              ///< zero velocities and spins of the owned grains
  std::vector<std::int64_t> owned_ids() const; ///< ids of the owned grains, in order
  /// True on every rank when some rank's owned grains are not `before` (collective).
  bool owners_changed(const std::vector<std::int64_t>& before) const;
  /// Stress-controlled box: one servo update from the current net stress (air pressure
  /// `p_air` of the held water); returns the stress error it acted on. Collective.
  double servo(double p_air);
  /// −Σ Δu V_cell / V of `flow`'s committed state (0 while no cell holds excess air).
  double held_air_pressure(transport::FlowProblem& flow) const;
  dem::Particles& grains_;
  parallel::Decomposition& decomp_;
  MechParams mech_;
  water::WaterParams water_;
  dem::DemSolver solver_;
  dem::BondLaw law_;
  bool started_ = false;
  std::int64_t n_global_ = 1;    ///< grains on all ranks
  double clock_lag_ = 0.0;       ///< hydraulic time the DEM has still to cover (dynamic) [time]
  std::int64_t servo_phase_ = 0; ///< DEM steps since the last servo update (dynamic)
  /// Bonds from the committed bridges (owned grains must be the graph's owned cells).
  void set_bridge_bonds(transport::FlowProblem& flow, bool evaluate = true);
  std::unordered_map<std::int64_t, Vec3> x_start_; ///< owned positions at start()
  geometry::Box box_;
  geometry::Box tess_box_; ///< box_ at the last start()
  std::int64_t total_substeps_ = 0, relaxations_ = 0, not_at_rest_ = 0;
};

} // namespace wetpack::mech
