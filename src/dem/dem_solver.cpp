// Velocity-Verlet DEM with pair-once contact forces (see dem_solver.hpp).
#include "wetpack/dem/dem_solver.hpp"

#include <algorithm>
#include <bit>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#include <immintrin.h>
#define WETPACK_DEM_AVX2 1 // four lanes where the CPU has AVX2 (run-time choice)
#endif
#include "wetpack/core/avx512_section.hpp"
#if defined(WETPACK_AVX512_SECTIONS)
#define WETPACK_DEM_AVX512 1 // the flat passes eight or sixteen wide with AVX-512F (run time)
#endif
#include <cmath>
#include <limits>
#include <type_traits>
#include <unordered_map>

#include "wetpack/core/error.hpp"
#include "wetpack/parallel/reproducible_sum.hpp"

namespace wetpack::dem {
namespace {

/// Whether a is −b bit for bit (every component's sign bit flipped, nothing else).
inline bool is_negation(const Vec3& a, const Vec3& b) {
  constexpr std::uint64_t sign = std::uint64_t{1} << 63;
  for (int c = 0; c < 3; ++c)
    if (std::bit_cast<std::uint64_t>(a[c]) != (std::bit_cast<std::uint64_t>(b[c]) ^ sign))
      return false;
  return true;
}

/// Cundall's global damping of one grain: f_c −= g |f_c| sign(v_c), f_c kept where v_c = 0,
/// for the force against v and the torque against ω. Branch-free (the signs are random) and
/// exact: g |f_c| (±1) is ±(g |f_c|), i.e. g |f_c| with v_c's sign.
inline void global_damping(double g, Vec3& f, Vec3& t, const Vec3& v, const Vec3& w) {
#if defined(__SSE2__)
  const __m128d sign = _mm_set1_pd(-0.0), gv = _mm_set1_pd(g), zero = _mm_setzero_pd();
  auto damp2 = [&](__m128d a, __m128d u) {
    const __m128d ga = _mm_mul_pd(gv, _mm_andnot_pd(sign, a));
    const __m128d moved = _mm_sub_pd(a, _mm_or_pd(ga, _mm_and_pd(sign, u)));
    const __m128d on = _mm_cmpneq_pd(u, zero);
    return _mm_or_pd(_mm_and_pd(on, moved), _mm_andnot_pd(on, a));
  };
  auto damp_vec = [&](Vec3& a, const Vec3& u) {
    _mm_storeu_pd(&a.x, damp2(_mm_loadu_pd(&a.x), _mm_loadu_pd(&u.x)));
    _mm_store_sd(&a.z, damp2(_mm_load_sd(&a.z), _mm_load_sd(&u.z)));
  };
#else
  auto damp_c = [g](double a, double u) {
    return u != 0.0 ? a - std::copysign(g * std::abs(a), u) : a;
  };
  auto damp_vec = [&](Vec3& a, const Vec3& u) {
    a.x = damp_c(a.x, u.x);
    a.y = damp_c(a.y, u.y);
    a.z = damp_c(a.z, u.z);
  };
#endif
  damp_vec(f, v);
  damp_vec(t, w);
}

/// Per-entry rolling history of the list from p.rolls (matched by other id, as the springs).
void load_rolls(const Particles& p, const NeighborList& list, std::vector<Vec3>& roll,
                std::vector<double>& twist, std::vector<std::uint8_t>& has) {
  roll.assign(list.n_pairs(), Vec3{});
  twist.assign(list.n_pairs(), 0.0);
  has.assign(list.n_pairs(), 0);
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const std::vector<ContactRoll>& old = p.rolls[i];
    std::size_t k_old = 0;
    for (std::size_t k = list.begin(i); k < list.end(i) && k_old < old.size(); ++k) {
      const std::int64_t jid = p.id[list.neighbor(k)];
      while (k_old < old.size() && old[k_old].other_id < jid)
        ++k_old;
      if (k_old < old.size() && old[k_old].other_id == jid) {
        roll[k] = old[k_old].theta;
        twist[k] = old[k_old].twist;
        has[k] = 1;
      }
    }
  }
}

} // namespace

DemSolver::DemSolver(const geometry::Box& box, parallel::Decomposition& decomp,
                     const DemParams& params)
    : box_(box), decomp_(decomp), params_(params), model_(make_contact_model(params.contact)),
      dt_(params.dt), vector_width_(max_vector_width()) {
  if (!(params.skin > 0.0))
    throw InputError("DEM skin must be positive");
  if (!(params.dt >= 0.0))
    throw InputError("DEM time step must be >= 0 (0 = automatic)");
  if (!(params.global_damping >= 0.0 && params.global_damping < 1.0))
    throw InputError("global damping must be in [0, 1)");
  if (!(params.velocity_decay >= 0.0))
    throw InputError("velocity decay rate must be >= 0");
}

int DemSolver::max_vector_width() {
#if defined(WETPACK_DEM_AVX2)
  static const int width = __builtin_cpu_supports("avx512f") ? 8
                           : __builtin_cpu_supports("avx2")  ? 4
                                                             : 2;
  return width;
#elif defined(__SSE2__)
  return 2;
#else
  return 1;
#endif
}

void DemSolver::set_vector_width(int width) {
  vector_width_ = std::clamp(width, 1, max_vector_width());
}

void DemSolver::setup(Particles& p, bool evaluate) {
  double local[2] = {0.0, std::numeric_limits<double>::infinity()}, global[2];
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    local[0] = std::max(local[0], p.radius[i]);
    local[1] = std::min(
        local[1], critical_time_step(params_.contact, p.radius[i], p.mass[i], params_.dt_safety));
  }
  MPI_Allreduce(&local[0], &global[0], 1, MPI_DOUBLE, MPI_MAX, decomp_.comm());
  MPI_Allreduce(&local[1], &global[1], 1, MPI_DOUBLE, MPI_MIN, decomp_.comm());
  r_max_ = global[0];
  total_mass_ =
      parallel::reproducible_sum(decomp_.comm(), std::span<const double>(p.mass.data(), p.n_owned));
  if (params_.dt == 0.0 && dt_ == 0.0)
    dt_ = global[1];
  if (!(params_.velocity_decay * dt_ < 1.0))
    throw InputError("option -dem_velocity_decay: " + std::to_string(params_.velocity_decay) +
                     " times the DEM step " + std::to_string(dt_) +
                     " must be below 1 (velocities would reverse)");
  springs_in_list_ = false; // p comes from outside: its springs are the history
  rebuild(p);
  if (evaluate)
    compute_forces(p);
}

void DemSolver::rebuild(Particles& p) {
  if (springs_in_list_)
    store_springs(p); // migration carries p.springs
  const double range = 2.0 * r_max_ * radius_scale_ + params_.skin + bond_range_;
  double slack = 0.0; // kept grains outside their subdomain widen every rank's halo
  if (keep_owners_) {
    decomp_.keep_owned(p);
    const double local = decomp_.outside_distance(p);
    MPI_Allreduce(&local, &slack, 1, MPI_DOUBLE, MPI_MAX, decomp_.comm());
    const double narrowest = decomp_.min_width();
    if (range + 2.0 * slack > narrowest)
      throw RunError("DEM: a grain kept by its rank lies " + std::to_string(slack) +
                     " outside its subdomain, too far for the ghost halo of subdomains " +
                     std::to_string(narrowest) +
                     " wide (re-tessellate more often: "
                     "-mech_retess_fraction, or fewer ranks)");
  } else {
    decomp_.migrate(p);
  }
  decomp_.build_ghosts(p, range + slack);
  list_.build(p, box_, params_.skin, radius_scale_);
  load_springs(p);
  resolve_bonds(p);
  ++n_rebuilds_;
}

void DemSolver::set_box(Particles& p, const geometry::Box& box) {
  box_ = box;
  decomp_.set_box(box);
  rebuild(p);
  compute_forces(p);
}

void DemSolver::set_bonds(Particles& p, BondLaw law, double range, bool friction, bool evaluate) {
  if (!(range >= 0.0))
    throw InputError("DEM bond range must be >= 0");
  bond_law_ = std::move(law);
  bond_range_ = bond_law_ ? range : 0.0;
  bond_friction_ = friction && static_cast<bool>(bond_law_);
  rebuild(p);
  if (evaluate) {
    // The grains have not moved since the evaluation that advanced the contact histories for
    // their last step: this one (new bonds, so new forces and Coulomb limits) holds them, with
    // no increment dt · v_t, or every call would add one step's slip to each spring (and
    // rolling and twisting angle) of moving grains. dt_ enters an evaluation only there.
    struct Hold {
      double& dt;
      double kept;
      ~Hold() { dt = kept; }
    } hold{dt_, dt_};
    dt_ = 0.0;
    compute_forces(p);
  } else if (bond_law_) {
    bond_forces_into(p);
  }
}

// Each bond of owned grain i finds its partner among the entries of p (owned or ghost): the
// copy nearest by x/y minimum image (z images are separate ghost entries), and the list entry
// of the pair when the pair is listed (touching pairs always are).
void DemSolver::resolve_bonds(const Particles& p) {
  const std::size_t n = p.n_owned;
  bond_begin_.assign(n + 1, 0);
  bond_j_.clear();
  bond_image_.clear();
  bond_entry_.clear();
  bond_coef_.clear();
  entry_bond_force_.assign(bond_law_ ? list_.n_pairs() : 0, 0.0);
  unresolved_bonds_ = 0;
  if (!bond_law_)
    return;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> where;
  where.reserve(p.size());
  for (std::size_t j = 0; j < p.size(); ++j)
    where[p.id[j]].push_back(static_cast<std::uint32_t>(j));
  for (std::size_t i = 0; i < n; ++i) {
    for (const GrainBond& b : p.bonds[i]) {
      const auto it = where.find(b.other_id);
      double best = std::numeric_limits<double>::infinity();
      std::uint32_t best_j = 0;
      Vec3 best_image{};
      if (it != where.end())
        for (const std::uint32_t j : it->second) {
          if (j == i)
            continue;
          const Vec3 raw = p.x[j] - p.x[i];
          const Vec3 d = box_.minimum_image(raw, true, true, false);
          if (dot(d, d) < best) {
            best = dot(d, d);
            best_j = j;
            best_image = d - raw;
          }
        }
      if (!(best < std::numeric_limits<double>::infinity())) {
        ++unresolved_bonds_;
        best_j = static_cast<std::uint32_t>(i); // a self bond pulls nothing (skipped)
      }
      std::int64_t entry = -1;
      for (std::size_t k = list_.begin(i); k < list_.end(i); ++k)
        if (list_.neighbor(k) == best_j)
          entry = static_cast<std::int64_t>(k);
      bond_j_.push_back(best_j);
      bond_coef_.push_back(
          bond_law_.prepare(b, p.radius[i] * radius_scale_, p.radius[best_j] * radius_scale_));
      bond_image_.push_back(best_image);
      bond_entry_.push_back(entry);
    }
    bond_begin_[i + 1] = bond_j_.size();
  }
  bond_force_.assign(bond_j_.size(), 0.0);
  bond_sum_.assign(n, Vec3{});
}

void DemSolver::bond_forces_into(const Particles& p) {
  const double s = radius_scale_;
  const bool bond_dashpot = linear_damped();
  const double c_lin = model_.params.damping_coefficient;
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    Vec3 sum{};
    const double ri = p.radius[i] * s;
    for (std::size_t b = bond_begin_[i]; b < bond_begin_[i + 1]; ++b) {
      const std::uint32_t j = bond_j_[b];
      double F = 0.0;
      if (j != i) {
        const Vec3 d = (p.x[j] + bond_image_[b]) - p.x[i];
        const double dist = std::sqrt(dot(d, d));
        const double rj = p.radius[j] * s;
        const double gap = dist - ri - rj;
        F = bond_law_.force(bond_coef_[b], gap);
        sum += (F / dist) * d; // attraction: towards j
        // The linear dashpot also acts on a bond that pulls at a gap (the authors' code damps
        // every pair of its list); a touching pair has it from the contact pass.
        if (bond_dashpot && gap > 0.0 && F > 0.0) {
          const Vec3 nrm = (1.0 / dist) * d;
          sum += (c_lin * dot(p.v[j] - p.v[i], nrm)) * nrm;
        }
      }
      bond_force_[b] = F;
      if (bond_entry_[b] >= 0)
        entry_bond_force_[static_cast<std::size_t>(bond_entry_[b])] = F;
    }
    bond_sum_[i] = sum;
  }
}

void DemSolver::load_springs(const Particles& p) {
  const std::size_t n = p.n_owned, n_pairs = list_.n_pairs();
  spring_.assign(n_pairs, Vec3{});
  has_spring_.assign(n_pairs, 0);
  m_star_.resize(n_pairs);
  r_star_.resize(n_pairs);
  const double s = radius_scale_;
  const std::size_t* off = list_.offsets();
  const std::uint32_t* nb = list_.neighbors();
  for (std::size_t i = 0; i < n; ++i) {
    const std::vector<ContactSpring>& old = p.springs[i];
    std::size_t k_old = 0;
    const double ri = p.radius[i] * s, mi = p.mass[i];
    for (std::size_t k = off[i]; k < off[i + 1]; ++k) {
      const std::uint32_t j = nb[k];
      m_star_[k] = reduced_mass(mi, p.mass[j]);
      r_star_[k] = reduced_radius(ri, p.radius[j] * s);
      const std::int64_t jid = p.id[j];
      while (k_old < old.size() && old[k_old].other_id < jid)
        ++k_old;
      if (k_old < old.size() && old[k_old].other_id == jid) {
        spring_[k] = old[k_old].spring;
        has_spring_[k] = 1;
      }
    }
  }
  r_star_scale_ = s;
  springs_in_list_ = true;
  find_mirrors(p);
  if (model_.params.rolling != RollingModel::none ||
      model_.params.twisting != TwistingModel::none) {
    load_rolls(p, list_, roll_, twist_, has_roll_);
  } else {
    roll_.clear();
    twist_.clear();
    has_roll_.clear();
  }
}

void DemSolver::store_springs(Particles& p) const {
  if (!springs_in_list_)
    return;
  const std::size_t* off = list_.offsets();
  const std::uint32_t* nb = list_.neighbors();
  const std::size_t n = std::min(p.n_owned, list_.n_owned());
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<ContactSpring>& out = p.springs[i];
    out.clear();
    for (std::size_t k = off[i]; k < off[i + 1]; ++k)
      if (has_spring_[k])
        out.push_back({p.id[nb[k]], spring_[k]});
  }
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<ContactRoll>& out = p.rolls[i];
    out.clear();
    if (!roll_.empty())
      for (std::size_t k = off[i]; k < off[i + 1]; ++k)
        if (has_roll_[k])
          out.push_back({p.id[nb[k]], roll_[k], twist_[k]});
  }
}

// h/m and h/(0.4 m r r) of grain i into q[2i], q[2i + 1].
void DemSolver::kick_factors(const Particles& p, std::size_t i, double h, double* q) const {
  const double r = p.radius[i] * radius_scale_;
#if defined(__SSE2__) // both quotients in one division (each lane the scalar quotient)
  _mm_storeu_pd(q + 2 * i,
                _mm_div_pd(_mm_set1_pd(h), _mm_set_pd(0.4 * p.mass[i] * r * r, p.mass[i])));
#else
  q[2 * i] = h / p.mass[i];
  q[2 * i + 1] = h / (0.4 * p.mass[i] * r * r);
#endif
}

void DemSolver::kick(Particles& p, bool drift) {
  const double h = 0.5 * dt_;
  // h/m and h/(0.4 m r r) per grain: computed by the step's first kick, reused by its second
  // when no rebuild has reordered the grains in between (dt, radii and masses do not change
  // within a step).
  const bool reuse = !drift && kick_rebuilds_ == n_rebuilds_ && kick_q_.size() == 2 * p.n_owned;
  if (!reuse)
    kick_q_.resize(2 * p.n_owned);
  double* __restrict q = kick_q_.data();
  bool factors_ready = reuse;
  std::size_t first = 0; // the grains before it kicked eight at a time
#if defined(WETPACK_DEM_AVX512)
  if (vector_width_ >= 8) {
    if (!factors_ready)
      for (std::size_t i = 0; i < p.n_owned; ++i)
        kick_factors(p, i, h, q);
    factors_ready = true;
    first = kick_x8(p, q, drift);
  }
#endif
  for (std::size_t i = first; i < p.n_owned; ++i) {
    if (!factors_ready)
      kick_factors(p, i, h, q);
    p.v[i] += q[2 * i] * p.force[i];
    p.omega[i] += q[2 * i + 1] * p.torque[i];
    if (drift)
      p.x[i] += dt_ * p.v[i];
  }
  kick_rebuilds_ = drift ? n_rebuilds_ : -1; // valid for the second kick of this step only
}

void DemSolver::step(Particles& p) {
  if (frozen_)
    return;
  kick(p, true); // and drift: x += dt v with the new v
  // Exact reduction (max): the rebuild decision is the same on any number of ranks.
  double local = list_.max_displacement(p, vector_width_ >= 8), global = 0.0;
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MAX, decomp_.comm());
  const double growth = 2.0 * r_max_ * std::max(0.0, radius_scale_ - list_.radius_scale());
  if (2.0 * global + growth > params_.skin || radius_scale_ < list_.radius_scale())
    rebuild(p);
  else
    decomp_.refresh_ghosts(p);
  compute_forces(p);
  kick(p);
  if (params_.velocity_decay > 0.0) {
    // The authors' global damping: v, ω ← (1 − γ Δt) v, ω after every step.
    const double keep = 1.0 - params_.velocity_decay * dt_;
    for (std::size_t i = 0; i < p.n_owned; ++i) {
      p.v[i] *= keep;
      p.omega[i] *= keep;
    }
  }
  if (zero_momentum_)
    remove_mean_velocity(p);
  ++n_steps_;
}

void DemSolver::run(Particles& p, std::int64_t n) {
  for (std::int64_t k = 0; k < n; ++k)
    step(p);
  store_springs(p);
}

// The force loop. Every owned grain sums its contacts in its list (neighbour-id) order with
// the expressions of contact_law.hpp in their order, so the forces are bit for bit those of
// the plain loop "each grain evaluates each of its contacts" (and so the same on any number
// of ranks). What makes it fast (24 Dec: 5.2e6 -> 9.2e6 particle-steps/s in the dense phase,
// benchmarks/dem_throughput.sh; same checksum):
// - no per-step allocation or merge (springs per list entry), reduced masses and radii once
//   per build, the diagnostics left to stats();
// - pair-once: a pair of owned grains seen without a periodic image is evaluated by its lower
//   index only. With d = x_j − x_i exact, every expression of a contact is odd or even under
//   i <-> j in IEEE arithmetic (negations, and commutative products and sums, are exact), so
//   the mirror entry's force is the negation and its torque cross(r_j n, F_t). Its spring is
//   the negation too, unless the two springs differ (a pair seen through an image until the
//   last rebuild, where d = (x_j + image) − x_i is not exactly odd): then the mirror evolves
//   its own. Image pairs and ghost pairs (the other side is on another rank) stay two-sided,
//   and so does every pair while bond friction or a moment law is on;
// - flat passes over the contacts to evaluate, in blocks, two (SSE2) or four (AVX2, chosen at
//   run time) contacts side by side: each lane does the scalar operations in their order, and
//   IEEE square roots and quotients are correctly rounded, so the lanes are the scalar bits;
// - the global damping applied in the summing pass, branch-free.
// The verification test `pair-once contact evaluation …` holds every width and pair-once
// against the plain loop bit for bit.
void DemSolver::compute_forces(Particles& p) {
  const bool spring = model_.params.tangential == TangentialModel::spring;
  if (!spring)
    std::fill(has_spring_.begin(), has_spring_.end(), std::uint8_t{0});
  if (bond_law_)
    bond_forces_into(p);
  // Capillary-raised Coulomb limit μ (F_n + F_b): the bond force of each list entry.
  const double* cap = bond_friction_ ? entry_bond_force_.data() : nullptr;
  const bool moments = size_moment_history();
  // Pair-once needs the mirror entries of this build; bond friction (F_b of each side is its
  // own evaluation) and the moment pass (per-side histories) keep both sides.
  const bool once = pair_once_ && !cap && !moments && mirror_.size() == list_.n_pairs();
  const std::int32_t* mirror = once ? mirror_.data() : nullptr;
  // One entry more than the list: the summing pass reads each entry as four doubles.
  entry_f_.resize(list_.n_pairs() + 1);
  if (spring) {
    entry_t_.resize(list_.n_pairs() + 1);
    entry_q_.resize(list_.n_pairs() + 1);
  }
  const std::size_t n_work = contact_tests(p, mirror);
  evaluate_contacts(p, n_work, mirror, cap);
  // The global damping right away in the sums when nothing else is added to the forces first.
  const bool damp_here = params_.global_damping > 0.0 && extra_forces.empty() && !track_unbalanced_;
  sum_contacts(p, moments, damp_here);
  springs_in_list_ = true;
  add_extra_forces_and_damping(p, damp_here);
}

// Pass 1 of compute_forces (branch-free): which entries touch (kept per grain, in list order:
// touching_, touch_off_), and which of those are evaluated here (all but the mirrors of lower
// grains: work_). An entry out of contact loses its spring. Returns the number evaluated.
std::size_t DemSolver::contact_tests(const Particles& p, const std::int32_t* mirror) {
  const std::size_t n = p.n_owned;
  const double s = radius_scale_;
  const Vec3* __restrict X = p.x.data();
  const double* __restrict R = p.radius.data();
  const std::size_t* __restrict off = list_.offsets();
  const std::uint32_t* __restrict nb = list_.neighbors();
  const Vec3* __restrict img = list_.images();
  std::uint8_t* __restrict has = has_spring_.data();
  touch_off_.resize(n + 1);
  touching_.resize(list_.n_pairs());
  work_.resize(list_.n_pairs());
  std::uint32_t* __restrict touch = touching_.data();
  std::uint32_t* __restrict work = work_.data();
  std::size_t n_touch = 0, n_work = 0;
  touch_off_[0] = 0;
  if (mirror) {
    // 1a: the contact test once per pair, over the entries evaluated here (a mirror's
    // answer is its pair's: d is exactly odd), written to both entries (a pair without a
    // mirror writes the spare slot past the end).
    const std::uint32_t* __restrict own_entry = evaluated_.data();
    const std::uint32_t* __restrict mirror_or_spare = mirror_slot_.data();
    const std::uint32_t* __restrict who = entry_owner_.data();
    std::uint8_t* __restrict in = inside_.data();
    const std::size_t n_eval = evaluated_.size();
    for (std::size_t q = 0; q < n_eval; ++q) {
      const std::uint32_t k = own_entry[q], i = who[k], j = nb[k];
      const Vec3 d = (X[j] + img[k]) - X[i];
      const double sum_r = R[i] * s + R[j] * s;
      const std::uint8_t inside = dot(d, d) < sum_r * sum_r;
      in[k] = inside;
      in[mirror_or_spare[k]] = inside;
    }
    // 1b: per grain, in list order
    const std::uint8_t* __restrict ev = evaluates_.data();
#if defined(WETPACK_DEM_AVX512)
    if (vector_width_ >= 8)
      touch_lists_x16(n, n_touch, n_work);
    else
#endif
      for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t k = off[i]; k < off[i + 1]; ++k) {
          const std::uint8_t inside = in[k];
          touch[n_touch] = static_cast<std::uint32_t>(k);
          work[n_work] = static_cast<std::uint32_t>(k);
          n_touch += inside;
          n_work += inside & ev[k];
          has[k] &= inside;
        }
        touch_off_[i + 1] = n_touch;
      }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 xi = X[i];
      const double ri = R[i] * s;
      for (std::size_t k = off[i]; k < off[i + 1]; ++k) {
        const std::uint32_t j = nb[k];
        const Vec3 d = (X[j] + img[k]) - xi;
        const double sum_r = ri + R[j] * s;
        const bool inside = dot(d, d) < sum_r * sum_r;
        touch[n_touch] = static_cast<std::uint32_t>(k);
        work[n_work] = static_cast<std::uint32_t>(k);
        n_touch += inside;
        n_work += inside;
        has[k] &= static_cast<std::uint8_t>(inside);
      }
      touch_off_[i + 1] = n_touch;
    }
  }
  counts_.touching += static_cast<std::int64_t>(n_touch);
  counts_.evaluated += static_cast<std::int64_t>(n_work);
  return n_work;
}

// Passes 2 and 3 of compute_forces, over the work list in blocks of ContactBlock::size
// contacts (their scratch stays in L1): 2a gathers; 2b the normal part (Hertz, the Tsuji
// factor) two or four contacts side by side (normal_x2, normal_x4); 3 the velocities, the
// damping, F_n n and the springs, also side by side (springs_x2, springs_x4) where springs
// are on and no bond raises the Coulomb limit, else one at a time (contact_x1).
void DemSolver::evaluate_contacts(const Particles& p, std::size_t n_work,
                                  const std::int32_t* mirror, const double* cap) {
  const double s = radius_scale_;
  const bool spring = model_.params.tangential == TangentialModel::spring;
  const bool cached_r_star = r_star_scale_ == s;
  const Vec3* __restrict X = p.x.data();
  const double* __restrict R = p.radius.data();
  const std::uint32_t* __restrict nb = list_.neighbors();
  const Vec3* __restrict img = list_.images();
  const std::uint32_t* __restrict owner = entry_owner_.data();
  ContactBlock& b = block_;
  for (std::size_t c0 = 0; c0 < n_work; c0 += ContactBlock::size) {
    b.n = std::min(ContactBlock::size, n_work - c0);
    b.work = work_.data() + c0;
    for (std::size_t c = 0; c < b.n; ++c) { // 2a
      const std::uint32_t k = b.work[c], i = owner[k], j = nb[k];
      const Vec3 d = (X[j] + img[k]) - X[i];
      const double ri = R[i] * s, rj = R[j] * s;
      b.dx[c] = d.x;
      b.dy[c] = d.y;
      b.dz[c] = d.z;
      b.ri[c] = ri;
      b.rj[c] = rj;
      b.r2[c] = dot(d, d);
      b.sum_r[c] = ri + rj;
      b.r_star[c] = cached_r_star ? r_star_[k] : reduced_radius(ri, rj);
      b.m_star[c] = m_star_[k];
    }
    std::size_t c = 0; // 2b
#if defined(WETPACK_DEM_AVX512)
    if (vector_width_ >= 8)
      c = normal_x8(b);
#endif
#if defined(WETPACK_DEM_AVX2)
    if (vector_width_ >= 4)
      c = normal_x4(b, c);
#endif
#if defined(__SSE2__)
    if (vector_width_ >= 2)
      c = normal_x2(b, c);
#endif
    for (; c < b.n; ++c)
      normal_x1(b, c);
    if (linear_damped()) // a constant dashpot in place of Tsuji's factor (every entry touches)
      std::fill(b.damping, b.damping + b.n, model_.params.damping_coefficient);
    c = 0; // 3
#if defined(WETPACK_DEM_AVX2)
    if (spring && !cap && vector_width_ >= 4)
      for (; c + 3 < b.n; c += 4)
        springs_x4(b, c, mirror, p);
#endif
#if defined(__SSE2__)
    if (spring && !cap && vector_width_ >= 2)
      for (; c + 1 < b.n; c += 2)
        springs_x2(b, c, mirror, p);
#endif
    for (; c < b.n; ++c)
      contact_x1(b, c, mirror, cap, p);
  }
}

// Pass 2b for contact c of the block: |d|, δ, a = √(R* δ), F_n = ((4/3) E*) a δ (hertz_normal's
// products in its order), dF_n/dδ = (2 E*) a, 1/|d|, and δ > 0 ? α √(m* F_n/δ) : 0 (the
// factor of tsuji_damping's v_n).
void DemSolver::normal_x1(ContactBlock& b, std::size_t c) const {
  const double e_star = model_.pair_modulus;
  const double dist = std::sqrt(b.r2[c]);
  const double delta = b.sum_r[c] - dist;
  const double a = std::sqrt(b.r_star[c] * delta);
  const double fn = (4.0 / 3.0) * e_star * a * delta;
  b.f_n[c] = fn;
  b.stiffness[c] = 2.0 * e_star * a;
  b.inv_dist[c] = 1.0 / dist;
  b.damping[c] = delta > 0.0 ? model_.alpha * std::sqrt(b.m_star[c] * fn / delta) : 0.0;
}

#if defined(__SSE2__)
// normal_x1 for contacts c, c + 1, … two at a time; returns the first not done.
std::size_t DemSolver::normal_x2(ContactBlock& b, std::size_t c) const {
  const __m128d one = _mm_set1_pd(1.0), zero = _mm_setzero_pd();
  const __m128d cf = _mm_set1_pd((4.0 / 3.0) * model_.pair_modulus);
  const __m128d cs = _mm_set1_pd(2.0 * model_.pair_modulus), al = _mm_set1_pd(model_.alpha);
  for (; c + 1 < b.n; c += 2) {
    const __m128d dist = _mm_sqrt_pd(_mm_load_pd(b.r2 + c));
    const __m128d delta = _mm_sub_pd(_mm_load_pd(b.sum_r + c), dist);
    const __m128d a = _mm_sqrt_pd(_mm_mul_pd(_mm_load_pd(b.r_star + c), delta));
    const __m128d fn = _mm_mul_pd(_mm_mul_pd(cf, a), delta);
    const __m128d positive = _mm_cmpgt_pd(delta, zero);
    // δ replaced by 1 where it is not positive (no 0/0; that lane gives 0)
    const __m128d safe = _mm_or_pd(_mm_and_pd(positive, delta), _mm_andnot_pd(positive, one));
    const __m128d q = _mm_div_pd(_mm_mul_pd(_mm_load_pd(b.m_star + c), fn), safe);
    _mm_store_pd(b.f_n + c, fn);
    _mm_store_pd(b.stiffness + c, _mm_mul_pd(cs, a));
    _mm_store_pd(b.inv_dist + c, _mm_div_pd(one, dist));
    _mm_store_pd(b.damping + c, _mm_and_pd(positive, _mm_mul_pd(al, _mm_sqrt_pd(q))));
  }
  return c;
}
#endif

// Pass 3 for contact c of the block, one at a time: each contact writes its entry of F_n n,
// F_t and the torque (and its mirror's).
void DemSolver::contact_x1(const ContactBlock& b, std::size_t c, const std::int32_t* mirror,
                           const double* cap, const Particles& p) {
  const double dt = dt_;
  const bool damp = contact_damped();
  const bool spring = model_.params.tangential == TangentialModel::spring;
  const double mu = model_.params.friction, kappa = model_.params.kt_over_kn;
  std::uint8_t* has = has_spring_.data();
  Vec3* hist = spring_.data();
  const std::uint32_t k = b.work[c], i = entry_owner_[k], j = list_.neighbor(k);
  const double ri = b.ri[c], rj = b.rj[c]; // p.radius * s
  const Vec3 nrm = b.inv_dist[c] * b.d(c); // from i to j
  const Vec3 v_rel = (p.v[i] - p.v[j]) + cross(ri * p.omega[i] + rj * p.omega[j], nrm);
  const double v_n = dot(v_rel, nrm); // dδ/dt
  double f_n = b.f_n[c];
  if (damp) // tsuji_damping: (α √(m* F_n/δ)) v_n, and 0 (which adds nothing) where δ = 0
    f_n += b.damping[c] * v_n;
  const Vec3 fc = f_n * nrm; // subtracted
  entry_f_[k] = fc;
  const std::int32_t m = mirror ? mirror[k] : -1;
  if (m >= 0)
    entry_f_[static_cast<std::size_t>(m)] = -fc;
  if (!spring)
    return;
  const double k_t = kappa * b.stiffness[c], f_el = b.f_n[c];
  // The mirror's spring follows from this one only while it is this one negated: a pair seen
  // through an image until the last rebuild evolved two slightly different springs, and the
  // mirror then keeps evolving its own.
  const bool odd = m >= 0 && has[m] == has[k] && (!has[k] || is_negation(hist[m], hist[k]));
  Vec3 xi_t{};
  if (has[k])
    xi_t = rotate_spring(hist[k], nrm);
  xi_t += dt * (v_rel - v_n * nrm);
  const Vec3 ft = tangential_spring(k_t, mu, cap ? f_el + cap[k] : f_el, xi_t);
  entry_t_[k] = ft;
  entry_q_[k] = cross(ri * nrm, ft);
  hist[k] = xi_t;
  has[k] = 1;
  if (odd) {
    entry_t_[static_cast<std::size_t>(m)] = -ft;
    entry_q_[static_cast<std::size_t>(m)] = cross(rj * nrm, ft);
    hist[m] = -xi_t;
    has[m] = 1;
  } else if (m >= 0) {
    mirror_spring(static_cast<std::size_t>(m), nrm, v_rel, v_n, k_t, f_el, rj);
  }
}

// Pass 4 of compute_forces (per grain): the sums of its touching entries in list order as
// ever, the moment pass, gravity, bonds and (damp_here) the global damping.
void DemSolver::sum_contacts(Particles& p, bool moments, bool damp_here) {
  const bool spring = model_.params.tangential == TangentialModel::spring;
  const Vec3 gravity = params_.gravity;
  const Vec3* __restrict EF = entry_f_.data();
  const Vec3* __restrict ET = entry_t_.data();
  const Vec3* __restrict EQ = entry_q_.data();
  const std::uint32_t* __restrict touch = touching_.data();
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    Vec3 f{}, t{};
    const std::size_t c_begin = touch_off_[i], c_end = touch_off_[i + 1];
#if defined(WETPACK_DEM_AVX2)
    if (spring && vector_width_ >= 4) {
      sum_springs_x4(touch + c_begin, c_end - c_begin, f, t);
    } else
#endif
#if defined(__SSE2__)
        if (spring) { // x and y in one register, z alone: the same sums component by component
      __m128d fxy = _mm_setzero_pd(), txy = _mm_setzero_pd();
      double fz = 0.0, tz = 0.0;
      for (std::size_t c = c_begin; c < c_end; ++c) {
        const std::size_t k = touch[c];
        fxy = _mm_add_pd(_mm_sub_pd(fxy, _mm_loadu_pd(&EF[k].x)), _mm_loadu_pd(&ET[k].x));
        fz = (fz - EF[k].z) + ET[k].z;
        txy = _mm_add_pd(txy, _mm_loadu_pd(&EQ[k].x));
        tz += EQ[k].z;
      }
      _mm_storeu_pd(&f.x, fxy);
      _mm_storeu_pd(&t.x, txy);
      f.z = fz;
      t.z = tz;
    } else
#endif
      for (std::size_t c = c_begin; c < c_end; ++c) {
        const std::size_t k = touch[c];
        f -= EF[k];
        if (spring) {
          f += ET[k];
          t += EQ[k];
        }
      }
    if (moments) { // rolling and twisting springs over pass 1's touching entries
      const std::size_t k_begin = list_.begin(i);
      rel_touch_.resize(c_end - c_begin);
      for (std::size_t c = c_begin; c < c_end; ++c)
        rel_touch_[c - c_begin] = touch[c] - static_cast<std::uint32_t>(k_begin);
      t += moment_pass(p, i, rel_touch_.data(), c_end - c_begin);
    }
    p.force[i] = f + p.mass[i] * gravity;
    if (bond_law_)
      p.force[i] += bond_sum_[i];
    p.torque[i] = t;
    if (damp_here)
      global_damping(params_.global_damping, p.force[i], p.torque[i], p.v[i], p.omega[i]);
  }
}

// The mirror's own spring, as its own evaluation would make it (the pair's spring is not
// this one negated): normal −n, relative velocity −v_rel, the same v_n, k_t and F_n.
void DemSolver::mirror_spring(std::size_t m, const Vec3& nrm, const Vec3& v_rel, double v_n,
                              double k_t, double f_el, double rj) {
  const Vec3 n_j = -nrm, v_j = -v_rel;
  Vec3 xi_j{};
  if (has_spring_[m])
    xi_j = rotate_spring(spring_[m], n_j);
  xi_j += dt_ * (v_j - v_n * n_j);
  const Vec3 ft_j = tangential_spring(k_t, model_.params.friction, f_el, xi_j);
  entry_t_[m] = ft_j;
  entry_q_[m] = cross(rj * n_j, ft_j);
  spring_[m] = xi_j;
  has_spring_[m] = 1;
  ++counts_.own_mirror_springs;
}

#if defined(__SSE2__)
namespace {
/// Two Vec3 (lane 0: a, lane 1: b) as three registers of x, y and z.
struct V2 {
  __m128d x, y, z;
};
inline V2 load2(const Vec3& a, const Vec3& b) {
  return {_mm_set_pd(b.x, a.x), _mm_set_pd(b.y, a.y), _mm_set_pd(b.z, a.z)};
}
inline void store2(const V2& v, Vec3& a, Vec3& b) {
  _mm_storel_pd(&a.x, v.x);
  _mm_storel_pd(&a.y, v.y);
  _mm_storel_pd(&a.z, v.z);
  _mm_storeh_pd(&b.x, v.x);
  _mm_storeh_pd(&b.y, v.y);
  _mm_storeh_pd(&b.z, v.z);
}
inline V2 add2(const V2& a, const V2& b) {
  return {_mm_add_pd(a.x, b.x), _mm_add_pd(a.y, b.y), _mm_add_pd(a.z, b.z)};
}
inline V2 sub2(const V2& a, const V2& b) {
  return {_mm_sub_pd(a.x, b.x), _mm_sub_pd(a.y, b.y), _mm_sub_pd(a.z, b.z)};
}
inline V2 scale2(const V2& a, __m128d s) { // operator*(double, Vec3): a.c * s
  return {_mm_mul_pd(a.x, s), _mm_mul_pd(a.y, s), _mm_mul_pd(a.z, s)};
}
inline __m128d dot2(const V2& a, const V2& b) { // (a.x b.x + a.y b.y) + a.z b.z
  return _mm_add_pd(_mm_add_pd(_mm_mul_pd(a.x, b.x), _mm_mul_pd(a.y, b.y)), _mm_mul_pd(a.z, b.z));
}
inline V2 cross2(const V2& a, const V2& b) {
  return {_mm_sub_pd(_mm_mul_pd(a.y, b.z), _mm_mul_pd(a.z, b.y)),
          _mm_sub_pd(_mm_mul_pd(a.z, b.x), _mm_mul_pd(a.x, b.z)),
          _mm_sub_pd(_mm_mul_pd(a.x, b.y), _mm_mul_pd(a.y, b.x))};
}
inline __m128d select(__m128d mask, __m128d a, __m128d b) { // mask ? a : b
  return _mm_or_pd(_mm_and_pd(mask, a), _mm_andnot_pd(mask, b));
}
inline V2 select2(__m128d mask, const V2& a, const V2& b) {
  return {select(mask, a.x, b.x), select(mask, a.y, b.y), select(mask, a.z, b.z)};
}
inline __m128d lanes(bool a, bool b) { // all-ones where true
  return _mm_castsi128_pd(_mm_set_epi64x(b ? -1 : 0, a ? -1 : 0));
}
inline V2 negate2(const V2& a) {
  const __m128d sign = _mm_set1_pd(-0.0);
  return {_mm_xor_pd(a.x, sign), _mm_xor_pd(a.y, sign), _mm_xor_pd(a.z, sign)};
}
} // namespace

// Pass 3 of compute_forces for contacts c and c + 1 of the block, springs on and no bond
// friction: each lane is the scalar loop's arithmetic in its order (rotate_spring and
// tangential_spring with their branches as selects).
void DemSolver::springs_x2(const ContactBlock& b, std::size_t c, const std::int32_t* mirror,
                           const Particles& p) {
  const std::uint32_t* wk = b.work;
  const std::uint32_t* nb = list_.neighbors();
  const std::uint32_t* owner = entry_owner_.data();
  const double *invv = b.inv_dist, *fnv = b.f_n, *stiffv = b.stiffness, *dampv = b.damping;
  const bool damp = contact_damped();
  Vec3 *EF = entry_f_.data(), *ET = entry_t_.data(), *EQ = entry_q_.data();
  const std::uint32_t k0 = wk[c], k1 = wk[c + 1];
  const std::uint32_t i0 = owner[k0], i1 = owner[k1], j0 = nb[k0], j1 = nb[k1];
  const __m128d ri = _mm_loadu_pd(b.ri + c), rj = _mm_loadu_pd(b.rj + c); // p.radius * s
  const V2 nrm = scale2(V2{_mm_loadu_pd(b.dx + c), _mm_loadu_pd(b.dy + c), _mm_loadu_pd(b.dz + c)},
                        _mm_loadu_pd(invv + c));
  const V2 w = add2(scale2(load2(p.omega[i0], p.omega[i1]), ri),
                    scale2(load2(p.omega[j0], p.omega[j1]), rj));
  const V2 v_rel = add2(sub2(load2(p.v[i0], p.v[i1]), load2(p.v[j0], p.v[j1])), cross2(w, nrm));
  const __m128d v_n = dot2(v_rel, nrm);
  const __m128d f_el = _mm_loadu_pd(fnv + c);
  __m128d f_n = f_el;
  if (damp)
    f_n = _mm_add_pd(f_n, _mm_mul_pd(_mm_loadu_pd(dampv + c), v_n));
  const V2 fc = scale2(nrm, f_n);
  store2(fc, EF[k0], EF[k1]);
  const std::int32_t m0 = mirror ? mirror[k0] : -1, m1 = mirror ? mirror[k1] : -1;
  Vec3 tmp0, tmp1;
  if (m0 >= 0 || m1 >= 0)
    store2(negate2(fc), m0 >= 0 ? EF[m0] : tmp0, m1 >= 0 ? EF[m1] : tmp1);
  std::uint8_t* has = has_spring_.data();
  Vec3* hist = spring_.data();
  const bool odd0 = m0 >= 0 && has[m0] == has[k0] && (!has[k0] || is_negation(hist[m0], hist[k0]));
  const bool odd1 = m1 >= 0 && has[m1] == has[k1] && (!has[k1] || is_negation(hist[m1], hist[k1]));
  const __m128d kappa = _mm_set1_pd(model_.params.kt_over_kn);
  const __m128d k_t = _mm_mul_pd(kappa, _mm_loadu_pd(stiffv + c));
  // rotate_spring(hist[k], nrm) where it had a spring, 0 elsewhere
  const V2 xi = load2(hist[k0], hist[k1]);
  const __m128d zero = _mm_setzero_pd();
  const __m128d len2 = dot2(xi, xi);
  const V2 pp = sub2(xi, scale2(nrm, dot2(xi, nrm)));
  const __m128d p2 = dot2(pp, pp);
  const V2 turned = scale2(pp, _mm_sqrt_pd(_mm_div_pd(len2, p2)));
  const V2 rotated = select2(_mm_cmpeq_pd(len2, zero), xi,
                             select2(_mm_cmpgt_pd(p2, zero), turned, V2{zero, zero, zero}));
  const __m128d had = lanes(has[k0] != 0, has[k1] != 0);
  V2 xi_t = select2(had, rotated, V2{zero, zero, zero});
  xi_t = add2(xi_t, scale2(sub2(v_rel, scale2(nrm, v_n)), _mm_set1_pd(dt_)));
  // tangential_spring(k_t, μ, F_n, ξ)
  const __m128d minus_kt = _mm_xor_pd(k_t, _mm_set1_pd(-0.0));
  V2 f = scale2(xi_t, minus_kt);
  const __m128d f2 = dot2(f, f);
  const __m128d limit = _mm_mul_pd(_mm_set1_pd(model_.params.friction), f_el);
  const __m128d slides = _mm_cmpgt_pd(f2, _mm_mul_pd(limit, limit));
  if (_mm_movemask_pd(slides) != 0) {
    const V2 f_s = scale2(f, _mm_div_pd(limit, _mm_sqrt_pd(f2)));
    const V2 xi_s = scale2(f_s, _mm_div_pd(_mm_set1_pd(-1.0), k_t));
    f = select2(slides, f_s, f);
    xi_t = select2(slides, xi_s, xi_t);
  }
  store2(f, ET[k0], ET[k1]);
  store2(cross2(scale2(nrm, ri), f), EQ[k0], EQ[k1]);
  store2(xi_t, hist[k0], hist[k1]);
  has[k0] = 1;
  has[k1] = 1;
  if (m0 < 0 && m1 < 0)
    return;
  const V2 q_j = cross2(scale2(nrm, rj), f);
  Vec3 a0, a1, b0, b1, c0, c1;
  store2(negate2(f), a0, a1);
  store2(q_j, b0, b1);
  store2(negate2(xi_t), c0, c1);
  auto lane = [&](int l, std::int32_t m, bool odd, const Vec3& nf, const Vec3& q, const Vec3& nx) {
    if (odd) {
      ET[m] = nf;
      EQ[m] = q;
      hist[m] = nx;
      has[m] = 1;
    } else if (m >= 0) {
      double buf[2];
      auto at = [&](__m128d v) {
        _mm_storeu_pd(buf, v);
        return buf[l];
      };
      const Vec3 n_l{at(nrm.x), at(nrm.y), at(nrm.z)};
      const Vec3 v_l{at(v_rel.x), at(v_rel.y), at(v_rel.z)};
      const double vn_l = at(v_n), kt_l = at(k_t), fel_l = at(f_el), rj_l = at(rj);
      mirror_spring(static_cast<std::size_t>(m), n_l, v_l, vn_l, kt_l, fel_l, rj_l);
    }
  };
  lane(0, m0, odd0, a0, b0, c0);
  lane(1, m1, odd1, a1, b1, c1);
}
#endif

#if defined(WETPACK_DEM_AVX2)
// Four lanes with AVX2 (chosen at run time when the CPU has it: vector_width_ 4). AVX2 alone
// enables no FMA, so nothing is contracted: each lane is again the scalar arithmetic.
#pragma GCC push_options
#pragma GCC target("avx2")
namespace {
struct V4 {
  __m256d x, y, z;
};
inline V4 load4(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return {_mm256_set_pd(d.x, c.x, b.x, a.x), _mm256_set_pd(d.y, c.y, b.y, a.y),
          _mm256_set_pd(d.z, c.z, b.z, a.z)};
}
inline void store4(const V4& v, Vec3* const out[4]) {
  alignas(32) double x[4], y[4], z[4];
  _mm256_store_pd(x, v.x);
  _mm256_store_pd(y, v.y);
  _mm256_store_pd(z, v.z);
  for (int l = 0; l < 4; ++l)
    *out[l] = {x[l], y[l], z[l]};
}
inline V4 add4(const V4& a, const V4& b) {
  return {_mm256_add_pd(a.x, b.x), _mm256_add_pd(a.y, b.y), _mm256_add_pd(a.z, b.z)};
}
inline V4 sub4(const V4& a, const V4& b) {
  return {_mm256_sub_pd(a.x, b.x), _mm256_sub_pd(a.y, b.y), _mm256_sub_pd(a.z, b.z)};
}
inline V4 scale4(const V4& a, __m256d s) {
  return {_mm256_mul_pd(a.x, s), _mm256_mul_pd(a.y, s), _mm256_mul_pd(a.z, s)};
}
inline __m256d dot4(const V4& a, const V4& b) {
  return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a.x, b.x), _mm256_mul_pd(a.y, b.y)),
                       _mm256_mul_pd(a.z, b.z));
}
inline V4 cross4(const V4& a, const V4& b) {
  return {_mm256_sub_pd(_mm256_mul_pd(a.y, b.z), _mm256_mul_pd(a.z, b.y)),
          _mm256_sub_pd(_mm256_mul_pd(a.z, b.x), _mm256_mul_pd(a.x, b.z)),
          _mm256_sub_pd(_mm256_mul_pd(a.x, b.y), _mm256_mul_pd(a.y, b.x))};
}
inline __m256d select4(__m256d mask, __m256d a, __m256d b) {
  return _mm256_or_pd(_mm256_and_pd(mask, a), _mm256_andnot_pd(mask, b));
}
inline V4 select4(__m256d mask, const V4& a, const V4& b) {
  return {select4(mask, a.x, b.x), select4(mask, a.y, b.y), select4(mask, a.z, b.z)};
}
inline V4 negate4(const V4& a) {
  const __m256d sign = _mm256_set1_pd(-0.0);
  return {_mm256_xor_pd(a.x, sign), _mm256_xor_pd(a.y, sign), _mm256_xor_pd(a.z, sign)};
}
} // namespace

// normal_x1 for groups of four contacts from contact c; returns the first not done.
std::size_t DemSolver::normal_x4(ContactBlock& b, std::size_t c) const {
  const double c_force = (4.0 / 3.0) * model_.pair_modulus, c_stiff = 2.0 * model_.pair_modulus;
  const double alpha = model_.alpha;
  const std::size_t nb_c = b.n;
  double *r2v = b.r2, *sumv = b.sum_r, *msv = b.m_star, *fnv = b.f_n, *stiffv = b.stiffness;
  double *invv = b.inv_dist, *dampv = b.damping;
  const double* rsv = b.r_star;
  const __m256d one = _mm256_set1_pd(1.0), zero = _mm256_setzero_pd();
  const __m256d cf = _mm256_set1_pd(c_force), cs = _mm256_set1_pd(c_stiff);
  const __m256d al = _mm256_set1_pd(alpha);
  for (; c + 3 < nb_c; c += 4) {
    const __m256d dist = _mm256_sqrt_pd(_mm256_loadu_pd(r2v + c));
    const __m256d delta = _mm256_sub_pd(_mm256_loadu_pd(sumv + c), dist);
    const __m256d a = _mm256_sqrt_pd(_mm256_mul_pd(_mm256_loadu_pd(rsv + c), delta));
    const __m256d fn = _mm256_mul_pd(_mm256_mul_pd(cf, a), delta);
    const __m256d positive = _mm256_cmp_pd(delta, zero, _CMP_GT_OQ);
    const __m256d safe = select4(positive, delta, one);
    const __m256d q = _mm256_div_pd(_mm256_mul_pd(_mm256_loadu_pd(msv + c), fn), safe);
    _mm256_storeu_pd(fnv + c, fn);
    _mm256_storeu_pd(stiffv + c, _mm256_mul_pd(cs, a));
    _mm256_storeu_pd(invv + c, _mm256_div_pd(one, dist));
    _mm256_storeu_pd(dampv + c, _mm256_and_pd(positive, _mm256_mul_pd(al, _mm256_sqrt_pd(q))));
  }
  return c;
}

// Pass 3 for contacts c … c + 3 of the block: springs_x2 with four lanes.
void DemSolver::springs_x4(const ContactBlock& b, std::size_t c, const std::int32_t* mirror,
                           const Particles& p) {
  const std::uint32_t* wk = b.work;
  const std::uint32_t* nb = list_.neighbors();
  const std::uint32_t* owner = entry_owner_.data();
  const double *invv = b.inv_dist, *fnv = b.f_n, *stiffv = b.stiffness, *dampv = b.damping;
  const bool damp = contact_damped();
  Vec3 *EF = entry_f_.data(), *ET = entry_t_.data(), *EQ = entry_q_.data();
  std::uint32_t k[4], i[4], j[4];
  std::int32_t m[4];
  for (int l = 0; l < 4; ++l) {
    k[l] = wk[c + l];
    i[l] = owner[k[l]];
    j[l] = nb[k[l]];
    m[l] = mirror ? mirror[k[l]] : -1;
  }
  const __m256d ri = _mm256_loadu_pd(b.ri + c), rj = _mm256_loadu_pd(b.rj + c); // radius * s
  const V4 nrm =
      scale4(V4{_mm256_loadu_pd(b.dx + c), _mm256_loadu_pd(b.dy + c), _mm256_loadu_pd(b.dz + c)},
             _mm256_loadu_pd(invv + c));
  const V4 w = add4(scale4(load4(p.omega[i[0]], p.omega[i[1]], p.omega[i[2]], p.omega[i[3]]), ri),
                    scale4(load4(p.omega[j[0]], p.omega[j[1]], p.omega[j[2]], p.omega[j[3]]), rj));
  const V4 v_rel = add4(sub4(load4(p.v[i[0]], p.v[i[1]], p.v[i[2]], p.v[i[3]]),
                             load4(p.v[j[0]], p.v[j[1]], p.v[j[2]], p.v[j[3]])),
                        cross4(w, nrm));
  const __m256d v_n = dot4(v_rel, nrm);
  const __m256d f_el = _mm256_loadu_pd(fnv + c);
  __m256d f_n = f_el;
  if (damp)
    f_n = _mm256_add_pd(f_n, _mm256_mul_pd(_mm256_loadu_pd(dampv + c), v_n));
  const V4 fc = scale4(nrm, f_n);
  Vec3 spare[4];
  Vec3* const own_f[4] = {&EF[k[0]], &EF[k[1]], &EF[k[2]], &EF[k[3]]};
  store4(fc, own_f);
  const bool any_mirror = m[0] >= 0 || m[1] >= 0 || m[2] >= 0 || m[3] >= 0;
  if (any_mirror) {
    Vec3* const mir_f[4] = {m[0] >= 0 ? &EF[m[0]] : &spare[0], m[1] >= 0 ? &EF[m[1]] : &spare[1],
                            m[2] >= 0 ? &EF[m[2]] : &spare[2], m[3] >= 0 ? &EF[m[3]] : &spare[3]};
    store4(negate4(fc), mir_f);
  }
  std::uint8_t* has = has_spring_.data();
  Vec3* hist = spring_.data();
  // odd: is_negation(hist[m], hist[k]) for the four lanes at once (bitwise, as integers).
  const Vec3 none{};
  const V4 xm = load4(m[0] >= 0 ? hist[m[0]] : none, m[1] >= 0 ? hist[m[1]] : none,
                      m[2] >= 0 ? hist[m[2]] : none, m[3] >= 0 ? hist[m[3]] : none);
  const V4 xi = load4(hist[k[0]], hist[k[1]], hist[k[2]], hist[k[3]]); // also rotated below
  const V4 xk_neg = negate4(xi);
  const __m256i eq = _mm256_and_si256(
      _mm256_and_si256(
          _mm256_cmpeq_epi64(_mm256_castpd_si256(xm.x), _mm256_castpd_si256(xk_neg.x)),
          _mm256_cmpeq_epi64(_mm256_castpd_si256(xm.y), _mm256_castpd_si256(xk_neg.y))),
      _mm256_cmpeq_epi64(_mm256_castpd_si256(xm.z), _mm256_castpd_si256(xk_neg.z)));
  const int negated = _mm256_movemask_pd(_mm256_castsi256_pd(eq));
  bool odd[4];
  for (int l = 0; l < 4; ++l)
    odd[l] = m[l] >= 0 && has[m[l]] == has[k[l]] && (!has[k[l]] || ((negated >> l) & 1));
  const __m256d k_t =
      _mm256_mul_pd(_mm256_set1_pd(model_.params.kt_over_kn), _mm256_loadu_pd(stiffv + c));
  const __m256d zero = _mm256_setzero_pd();
  const V4 zero3{zero, zero, zero};
  const __m256d len2 = dot4(xi, xi);
  const V4 pp = sub4(xi, scale4(nrm, dot4(xi, nrm)));
  const __m256d p2 = dot4(pp, pp);
  const V4 turned = scale4(pp, _mm256_sqrt_pd(_mm256_div_pd(len2, p2)));
  const V4 rotated = select4(_mm256_cmp_pd(len2, zero, _CMP_EQ_OQ), xi,
                             select4(_mm256_cmp_pd(p2, zero, _CMP_GT_OQ), turned, zero3));
  const __m256d had = _mm256_castsi256_pd(_mm256_set_epi64x(
      has[k[3]] ? -1 : 0, has[k[2]] ? -1 : 0, has[k[1]] ? -1 : 0, has[k[0]] ? -1 : 0));
  V4 xi_t = select4(had, rotated, zero3);
  xi_t = add4(xi_t, scale4(sub4(v_rel, scale4(nrm, v_n)), _mm256_set1_pd(dt_)));
  const __m256d minus_kt = _mm256_xor_pd(k_t, _mm256_set1_pd(-0.0));
  V4 f = scale4(xi_t, minus_kt);
  const __m256d f2 = dot4(f, f);
  const __m256d limit = _mm256_mul_pd(_mm256_set1_pd(model_.params.friction), f_el);
  const __m256d slides = _mm256_cmp_pd(f2, _mm256_mul_pd(limit, limit), _CMP_GT_OQ);
  if (_mm256_movemask_pd(slides) != 0) {
    const V4 f_s = scale4(f, _mm256_div_pd(limit, _mm256_sqrt_pd(f2)));
    const V4 xi_s = scale4(f_s, _mm256_div_pd(_mm256_set1_pd(-1.0), k_t));
    f = select4(slides, f_s, f);
    xi_t = select4(slides, xi_s, xi_t);
  }
  Vec3* const own_t[4] = {&ET[k[0]], &ET[k[1]], &ET[k[2]], &ET[k[3]]};
  Vec3* const own_q[4] = {&EQ[k[0]], &EQ[k[1]], &EQ[k[2]], &EQ[k[3]]};
  Vec3* const own_h[4] = {&hist[k[0]], &hist[k[1]], &hist[k[2]], &hist[k[3]]};
  store4(f, own_t);
  store4(cross4(scale4(nrm, ri), f), own_q);
  store4(xi_t, own_h);
  for (int l = 0; l < 4; ++l)
    has[k[l]] = 1;
  if (!any_mirror)
    return;
  Vec3 nf[4], q[4], nx[4];
  Vec3* const to_nf[4] = {&nf[0], &nf[1], &nf[2], &nf[3]};
  Vec3* const to_q[4] = {&q[0], &q[1], &q[2], &q[3]};
  Vec3* const to_nx[4] = {&nx[0], &nx[1], &nx[2], &nx[3]};
  store4(negate4(f), to_nf);
  store4(cross4(scale4(nrm, rj), f), to_q);
  store4(negate4(xi_t), to_nx);
  alignas(32) double b_nx[4], b_ny[4], b_nz[4], b_vx[4], b_vy[4], b_vz[4], b_vn[4], b_kt[4],
      b_fel[4], b_rj[4];
  bool extracted = false;
  for (int l = 0; l < 4; ++l) {
    if (odd[l]) {
      ET[m[l]] = nf[l];
      EQ[m[l]] = q[l];
      hist[m[l]] = nx[l];
      has[m[l]] = 1;
    } else if (m[l] >= 0) {
      if (!extracted) {
        _mm256_store_pd(b_nx, nrm.x);
        _mm256_store_pd(b_ny, nrm.y);
        _mm256_store_pd(b_nz, nrm.z);
        _mm256_store_pd(b_vx, v_rel.x);
        _mm256_store_pd(b_vy, v_rel.y);
        _mm256_store_pd(b_vz, v_rel.z);
        _mm256_store_pd(b_vn, v_n);
        _mm256_store_pd(b_kt, k_t);
        _mm256_store_pd(b_fel, f_el);
        _mm256_store_pd(b_rj, rj);
        extracted = true;
      }
      mirror_spring(static_cast<std::size_t>(m[l]), Vec3{b_nx[l], b_ny[l], b_nz[l]},
                    Vec3{b_vx[l], b_vy[l], b_vz[l]}, b_vn[l], b_kt[l], b_fel[l], b_rj[l]);
    }
  }
}
// sum_contacts' sums of one grain with x, y, z (and the next entry's x, ignored) in one
// register: the same operations component by component.
void DemSolver::sum_springs_x4(const std::uint32_t* touch, std::size_t n, Vec3& f, Vec3& t) const {
  __m256d fv = _mm256_setzero_pd(), tv = _mm256_setzero_pd();
  const Vec3 *EF = entry_f_.data(), *ET = entry_t_.data(), *EQ = entry_q_.data();
  for (std::size_t c = 0; c < n; ++c) {
    const std::size_t k = touch[c];
    fv = _mm256_add_pd(_mm256_sub_pd(fv, _mm256_loadu_pd(&EF[k].x)), _mm256_loadu_pd(&ET[k].x));
    tv = _mm256_add_pd(tv, _mm256_loadu_pd(&EQ[k].x));
  }
  alignas(32) double a[4], b[4];
  _mm256_store_pd(a, fv);
  _mm256_store_pd(b, tv);
  f = {a[0], a[1], a[2]};
  t = {b[0], b[1], b[2]};
}
#pragma GCC pop_options
#endif

#if defined(WETPACK_DEM_AVX512)
// AVX-512F (chosen at run time when the CPU has it: vector_width_ 8) for the flat passes: the
// normal part eight contacts at a time (normal_x4's operations in their order), the kick and
// drift eight grains at a time, pass 1b sixteen entries at a time. AVX-512F has fused
// multiply-adds, so contraction is switched off here: each lane is again the scalar
// arithmetic. The spring pass stays four lanes wide at width 8: an eight-lane springs_x8 (the
// same bits) ran the dense phase at 7.6e6 particle-steps/s against 9.4e6 (24 Dec), as did
// springs_x4 compiled with AVX-512VL's 32 registers. Together with the rebuild check's
// eight-wide largest displacement (NeighborList) these took the dense phase from 9.2e6 to
// 1.02–1.03e7 (README "Benchmarks").
WETPACK_AVX512_BEGIN
namespace {
inline __m512d select8(__mmask8 mask, __m512d a, __m512d b) { // mask ? a : b
  return _mm512_mask_blend_pd(mask, b, a);
}
} // namespace

static_assert(sizeof(Vec3) == 3 * sizeof(double) && std::is_standard_layout_v<Vec3>);

// The kick (and drift) of kick() for grains 0, 8, 16, … eight at a time over the flat x, y, z
// arrays: each component v + (h/m) F, ω + (h/I) T, x + Δt v as the Vec3 operators compute it.
// Returns the first grain not done.
std::size_t DemSolver::kick_x8(Particles& p, const double* q, bool drift) {
  const std::size_t n = p.n_owned;
  // Vec3 is three doubles, x first (no member access through a null pointer when empty).
  double* v = reinterpret_cast<double*>(p.v.data());
  double* w = reinterpret_cast<double*>(p.omega.data());
  double* x = reinterpret_cast<double*>(p.x.data());
  const double* f = reinterpret_cast<const double*>(p.force.data());
  const double* t = reinterpret_cast<const double*>(p.torque.data());
  // Lane l of the p-th of three registers over 24 components holds grain (8p + l) / 3, whose
  // factors are q[2 g] (translation) and q[2 g + 1] (rotation) among the 16 of the 8 grains.
  const __m512i gv[3] = {_mm512_set_epi64(4, 4, 2, 2, 2, 0, 0, 0),
                         _mm512_set_epi64(10, 8, 8, 8, 6, 6, 6, 4),
                         _mm512_set_epi64(14, 14, 14, 12, 12, 12, 10, 10)};
  const __m512i one = _mm512_set1_epi64(1);
  const __m512d dt = _mm512_set1_pd(dt_);
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m512d q_lo = _mm512_loadu_pd(q + 2 * i), q_hi = _mm512_loadu_pd(q + 2 * i + 8);
    for (int part = 0; part < 3; ++part) {
      const std::size_t o = 3 * i + 8 * static_cast<std::size_t>(part);
      const __m512d qv = _mm512_permutex2var_pd(q_lo, gv[part], q_hi);
      const __m512d qw = _mm512_permutex2var_pd(q_lo, _mm512_add_epi64(gv[part], one), q_hi);
      const __m512d vv =
          _mm512_add_pd(_mm512_loadu_pd(v + o), _mm512_mul_pd(qv, _mm512_loadu_pd(f + o)));
      _mm512_storeu_pd(v + o, vv);
      _mm512_storeu_pd(
          w + o, _mm512_add_pd(_mm512_loadu_pd(w + o), _mm512_mul_pd(qw, _mm512_loadu_pd(t + o))));
      if (drift)
        _mm512_storeu_pd(x + o, _mm512_add_pd(_mm512_loadu_pd(x + o), _mm512_mul_pd(dt, vv)));
    }
  }
  return i;
}

// Pass 1b sixteen entries at a time: the touching entries and those evaluated here compressed
// into their lists (in list order, as the per-grain loop writes them), has &= inside, then
// each grain's end in the touching list. The same lists and flags, integers only.
void DemSolver::touch_lists_x16(std::size_t n, std::size_t& n_touch, std::size_t& n_work) {
  const std::size_t* off = list_.offsets();
  const std::uint8_t* in = inside_.data();
  const std::uint8_t* ev = evaluates_.data();
  std::uint8_t* has = has_spring_.data();
  std::uint32_t* touch = touching_.data();
  std::uint32_t* work = work_.data();
  const std::size_t begin = off[0], end = off[n];
  // Per chunk of 16 entries: the touching entries before it and its touching mask, so that
  // each grain's end in the touching list comes without a search.
  const std::size_t chunks = (end - begin) / 16 + 1;
  chunk_before_.resize(chunks);
  chunk_mask_.resize(chunks);
  const __m512i lane = _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  std::size_t k = begin, ch = 0;
  for (; k + 16 <= end; k += 16, ++ch) {
    const __m128i in16 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(in + k));
    const __m128i ev16 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(ev + k));
    __m128i* const h = reinterpret_cast<__m128i*>(has + k);
    _mm_storeu_si128(h, _mm_and_si128(_mm_loadu_si128(h), in16));
    const __m512i t32 = _mm512_cvtepu8_epi32(in16);
    const __m512i w32 = _mm512_cvtepu8_epi32(_mm_and_si128(in16, ev16));
    const __mmask16 t = _mm512_test_epi32_mask(t32, t32);
    const __mmask16 w = _mm512_test_epi32_mask(w32, w32);
    const __m512i idx = _mm512_add_epi32(_mm512_set1_epi32(static_cast<int>(k)), lane);
    _mm512_mask_compressstoreu_epi32(touch + n_touch, t, idx);
    _mm512_mask_compressstoreu_epi32(work + n_work, w, idx);
    chunk_before_[ch] = static_cast<std::uint32_t>(n_touch);
    chunk_mask_[ch] = t;
    n_touch += static_cast<std::size_t>(__builtin_popcount(t));
    n_work += static_cast<std::size_t>(__builtin_popcount(w));
  }
  chunk_before_[ch] = static_cast<std::uint32_t>(n_touch); // the last, partial chunk
  unsigned tail = 0;
  for (; k < end; ++k) {
    const std::uint8_t inside = in[k];
    touch[n_touch] = static_cast<std::uint32_t>(k);
    work[n_work] = static_cast<std::uint32_t>(k);
    tail |= static_cast<unsigned>(inside) << (k - begin - 16 * ch);
    n_touch += inside;
    n_work += inside & ev[k];
    has[k] &= inside;
  }
  chunk_mask_[ch] = static_cast<std::uint16_t>(tail);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t e = off[i + 1] - begin, c = e / 16;
    const unsigned below = chunk_mask_[c] & ((1u << (e % 16)) - 1u);
    touch_off_[i + 1] = chunk_before_[c] + static_cast<std::size_t>(__builtin_popcount(below));
  }
}

// normal_x4 for groups of eight contacts from the first; returns the first not done.
std::size_t DemSolver::normal_x8(ContactBlock& b) const {
  const double c_force = (4.0 / 3.0) * model_.pair_modulus, c_stiff = 2.0 * model_.pair_modulus;
  const std::size_t nb_c = b.n;
  double *r2v = b.r2, *sumv = b.sum_r, *msv = b.m_star, *fnv = b.f_n, *stiffv = b.stiffness;
  double *invv = b.inv_dist, *dampv = b.damping;
  const double* rsv = b.r_star;
  const __m512d one = _mm512_set1_pd(1.0), zero = _mm512_setzero_pd();
  const __m512d cf = _mm512_set1_pd(c_force), cs = _mm512_set1_pd(c_stiff);
  const __m512d al = _mm512_set1_pd(model_.alpha);
  std::size_t c = 0;
  for (; c + 7 < nb_c; c += 8) {
    const __m512d dist = _mm512_sqrt_pd(_mm512_loadu_pd(r2v + c));
    const __m512d delta = _mm512_sub_pd(_mm512_loadu_pd(sumv + c), dist);
    const __m512d a = _mm512_sqrt_pd(_mm512_mul_pd(_mm512_loadu_pd(rsv + c), delta));
    const __m512d fn = _mm512_mul_pd(_mm512_mul_pd(cf, a), delta);
    const __mmask8 positive = _mm512_cmp_pd_mask(delta, zero, _CMP_GT_OQ);
    const __m512d safe = select8(positive, delta, one);
    const __m512d q = _mm512_div_pd(_mm512_mul_pd(_mm512_loadu_pd(msv + c), fn), safe);
    _mm512_storeu_pd(fnv + c, fn);
    _mm512_storeu_pd(stiffv + c, _mm512_mul_pd(cs, a));
    _mm512_storeu_pd(invv + c, _mm512_div_pd(one, dist));
    _mm512_storeu_pd(dampv + c,
                     _mm512_maskz_mov_pd(positive, _mm512_mul_pd(al, _mm512_sqrt_pd(q))));
  }
  return c;
}

WETPACK_AVX512_END
#endif

// For each entry k of owned grain i whose partner j is owned and seen without an image: the
// index of j's entry for i (-1 otherwise, or when j does not list i). Also each entry's owner.
void DemSolver::find_mirrors(const Particles& p) {
  const std::size_t n = std::min(p.n_owned, list_.n_owned());
  mirror_.assign(list_.n_pairs(), -1);
  const std::size_t* off = list_.offsets();
  const std::uint32_t* nb = list_.neighbors();
  const Vec3* img = list_.images();
  entry_owner_.resize(list_.n_pairs());
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = off[i]; k < off[i + 1]; ++k)
      entry_owner_[k] = static_cast<std::uint32_t>(i);
  auto no_image = [&](std::size_t k) {
    return img[k].x == 0.0 && img[k].y == 0.0 && img[k].z == 0.0;
  };
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = off[i]; k < off[i + 1]; ++k) {
      const std::uint32_t j = nb[k];
      if (j <= i || j >= n || !no_image(k))
        continue;
      for (std::size_t q = off[j]; q < off[j + 1]; ++q)
        if (nb[q] == i && no_image(q)) {
          mirror_[k] = static_cast<std::int32_t>(q);
          mirror_[q] = static_cast<std::int32_t>(k);
          break;
        }
    }
  // The entries evaluated here (all but the mirrors of lower grains), each one's mirror or
  // the spare slot, and the contact-test scratch (one byte per entry and the spare).
  const std::size_t n_pairs = list_.n_pairs();
  evaluated_.clear();
  evaluates_.assign(n_pairs, 0);
  mirror_slot_.assign(n_pairs, static_cast<std::uint32_t>(n_pairs));
  inside_.assign(n_pairs + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = off[i]; k < off[i + 1]; ++k) {
      if (mirror_[k] >= 0)
        mirror_slot_[k] = static_cast<std::uint32_t>(mirror_[k]);
      if (mirror_[k] < 0 || nb[k] > i) {
        evaluates_[k] = 1;
        evaluated_.push_back(static_cast<std::uint32_t>(k));
      }
    }
}

// Rolling and twisting history per list entry exists only while one resistance is on
// (switched on: fresh springs). Returns whether either is on.
bool DemSolver::size_moment_history() {
  const bool moments =
      model_.params.rolling != RollingModel::none || model_.params.twisting != TwistingModel::none;
  if (moments && roll_.size() != list_.n_pairs()) {
    roll_.assign(list_.n_pairs(), Vec3{});
    twist_.assign(list_.n_pairs(), 0.0);
    has_roll_.assign(list_.n_pairs(), 0);
  } else if (!moments && !roll_.empty()) {
    roll_.clear();
    twist_.clear();
    has_roll_.clear();
  }
  return moments;
}

// The moment pass of sum_contacts for owned grain i: the rolling and twisting springs over pass 1's
// touching entries (`touch`, offsets from the grain's first entry), in list order; an entry
// out of contact loses its history. Returns the moment on grain i.
Vec3 DemSolver::moment_pass(const Particles& p, std::size_t i, const std::uint32_t* touch,
                            std::size_t n_touch) {
  const RollingModel rolling = model_.params.rolling;
  const TwistingModel twisting = model_.params.twisting;
  const double mu_r = model_.params.rolling_friction, beta_r = model_.params.kr_over_kt;
  const double c_r = model_.params.roll_constant;
  const double s = radius_scale_, dt = dt_, e_star = model_.pair_modulus;
  const double mu = model_.params.friction, kappa = model_.params.kt_over_kn;
  const bool cached_r_star = r_star_scale_ == s;
  const Vec3* __restrict X = p.x.data();
  const Vec3* __restrict W = p.omega.data();
  const double* __restrict R = p.radius.data();
  const std::uint32_t* __restrict nb = list_.neighbors();
  const Vec3* __restrict img = list_.images();
  const double* __restrict r_star_k = r_star_.data();
  Vec3* __restrict theta = roll_.data();
  double* __restrict psi = twist_.data();
  std::uint8_t* __restrict has_r = has_roll_.data();
  const Vec3 xi = X[i], wi = W[i];
  const double ri = R[i] * s;
  const std::size_t k_begin = list_.offsets()[i], k_end = list_.offsets()[i + 1];
  Vec3 m{};
  std::size_t k_next = k_begin;
  for (std::size_t c = 0; c < n_touch; ++c) {
    const std::size_t k = k_begin + touch[c];
    for (; k_next < k; ++k_next)
      has_r[k_next] = 0;
    k_next = k + 1;
    const std::uint32_t j = nb[k];
    const Vec3 d = (X[j] + img[k]) - xi;
    const double rj = R[j] * s, sum_r = ri + rj;
    const double dist = std::sqrt(dot(d, d));
    const Vec3 nrm = (1.0 / dist) * d;
    const double r_star = cached_r_star ? r_star_k[k] : reduced_radius(ri, rj);
    const HertzForce hz = hertz_normal(e_star, r_star, sum_r - dist);
    const Vec3 w_rel = wi - W[j];
    const double a2 = r_star * (sum_r - dist); // Hertz contact radius a² = R* δ
    if (rolling != RollingModel::none) {
      Vec3 th{};
      if (has_r[k])
        th = rotate_spring(theta[k], nrm);
      th += dt * rolling_spin(w_rel, nrm);
      if (rolling == RollingModel::spring) {
        const double k_r = beta_r * kappa * hz.stiffness * r_star * r_star;
        m += rolling_spring(k_r, mu_r * r_star * hz.force, th);
      } else { // capdem: (4/3) (dF_n/dδ) a², limit c_r μ a_c F_n
        const double k_r = capdem_moment_stiffness(hz.stiffness, a2);
        m += rolling_spring(k_r, c_r * mu * capdem_contact_radius(a2) * hz.force, th);
      }
      theta[k] = th;
    }
    if (twisting != TwistingModel::none) {
      double ps = has_r[k] ? psi[k] : 0.0;
      ps += dt * dot(w_rel, nrm);
      if (twisting == TwistingModel::marshall) { // k_tw = ½ κ (dF_n/dδ) a², limit ⅔ μ a F_n
        const double k_tw = 0.5 * kappa * hz.stiffness * a2;
        m += twisting_spring(k_tw, (2.0 / 3.0) * mu * std::sqrt(a2) * hz.force, ps) * nrm;
      } else { // capdem: (4/3) (dF_n/dδ) a², limit c_r a_c F_n
        const double k_tw = capdem_moment_stiffness(hz.stiffness, a2);
        m += twisting_spring(k_tw, c_r * capdem_contact_radius(a2) * hz.force, ps) * nrm;
      }
      psi[k] = ps;
    }
    has_r[k] = 1;
  }
  for (; k_next < k_end; ++k_next)
    has_r[k_next] = 0;
  return m;
}

// After the pair loop: the extra force contributions, then Cundall's global damping (unless
// the pair loop applied it already: `damped`).
void DemSolver::add_extra_forces_and_damping(Particles& p, bool damped) {
  const std::size_t n = p.n_owned;

  for (const ForceContribution& c : extra_forces) {
    force_add_.assign(n, Vec3{});
    c.add(p, force_add_);
    for (std::size_t i = 0; i < n; ++i)
      p.force[i] += force_add_[i];
  }

  if (track_unbalanced_) {
    double worst = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double r = p.radius[i] * radius_scale_;
      worst = std::max({worst, std::sqrt(dot(p.force[i], p.force[i])),
                        std::sqrt(dot(p.torque[i], p.torque[i])) / r});
    }
    max_unbalanced_ = worst;
  }

  if (params_.global_damping > 0.0 && !damped)
    for (std::size_t i = 0; i < n; ++i)
      global_damping(params_.global_damping, p.force[i], p.torque[i], p.v[i], p.omega[i]);
}

double DemSolver::kinetic_energy(const Particles& p) const {
  std::vector<double> terms(p.n_owned);
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const double r = p.radius[i] * radius_scale_;
    terms[i] = 0.5 * p.mass[i] * dot(p.v[i], p.v[i]) +
               0.2 * p.mass[i] * r * r * dot(p.omega[i], p.omega[i]);
  }
  return parallel::reproducible_sum(decomp_.comm(), terms);
}

double DemSolver::unbalanced_force_ratio(const Particles& p) const {
  if (!track_unbalanced_ || max_unbalanced_ < 0.0)
    throw RunError("DEM: the unbalanced force was not tracked at the last force evaluation");
  const std::size_t n = p.n_owned;
  const double e_star = model_.pair_modulus;
  const bool listed = list_.n_owned() == n;
  std::vector<double> normal(n, 0.0);
  long long contacts = 0;
  for (std::size_t i = 0; listed && i < n; ++i)
    for_each_contact(
        p, i, [&](std::size_t, std::uint32_t, const Vec3&, double ri, double rj, double r2) {
          normal[i] +=
              hertz_normal(e_star, reduced_radius(ri, rj), (ri + rj) - std::sqrt(r2)).force;
          ++contacts;
        });
  double worst = 0.0;
  long long global_contacts = 0;
  MPI_Allreduce(&max_unbalanced_, &worst, 1, MPI_DOUBLE, MPI_MAX, decomp_.comm());
  MPI_Allreduce(&contacts, &global_contacts, 1, MPI_LONG_LONG, MPI_SUM, decomp_.comm());
  const double total = parallel::reproducible_sum(decomp_.comm(), normal);
  if (global_contacts == 0 || !(total > 0.0))
    return worst > 0.0 ? std::numeric_limits<double>::infinity() : 0.0;
  return worst / (total / static_cast<double>(global_contacts));
}

void DemSolver::remove_mean_velocity(Particles& p) const {
  const std::size_t n = p.n_owned;
  std::vector<double> terms(3 * n);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c)
      terms[3 * i + c] = p.mass[i] * p.v[i][c];
  const std::vector<double> momentum = parallel::reproducible_sums(decomp_.comm(), terms, 3);
  const Vec3 mean{momentum[0] / total_mass_, momentum[1] / total_mass_, momentum[2] / total_mass_};
  for (std::size_t i = 0; i < n; ++i)
    p.v[i] -= mean;
}

DemStats DemSolver::stats(const Particles& p) const {
  const std::size_t n = p.n_owned;
  std::vector<double> terms(2 * n);
  std::int64_t local_int[4] = {static_cast<std::int64_t>(n), 0, 0, 0}, global_int[4];
  const double e_star = model_.pair_modulus;
  const bool listed = list_.n_owned() == n;
  double max_overlap = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = p.radius[i] * radius_scale_;
    terms[2 * i] = 0.5 * p.mass[i] * dot(p.v[i], p.v[i]) +
                   0.2 * p.mass[i] * r * r * dot(p.omega[i], p.omega[i]);
    // Contacts at the positions of the last force evaluation, as in the force loop.
    double energy = 0.0;
    std::int64_t c = 0;
    if (listed)
      for_each_contact(
          p, i, [&](std::size_t, std::uint32_t, const Vec3&, double ri, double rj, double r2) {
            const double delta = (ri + rj) - std::sqrt(r2);
            energy += 0.5 * hertz_energy(e_star, reduced_radius(ri, rj), delta);
            max_overlap = std::max(max_overlap, delta);
            ++c;
          });
    terms[2 * i + 1] = energy;
    local_int[1] += c;
    if (c >= 4) {
      local_int[2] += c;
      local_int[3] += 1;
    }
  }
  MPI_Allreduce(local_int, global_int, 4, MPI_INT64_T, MPI_SUM, decomp_.comm());
  const std::vector<double> sums = parallel::reproducible_sums(decomp_.comm(), terms, 2);
  double ov = 0.0;
  MPI_Allreduce(&max_overlap, &ov, 1, MPI_DOUBLE, MPI_MAX, decomp_.comm());
  DemStats st;
  st.n_grains = global_int[0];
  st.n_contacts = global_int[1] / 2;
  st.kinetic_energy = sums[0];
  st.elastic_energy = sums[1];
  st.max_overlap = ov;
  st.coordination = st.n_grains > 0 ? static_cast<double>(global_int[1]) / st.n_grains : 0.0;
  st.coordination_no_rattlers =
      global_int[3] > 0 ? static_cast<double>(global_int[2]) / global_int[3] : 0.0;
  return st;
}

// Love–Weber sums, compression positive: −Σ_pairs F_ij ⊗ d_ij with F_ij the force on i from
// j and d_ij = x_j − x_i; every owned grain adds half of each of its pairs (the other half
// comes from j's side), so a pair counts once whatever the partition.
std::vector<double> DemSolver::pair_stress_terms(const Particles& p) const {
  const std::size_t n = p.n_owned;
  std::vector<double> terms(18 * n, 0.0);
  const double e_star = model_.pair_modulus;
  const double kappa = model_.params.kt_over_kn;
  const bool spring = model_.params.tangential == TangentialModel::spring;
  const bool listed = list_.n_owned() == n;
  auto add = [&](double* t, const Vec3& f, const Vec3& d) {
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        t[3 * a + b] -= 0.5 * f[a] * d[b];
  };
  for (std::size_t i = 0; listed && i < n; ++i) {
    double* t = &terms[18 * i];
    const Vec3 xi = p.x[i];
    for_each_contact(
        p, i, [&](std::size_t k, std::uint32_t, const Vec3& d, double ri, double rj, double r2) {
          const double dist = std::sqrt(r2);
          const Vec3 nrm = (1.0 / dist) * d;
          const HertzForce hz = hertz_normal(e_star, reduced_radius(ri, rj), (ri + rj) - dist);
          Vec3 f = -hz.force * nrm;
          if (spring && has_spring_.size() > k && has_spring_[k])
            f += -(kappa * hz.stiffness) * rotate_spring(spring_[k], nrm);
          add(t, f, d);
        });
    if (bond_law_ && bond_begin_.size() == n + 1)
      for (std::size_t b = bond_begin_[i]; b < bond_begin_[i + 1]; ++b) {
        const std::uint32_t j = bond_j_[b];
        if (j == i)
          continue;
        const Vec3 d = (p.x[j] + bond_image_[b]) - xi;
        const double dist = std::sqrt(dot(d, d));
        add(t + 9, (bond_force_[b] / dist) * d, d);
      }
  }
  return terms;
}

PairStressSums DemSolver::pair_stress_sums(const Particles& p) const {
  const std::vector<double> terms = pair_stress_terms(p);
  const std::vector<double> sums = parallel::reproducible_sums(decomp_.comm(), terms, 18);
  PairStressSums out;
  for (int c = 0; c < 9; ++c) {
    out.contact[c] = sums[c];
    out.bonds[c] = sums[9 + c];
  }
  return out;
}

} // namespace wetpack::dem
