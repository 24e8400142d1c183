// Explicit DEM of dry spheres: velocity Verlet for translation and rotation (solid spheres,
// I = 2/5 m R²), contact forces from contact_law.hpp (every owner sums its own side of each
// pair in neighbour-id order; a pair of two grains owned by one rank without a periodic image
// is evaluated once and its mirror entry written negated, bit-identical to evaluating both
// sides: see compute_forces), optional Cundall global damping and gravity, and a hook through
// which later models (capillary bridges, air pressure) add forces.
//
// Step n → n+1:  v += dt/2 F/m,  ω += dt/2 T/I,  x += dt v,  (rebuild | refresh ghosts),
//                F, T = forces(x, v_half, ω_half),  v += dt/2 F/m,  ω += dt/2 T/I.
// The list is rebuilt (wrap, migrate, ghosts, list) when 2 max|Δx| + growth of the contact
// range since the last build exceeds the skin (max reduced with MPI: exact, so every rank
// count rebuilds on the same steps). Because ghost copies are exact, neighbour sums run in
// global-id order and every reduction that drives control flow is order-free, a packing
// evolves bit-identically on any number of ranks.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "wetpack/dem/contact_law.hpp"
#include "wetpack/dem/neighbor_list.hpp"
#include "wetpack/dem/particles.hpp"
#include "wetpack/geometry/box.hpp"
#include "wetpack/parallel/decomposition.hpp"

namespace wetpack::dem {

/// A force added to the owned grains after the contact forces, e.g. capillary bridges or air.
/// `add(p, force_add)` receives the grain store (owned + up-to-date ghosts, positions and
/// half-step velocities of the current evaluation) and adds into force_add[i], i < n_owned
/// (zeroed before the call) [force]. To keep runs rank-independent a contribution to grain i
/// must be computed from grain i and its neighbours in an order that does not depend on the
/// partition (e.g. by neighbour global id) — never from a non-reproducible reduction.
struct ForceContribution {
  std::string name; ///< for logs
  std::function<void(const Particles& p, std::vector<Vec3>& force_add)> add;
};

/// What a bond law needs of one bond at the current gap, prepared once per list build.
struct BondCoefficients {
  double c[8] = {};
};

/// The law of the bonds (Particles::bonds): `prepare` turns bond b between grains of radii
/// ri, rj into coefficients (once per list build: a bond's parameters and the radii do not
/// change in between), `force` gives the attractive force [force] ≥ 0 along the centre line
/// at surface gap `gap` [length] (< 0 for overlap), 0 once the bond is broken at that gap.
/// Both must be pure functions: both owners of a pair evaluate them (newton off), so both
/// grains must hold the bond with the same parameters.
struct BondLaw {
  std::function<BondCoefficients(const GrainBond& b, double ri, double rj)> prepare;
  std::function<double(const BondCoefficients& k, double gap)> force;
  explicit operator bool() const { return static_cast<bool>(force); }
};

/// Sums over pairs (each counted once) of f ⊗ ℓ, compression positive: contact pairs give
/// + f_n ℓ n⊗n (repulsion) plus their tangential part, bonds − F ℓ n⊗n (attraction).
/// Divided by a volume they are Love–Weber stresses (row-major 3×3).
struct PairStressSums {
  std::array<double, 9> contact{}, bonds{};
};

/// DEM settings. Lengths in grain-diameter units.
struct DemParams {
  ContactParams contact;
  double dt = 0.0;             ///< time step [time]; 0 → dt_safety × min Rayleigh time
  double dt_safety = 0.2;      ///< fraction of the Rayleigh time
  double skin = 0.1;           ///< Verlet skin [length]
  double global_damping = 0.0; ///< Cundall coefficient γ: F_k −= γ |F_k| sign(v_k) [-]
  /// The authors' global damping: v, ω ← (1 − rate Δt) v, ω after every step [1/time]
  double velocity_decay = 0.0;
  Vec3 gravity{}; ///< body acceleration [length/time²]
};

/// Global diagnostics (collective, reproducible across rank counts).
struct DemStats {
  std::int64_t n_grains = 0;
  std::int64_t n_contacts = 0;           ///< pairs with δ > 0 (each pair counted once)
  double kinetic_energy = 0.0;           ///< Σ ½ m v² + ½ I ω² [energy]
  double elastic_energy = 0.0;           ///< Σ over pairs of (8/15) E* √R* δ^{5/2} [energy]
  double max_overlap = 0.0;              ///< max δ [length]
  double coordination = 0.0;             ///< 2 n_contacts / n_grains, rattlers included [-]
  double coordination_no_rattlers = 0.0; ///< mean contacts over grains with ≥ 4 contacts [-]
  double kinetic_energy_per_grain() const {
    return n_grains > 0 ? kinetic_energy / static_cast<double>(n_grains) : 0.0;
  }
};

/// Integrates one rank's grains. Holds the neighbour list of the Particles passed to setup();
/// call setup() again whenever grains are added, removed or moved from outside.
///
/// Between list rebuilds the tangential-spring history lives in per-list-entry arrays of the
/// solver (no per-step merge by id, no per-step allocation); Particles::springs is written
/// back before every rebuild (so migration carries it), at the end of run(), and by
/// store_springs(). The force loop evaluates exactly the same floating-point expressions in
/// the same order as a per-grain merge would, so results are bit for bit those of the
/// straightforward loop (and stay independent of the rank count).
class DemSolver {
public:
  /// `decomp` is not owned and must outlive the solver; its box must equal `box`.
  /// Throws InputError for invalid contact parameters or skin.
  DemSolver(const geometry::Box& box, parallel::Decomposition& decomp, const DemParams& params);

  /// Migrates grains to their owners, builds ghosts and the list, chooses dt if params.dt = 0
  /// (global minimum), and evaluates the forces at the current state. Collective.
  void setup(Particles& p) { setup(p, true); }
  /// The same; without `evaluate` the forces are left as they are and the contact histories
  /// are only loaded, not advanced (a restart: a force evaluation would add one more spring
  /// increment than the uninterrupted run has).
  void setup(Particles& p, bool evaluate);
  /// One velocity-Verlet step (nothing when frozen). Collective.
  void step(Particles& p);
  /// n steps. Collective.
  void run(Particles& p, std::int64_t n);
  /// Global diagnostics of the last force evaluation and current velocities. Collective.
  /// The contact part (energies, overlaps, counts) is evaluated here from the current
  /// positions and list, which are those of the last force evaluation as long as `p` was not
  /// changed from outside since the last step.
  DemStats stats(const Particles& p) const;
  /// Σ ½ m v² + ½ I ω² of all grains alone (reproducible, collective): stats() without the
  /// contact loop, for frequent rest checks.
  double kinetic_energy(const Particles& p) const;
  /// Force balance of the last force evaluation (collective, reproducible across rank
  /// counts): the largest unbalanced load of an owned grain, max_i max(|F_i|, |T_i| / R_i),
  /// with F, T the resultant force and torque before Cundall's global damping, over the mean
  /// Hertz normal force of the touching pairs at the current positions. YADE's unbalanced-force
  /// ratio with the largest grain in place of the mean one (LAMMPS' max-norm force tolerance,
  /// made dimensionless). Needs set_track_unbalanced(true) before that evaluation (RunError
  /// otherwise). Without any contact: 0 when nothing is unbalanced, +inf otherwise.
  double unbalanced_force_ratio(const Particles& p) const;
  /// Record the largest unbalanced load at every force evaluation (unbalanced_force_ratio).
  void set_track_unbalanced(bool on) { track_unbalanced_ = on; }
  /// With `on`, every step ends by removing the mass-weighted mean velocity of all grains
  /// (reproducible sum): the rigid translation of a periodic sample, which nothing resists and
  /// which Cundall's global damping (not momentum-conserving) feeds. For relaxations to rest;
  /// a dynamic run conserves momentum by itself. Collective.
  void set_zero_momentum(bool on) { zero_momentum_ = on; }
  /// Writes the per-entry spring history back into p.springs (sorted by other id). step()
  /// alone leaves p.springs stale; run(), setup() and every rebuild keep it current.
  void store_springs(Particles& p) const;

  /// Changes the periodic box (the grains were moved by the caller, e.g. scaled affinely with
  /// it): the decomposition follows, the list is rebuilt and the forces re-evaluated.
  /// Collective.
  void set_box(Particles& p, const geometry::Box& box);

  /// With `keep` true, rebuilds keep every grain on its rank (Decomposition::keep_owned)
  /// instead of migrating it: the coupled mechanics, whose flow cells are the owned grains
  /// until the next tessellation. The forces do not depend on which rank owns a grain.
  void set_keep_owners(bool keep) { keep_owners_ = keep; }
  const geometry::Box& box() const { return box_; }

  double dt() const { return dt_; }
  void set_dt(double dt) { dt_ = dt; }
  /// Common factor applied to every stored radius (grain growth during compaction) [-].
  void set_radius_scale(double s) { radius_scale_ = s; }
  double radius_scale() const { return radius_scale_; }
  void set_friction(double mu) { model_.params.friction = mu; }
  void set_tangential(TangentialModel m) { model_.params.tangential = m; }
  /// Rolling resistance on or off (its parameters are those the solver was built with).
  void set_rolling(RollingModel m) { model_.params.rolling = m; }
  void set_twisting(TwistingModel m) { model_.params.twisting = m; }
  void set_global_damping(double gamma) { params_.global_damping = gamma; }
  /// Frozen: step() does nothing (grains keep their state). Collective in effect: set it on
  /// every rank alike.
  void set_frozen(bool frozen) { frozen_ = frozen; }
  bool frozen() const { return frozen_; }
  const ContactModel& contact_model() const { return model_; }
  const NeighborList& neighbor_list() const { return list_; }
  std::int64_t n_rebuilds() const { return n_rebuilds_; }
  std::int64_t n_steps() const { return n_steps_; }
  /// Pair-once evaluation of owned pairs without a periodic image (default on; see
  /// compute_forces). Off, every side evaluates its own entry; the results are bit-identical
  /// (verification test `pair-once contact evaluation …`).
  void set_pair_once(bool on) { pair_once_ = on; }
  /// Counts since construction: contacts summed (entries in contact), contacts evaluated, and
  /// mirror entries that evolved their own spring (a pair's two springs differed).
  struct ContactCounts {
    std::int64_t touching = 0, evaluated = 0, own_mirror_springs = 0;
  };
  const ContactCounts& contact_counts() const { return counts_; }
  /// Contacts evaluated side by side in the force loop: 1 (scalar), 2 (SSE2), 4 (AVX2) or 8
  /// (AVX-512F: the normal part eight wide, the springs four; where the CPU has them); the
  /// default is the widest available. Every width gives the
  /// same bits (verification test `pair-once contact evaluation …`).
  static int max_vector_width();
  void set_vector_width(int width); ///< clamped to [1, max_vector_width()]
  int vector_width() const { return vector_width_; }

  /// Uses the bonds held in p.bonds (they migrate with their grain) with `law`. `range`
  /// [length] is the largest gap at which a bond can still pull (the ghost halo grows by it);
  /// with `friction` the bond force adds to the normal force of the Coulomb limit μ (F_n + F_b)
  /// of a touching pair. Call it whenever p.bonds changed: it rebuilds the list and
  /// re-evaluates the forces at the contact histories held (not advanced: the grains did not
  /// move since the last evaluation). An empty law switches bonds off. Collective.
  void set_bonds(Particles& p, BondLaw law, double range, bool friction) {
    set_bonds(p, std::move(law), range, friction, true);
  }
  /// The same; without `evaluate` only the bond forces are evaluated (a restart: the contact
  /// histories are not advanced, the bond stresses are those of the state).
  void set_bonds(Particles& p, BondLaw law, double range, bool friction, bool evaluate);
  /// Bonds whose partner was not among this rank's grains at the last rebuild: farther than
  /// the ghost halo, so beyond `range`, and they pull nothing (as a broken bond). Local count.
  std::int64_t unresolved_bonds() const { return unresolved_bonds_; }
  /// Force of each bond of the owned grains at the last evaluation, in p.bonds order (local).
  const std::vector<double>& bond_forces() const { return bond_force_; }
  /// Contact and bond f ⊗ ℓ sums at the current positions (reproducible; collective).
  PairStressSums pair_stress_sums(const Particles& p) const;
  /// The same per owned grain (its half of each of its pairs), 18 values per grain: contact
  /// then bonds, row-major; local (no reduction). pair_stress_sums adds these up.
  std::vector<double> pair_stress_terms(const Particles& p) const;

  /// Calls f(k, j, d, ri, rj, r2) for every list entry k of owned grain i that touches now
  /// (|d|² = r2 < (ri + rj)², d = x_j + image − x_i, radii scaled), in list order. For the
  /// diagnostics (stats, stresses, contact counts); the force loop has its own faster loop.
  template <class F> void for_each_contact(const Particles& p, std::size_t i, F&& f) const {
    const Vec3 xi = p.x[i];
    const double ri = p.radius[i] * radius_scale_;
    for (std::size_t k = list_.begin(i); k < list_.end(i); ++k) {
      const std::uint32_t j = list_.neighbor(k);
      const Vec3 d = (p.x[j] + list_.image(k)) - xi;
      const double rj = p.radius[j] * radius_scale_, sum_r = ri + rj;
      const double r2 = dot(d, d);
      if (r2 < sum_r * sum_r)
        f(k, j, d, ri, rj, r2);
    }
  }

  /// Extra forces, applied in this order after the contact forces every evaluation.
  std::vector<ForceContribution> extra_forces;

private:
  void rebuild(Particles& p);
  void compute_forces(Particles& p);
  void kick(Particles& p, bool drift = false); // v, ω half step from F, T (then x)
  void kick_factors(const Particles& p, std::size_t i, double h, double* q) const;
  std::size_t kick_x8(Particles& p, const double* q, bool drift); // AVX-512F
  void load_springs(const Particles& p);  // p.springs → per-entry arrays after a build
  void resolve_bonds(const Particles& p); // bonds → partner entries after a build
  void find_mirrors(const Particles& p);  // mirrors, owners, the evaluated entries after a build
  /// Scratch of compute_forces' passes 2 and 3: one block of contacts to evaluate, in L1.
  struct ContactBlock {
    static constexpr std::size_t size = 64;
    const std::uint32_t* work = nullptr; ///< its entries (a slice of work_)
    std::size_t n = 0;                   ///< how many (≤ size)
    alignas(32) double r2[size], sum_r[size], r_star[size], m_star[size];         ///< 2a
    alignas(32) double f_n[size], stiffness[size], inv_dist[size], damping[size]; ///< 2b
    /// 2a: d = x_j + image − x_i by components, and the scaled radii s R_i, s R_j
    alignas(32) double dx[size], dy[size], dz[size], ri[size], rj[size];
    Vec3 d(std::size_t c) const { return {dx[c], dy[c], dz[c]}; }
  };
  std::size_t contact_tests(const Particles& p, const std::int32_t* mirror); // pass 1
  void evaluate_contacts(const Particles& p, std::size_t n_work, const std::int32_t* mirror,
                         const double* cap);                     // passes 2, 3
  void sum_contacts(Particles& p, bool moments, bool damp_here); // pass 4
  void normal_x1(ContactBlock& b, std::size_t c) const;          // pass 2b
  std::size_t normal_x2(ContactBlock& b, std::size_t c) const;   // pass 2b, SSE2
  std::size_t normal_x4(ContactBlock& b, std::size_t c) const;   // pass 2b, AVX2
  std::size_t normal_x8(ContactBlock& b) const;                  // pass 2b, AVX-512F
  void touch_lists_x16(std::size_t n, std::size_t& n_touch, std::size_t& n_work); // 1b, AVX-512F
  void contact_x1(const ContactBlock& b, std::size_t c, const std::int32_t* mirror,
                  const double* cap, const Particles& p); // pass 3, one contact
  void springs_x2(const ContactBlock& b, std::size_t c, const std::int32_t* mirror,
                  const Particles& p); // pass 3, two contacts (SSE2)
  void springs_x4(const ContactBlock& b, std::size_t c, const std::int32_t* mirror,
                  const Particles& p); // pass 3, four contacts (AVX2)
  void sum_springs_x4(const std::uint32_t* touch, std::size_t n, Vec3& f,
                      Vec3& t) const; // pass 4's sums of one grain (AVX2)
  bool linear_damped() const {        // the pairs carry the linear dashpot
    return model_.params.damping == DampingModel::linear && model_.params.damping_coefficient > 0.0;
  }
  bool contact_damped() const { // the contacts carry Tsuji's viscous damping or the dashpot
    return (model_.params.damping == DampingModel::viscous && model_.alpha > 0.0) ||
           linear_damped();
  }
  void mirror_spring(std::size_t m, const Vec3& nrm, const Vec3& v_rel, double v_n, double k_t,
                     double f_el, double rj); // a mirror's own spring
  void bond_forces_into(const Particles& p);  // bond pass of compute_forces
  bool size_moment_history();                 // rolling/twisting history sized to the list
  Vec3 moment_pass(const Particles& p, std::size_t i, const std::uint32_t* touch,
                   std::size_t n_touch); // rolling/twisting moments of grain i (sum_contacts)
  void add_extra_forces_and_damping(Particles& p, bool damped); // tail of compute_forces
  void remove_mean_velocity(Particles& p) const;                // zero_momentum_: after a step

  geometry::Box box_;
  parallel::Decomposition& decomp_; // not owned
  bool keep_owners_ = false;
  bool track_unbalanced_ = false, zero_momentum_ = false;
  double max_unbalanced_ = -1.0; ///< local max(|F|, |T|/R) before damping (−1: not tracked)
  double total_mass_ = 0.0;      ///< of all grains (setup) [mass]
  DemParams params_;
  ContactModel model_;
  NeighborList list_;
  double dt_ = 0.0;
  int vector_width_ = 1; ///< contacts side by side in the force loop (1, 2, 4 or 8)
  double radius_scale_ = 1.0;
  double r_max_ = 0.0; ///< global largest stored radius [length]
  bool frozen_ = false;
  std::int64_t n_rebuilds_ = 0, n_steps_ = 0;
  // Per list entry, valid from one rebuild to the next.
  std::vector<Vec3> spring_;                ///< tangential spring of entry k [length]
  std::vector<std::uint8_t> has_spring_;    ///< entry k was in contact at the last evaluation
  std::vector<double> m_star_;              ///< reduced mass of entry k [mass]
  std::vector<double> r_star_;              ///< reduced radius of entry k at r_star_scale_ [length]
  double r_star_scale_ = -1.0;              ///< radius scale r_star_ was computed at
  bool springs_in_list_ = false;            ///< per-entry springs are newer than p.springs
  std::vector<std::uint32_t> touching_;     ///< scratch: entries in contact, grain by grain
  std::vector<std::size_t> touch_off_;      ///< scratch: grain i's in touching_[off[i], off[i+1])
  std::vector<std::uint32_t> work_;         ///< scratch: entries this rank evaluates
  std::vector<std::uint32_t> chunk_before_; ///< scratch of touch_lists_x16: per 16 entries
  std::vector<std::uint16_t> chunk_mask_;
  std::vector<std::uint32_t> entry_owner_; ///< owned grain of entry k (this build)
  std::vector<std::uint32_t> rel_touch_;   ///< scratch: one grain's touching entries, relative
  std::vector<std::int32_t> mirror_;     ///< entry of the same owned pair seen from j (−1: none)
  std::vector<std::uint32_t> evaluated_; ///< entries evaluated here with pair-once (build)
  std::vector<std::uint8_t> evaluates_;  ///< per entry: evaluated here with pair-once (build)
  std::vector<std::uint32_t> mirror_slot_;        ///< per entry: its mirror, or n_pairs (build)
  std::vector<std::uint8_t> inside_;              ///< scratch: per entry (+ spare): in contact
  std::vector<Vec3> entry_f_, entry_t_, entry_q_; ///< per entry: F_n n, F_t, torque (last eval)
  bool pair_once_ = true;                         ///< evaluate mirrored pairs once
  ContactCounts counts_;
  ContactBlock block_;
  std::vector<double> kick_q_;      ///< per grain: h/m, h/I of this step's first kick
  std::int64_t kick_rebuilds_ = -1; ///< n_rebuilds_ when kick_q_ was made (−1: stale)
  std::vector<Vec3> force_add_;
  // Bonds (set_bonds) of p.bonds, resolved at every rebuild.
  BondLaw bond_law_;
  double bond_range_ = 0.0;
  bool bond_friction_ = false;
  std::vector<std::size_t> bond_begin_;     ///< bonds of owned grain i: [begin[i], begin[i+1])
  std::vector<std::uint32_t> bond_j_;       ///< partner's index in p (owned or ghost)
  std::vector<Vec3> bond_image_;            ///< x/y image offset: d = x_j + image − x_i
  std::vector<std::int64_t> bond_entry_;    ///< list entry of the pair, −1 when not listed
  std::vector<BondCoefficients> bond_coef_; ///< prepared law of each bond
  std::vector<double> bond_force_;          ///< F_b of the last evaluation
  std::vector<Vec3> bond_sum_;              ///< Σ_b F_b n_b per owned grain (last evaluation)
  std::vector<double> entry_bond_force_;    ///< per list entry: F_b of its bond (0: none)
  std::int64_t unresolved_bonds_ = 0;

  // Rolling/twisting history per list entry, sized only while either resistance is on.
  std::vector<Vec3> roll_;             ///< rolling rotation θ_r of entry k [rad]
  std::vector<double> twist_;          ///< twist ψ of entry k [rad]
  std::vector<std::uint8_t> has_roll_; ///< entry k touched at the last rolling evaluation
};

} // namespace wetpack::dem
