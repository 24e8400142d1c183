// Velocity-Verlet DEM with newton-off contact forces (see dem_solver.hpp).
#include "wetpack/dem/dem_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "wetpack/core/error.hpp"
#include "wetpack/parallel/reproducible_sum.hpp"

namespace wetpack::dem {
namespace {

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
      dt_(params.dt) {
  if (!(params.skin > 0.0))
    throw InputError("DEM skin must be positive");
  if (!(params.dt >= 0.0))
    throw InputError("DEM time step must be >= 0 (0 = automatic)");
  if (!(params.global_damping >= 0.0 && params.global_damping < 1.0))
    throw InputError("global damping must be in [0, 1)");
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
  if (evaluate)
    compute_forces(p);
  else if (bond_law_)
    bond_forces_into(p);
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
        F = bond_law_.force(bond_coef_[b], dist - ri - rj);
        sum += (F / dist) * d; // attraction: towards j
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

void DemSolver::kick(Particles& p) const {
  const double h = 0.5 * dt_;
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const double r = p.radius[i] * radius_scale_;
    p.v[i] += (h / p.mass[i]) * p.force[i];
    p.omega[i] += (h / (0.4 * p.mass[i] * r * r)) * p.torque[i];
  }
}

void DemSolver::step(Particles& p) {
  if (frozen_)
    return;
  kick(p);
  for (std::size_t i = 0; i < p.n_owned; ++i)
    p.x[i] += dt_ * p.v[i];
  // Exact reduction (max): the rebuild decision is the same on any number of ranks.
  double local = list_.max_displacement(p), global = 0.0;
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MAX, decomp_.comm());
  const double growth = 2.0 * r_max_ * std::max(0.0, radius_scale_ - list_.radius_scale());
  if (2.0 * global + growth > params_.skin || radius_scale_ < list_.radius_scale())
    rebuild(p);
  else
    decomp_.refresh_ghosts(p);
  compute_forces(p);
  kick(p);
  if (zero_momentum_)
    remove_mean_velocity(p);
  ++n_steps_;
}

void DemSolver::run(Particles& p, std::int64_t n) {
  for (std::int64_t k = 0; k < n; ++k)
    step(p);
  store_springs(p);
}

// The force loop. Per owned grain i, its list entries in list (neighbour-id) order; the
// expressions are those of contact_law.hpp, evaluated in the same order as ever, so the sums
// are bit-identical to the plain loop. What makes it fast: no per-step allocation or merge
// (springs per list entry), reduced masses and radii computed once per build, and the
// diagnostics (energies, overlaps, contact counts) left to stats().
void DemSolver::compute_forces(Particles& p) {
  const std::size_t n = p.n_owned;
  const double s = radius_scale_, dt = dt_;
  const double e_star = model_.pair_modulus, alpha = model_.alpha;
  const double mu = model_.params.friction, kappa = model_.params.kt_over_kn;
  const bool damp = model_.params.damping == DampingModel::viscous && alpha > 0.0;
  const bool spring = model_.params.tangential == TangentialModel::spring;
  const bool cached_r_star = r_star_scale_ == s;
  const Vec3 gravity = params_.gravity;
  const Vec3* __restrict X = p.x.data();
  const Vec3* __restrict V = p.v.data();
  const Vec3* __restrict W = p.omega.data();
  const double* __restrict R = p.radius.data();
  const double* __restrict M = p.mass.data();
  const std::size_t* __restrict off = list_.offsets();
  const std::uint32_t* __restrict nb = list_.neighbors();
  const Vec3* __restrict img = list_.images();
  const double* __restrict m_star = m_star_.data();
  const double* __restrict r_star_k = r_star_.data();
  Vec3* __restrict hist = spring_.data();
  std::uint8_t* __restrict has = has_spring_.data();
  if (!spring)
    std::fill(has_spring_.begin(), has_spring_.end(), std::uint8_t{0});
  const bool bonded = static_cast<bool>(bond_law_);
  if (bonded)
    bond_forces_into(p);
  // Capillary-raised Coulomb limit μ (F_n + F_b): the bond force of each list entry.
  const double* __restrict cap = bond_friction_ ? entry_bond_force_.data() : nullptr;
  const bool moments = size_moment_history();

  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 xi = X[i], vi = V[i], wi = W[i];
    const double ri = R[i] * s, mi = M[i];
    // Pass 1 (branch-free): which entries touch. An entry out of contact loses its spring.
    const std::size_t k_begin = off[i], k_end = off[i + 1];
    if (touching_.size() < k_end - k_begin)
      touching_.resize(2 * (k_end - k_begin));
    std::uint32_t* __restrict touch = touching_.data();
    std::size_t n_touch = 0;
    for (std::size_t k = k_begin; k < k_end; ++k) {
      const std::uint32_t j = nb[k];
      const Vec3 d = (X[j] + img[k]) - xi;
      const double sum_r = ri + R[j] * s;
      const bool inside = dot(d, d) < sum_r * sum_r;
      touch[n_touch] = static_cast<std::uint32_t>(k - k_begin);
      n_touch += inside;
      has[k] &= static_cast<std::uint8_t>(inside);
    }
    // Pass 2: the contacts, two at a time so that their independent sqrt/div chains overlap;
    // each contact's force and torque are summed in list order as ever.
    auto contact = [&](std::size_t k, Vec3 & fc, Vec3 & tc) __attribute__((always_inline)) {
      const std::uint32_t j = nb[k];
      const Vec3 d = (X[j] + img[k]) - xi;
      const double rj = R[j] * s, sum_r = ri + rj;
      const double r2 = dot(d, d);
      const double dist = std::sqrt(r2);
      const double delta = sum_r - dist;
      const Vec3 nrm = (1.0 / dist) * d; // from i to j
      const double r_star = cached_r_star ? r_star_k[k] : reduced_radius(ri, rj);
      const HertzForce hz = hertz_normal(e_star, r_star, delta);
      const Vec3 v_rel = (vi - V[j]) + cross(ri * wi + rj * W[j], nrm);
      const double v_n = dot(v_rel, nrm); // dδ/dt
      double f_n = hz.force;
      if (damp)
        f_n += tsuji_damping(alpha, m_star[k], hz.force, delta, v_n);
      fc = f_n * nrm; // subtracted
      if (spring) {
        Vec3 xi_t{};
        if (has[k])
          xi_t = rotate_spring(hist[k], nrm);
        xi_t += dt * (v_rel - v_n * nrm);
        const Vec3 ft =
            tangential_spring(kappa * hz.stiffness, mu, cap ? hz.force + cap[k] : hz.force, xi_t);
        tc = ft;
        hist[k] = xi_t;
        has[k] = 1;
        return cross(ri * nrm, ft);
      }
      return Vec3{};
    };
    Vec3 f{}, t{};
    std::size_t c = 0;
    for (; c + 1 < n_touch; c += 2) {
      Vec3 fa, ta, fb, tb;
      const Vec3 qa = contact(k_begin + touch[c], fa, ta);
      const Vec3 qb = contact(k_begin + touch[c + 1], fb, tb);
      f -= fa;
      if (spring) {
        f += ta;
        t += qa;
      }
      f -= fb;
      if (spring) {
        f += tb;
        t += qb;
      }
    }
    if (c < n_touch) {
      Vec3 fa, ta;
      const Vec3 qa = contact(k_begin + touch[c], fa, ta);
      f -= fa;
      if (spring) {
        f += ta;
        t += qa;
      }
    }
    if (moments) // pass 3: rolling and twisting springs over pass 1's touching entries
      t += moment_pass(p, i, touch, n_touch);
    p.force[i] = f + mi * gravity;
    if (bonded)
      p.force[i] += bond_sum_[i];
    p.torque[i] = t;
  }
  springs_in_list_ = true;
  add_extra_forces_and_damping(p);
}

// Rolling and twisting history per list entry exists only while one resistance is on
// (switched on: fresh springs). Returns whether either is on.
bool DemSolver::size_moment_history() {
  const bool moments = model_.params.rolling == RollingModel::spring ||
                       model_.params.twisting == TwistingModel::marshall;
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

// Pass 3 of the force loop for owned grain i: the rolling and twisting springs over pass 1's
// touching entries (`touch`, offsets from the grain's first entry), in list order; an entry
// out of contact loses its history. Returns the moment on grain i.
Vec3 DemSolver::moment_pass(const Particles& p, std::size_t i, const std::uint32_t* touch,
                            std::size_t n_touch) {
  const bool rolling = model_.params.rolling == RollingModel::spring;
  const bool twisting = model_.params.twisting == TwistingModel::marshall;
  const double mu_r = model_.params.rolling_friction, beta_r = model_.params.kr_over_kt;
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
    if (rolling) {
      Vec3 th{};
      if (has_r[k])
        th = rotate_spring(theta[k], nrm);
      th += dt * rolling_spin(w_rel, nrm);
      const double k_r = beta_r * kappa * hz.stiffness * r_star * r_star;
      m += rolling_spring(k_r, mu_r * r_star * hz.force, th);
      theta[k] = th;
    }
    if (twisting) {
      // Contact radius a² = R* δ: k_tw = ½ κ (dF_n/dδ) a², limit ⅔ μ a F_n.
      const double a2 = r_star * (sum_r - dist);
      double ps = has_r[k] ? psi[k] : 0.0;
      ps += dt * dot(w_rel, nrm);
      const double k_tw = 0.5 * kappa * hz.stiffness * a2;
      m += twisting_spring(k_tw, (2.0 / 3.0) * mu * std::sqrt(a2) * hz.force, ps) * nrm;
      psi[k] = ps;
    }
    has_r[k] = 1;
  }
  for (; k_next < k_end; ++k_next)
    has_r[k_next] = 0;
  return m;
}

// After the pair loop: the extra force contributions, then Cundall's global damping.
void DemSolver::add_extra_forces_and_damping(Particles& p) {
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

  if (params_.global_damping > 0.0) {
    const double g = params_.global_damping;
    auto damp_vec = [g](Vec3& f, const Vec3& v) {
      for (int c = 0; c < 3; ++c)
        if (v[c] != 0.0)
          f[c] -= g * std::abs(f[c]) * (v[c] > 0.0 ? 1.0 : -1.0);
    };
    for (std::size_t i = 0; i < n; ++i) {
      damp_vec(p.force[i], p.v[i]);
      damp_vec(p.torque[i], p.omega[i]);
    }
  }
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
