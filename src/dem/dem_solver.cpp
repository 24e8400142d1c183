// Velocity-Verlet DEM with newton-off contact forces (see dem_solver.hpp).
#include "wetpack/dem/dem_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "wetpack/core/error.hpp"
#include "wetpack/parallel/reproducible_sum.hpp"

namespace wetpack::dem {

DemSolver::DemSolver(const geometry::Box& box, parallel::SlabDecomposition& decomp,
                     const DemParams& params)
    : box_(box), decomp_(decomp), params_(params), model_(make_contact_model(params.contact)),
      dt_(params.dt) {
  if (!(params.skin > 0.0)) throw InputError("DEM skin must be positive");
  if (!(params.dt >= 0.0)) throw InputError("DEM time step must be >= 0 (0 = automatic)");
  if (!(params.global_damping >= 0.0 && params.global_damping < 1.0))
    throw InputError("global damping must be in [0, 1)");
}

void DemSolver::setup(Particles& p) {
  double local[2] = {0.0, std::numeric_limits<double>::infinity()}, global[2];
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    local[0] = std::max(local[0], p.radius[i]);
    local[1] = std::min(local[1], critical_time_step(params_.contact, p.radius[i], p.mass[i],
                                                     params_.dt_safety));
  }
  MPI_Allreduce(&local[0], &global[0], 1, MPI_DOUBLE, MPI_MAX, decomp_.comm());
  MPI_Allreduce(&local[1], &global[1], 1, MPI_DOUBLE, MPI_MIN, decomp_.comm());
  r_max_ = global[0];
  if (params_.dt == 0.0 && dt_ == 0.0) dt_ = global[1];
  rebuild(p);
  compute_forces(p);
}

void DemSolver::rebuild(Particles& p) {
  decomp_.migrate(p);
  decomp_.build_ghosts(p, 2.0 * r_max_ * radius_scale_ + params_.skin);
  list_.build(p, box_, params_.skin, radius_scale_);
  ++n_rebuilds_;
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
  if (frozen_) return;
  kick(p);
  for (std::size_t i = 0; i < p.n_owned; ++i) p.x[i] += dt_ * p.v[i];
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
  ++n_steps_;
}

void DemSolver::run(Particles& p, std::int64_t n) {
  for (std::int64_t k = 0; k < n; ++k) step(p);
}

void DemSolver::compute_forces(Particles& p) {
  const std::size_t n = p.n_owned;
  const double s = radius_scale_, dt = dt_;
  const double e_star = model_.pair_modulus, alpha = model_.alpha;
  const double mu = model_.params.friction, kappa = model_.params.kt_over_kn;
  const bool damp = model_.params.damping == DampingModel::viscous && alpha > 0.0;
  const bool spring = model_.params.tangential == TangentialModel::spring;
  elastic_.assign(n, 0.0);
  contacts_.assign(n, 0);
  max_overlap_ = 0.0;

  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 xi = p.x[i], vi = p.v[i], wi = p.omega[i];
    const double ri = p.radius[i] * s, mi = p.mass[i];
    Vec3 f{}, t{};
    double energy = 0.0;
    int count = 0;
    const std::vector<ContactSpring>& old = p.springs[i];
    std::size_t k_old = 0;
    if (spring) spring_scratch_.clear();
    for (std::size_t k = list_.begin(i); k < list_.end(i); ++k) {
      const std::uint32_t j = list_.neighbor(k);
      const Vec3 d = (p.x[j] + list_.image(k)) - xi;
      const double rj = p.radius[j] * s, sum_r = ri + rj;
      const double r2 = dot(d, d);
      if (r2 >= sum_r * sum_r) continue;
      const double dist = std::sqrt(r2);
      const double delta = sum_r - dist;
      const Vec3 nrm = (1.0 / dist) * d;  // from i to j
      const double r_star = reduced_radius(ri, rj);
      const HertzForce hz = hertz_normal(e_star, r_star, delta);
      const Vec3 v_rel = (vi - p.v[j]) + cross(ri * wi + rj * p.omega[j], nrm);
      const double v_n = dot(v_rel, nrm);  // dδ/dt
      double f_n = hz.force;
      if (damp) f_n += tsuji_damping(alpha, reduced_mass(mi, p.mass[j]), hz.force, delta, v_n);
      f -= f_n * nrm;
      if (spring) {
        const std::int64_t jid = p.id[j];
        while (k_old < old.size() && old[k_old].other_id < jid) ++k_old;
        Vec3 xi_t{};
        if (k_old < old.size() && old[k_old].other_id == jid) xi_t = rotate_spring(old[k_old].spring, nrm);
        xi_t += dt * (v_rel - v_n * nrm);
        const Vec3 ft = tangential_spring(kappa * hz.stiffness, mu, hz.force, xi_t);
        f += ft;
        t += cross(ri * nrm, ft);
        spring_scratch_.push_back({jid, xi_t});
      }
      energy += 0.5 * hertz_energy(e_star, r_star, delta);
      max_overlap_ = std::max(max_overlap_, delta);
      ++count;
    }
    if (spring)
      p.springs[i].assign(spring_scratch_.begin(), spring_scratch_.end());
    else if (!p.springs[i].empty())
      p.springs[i].clear();
    p.force[i] = f + mi * params_.gravity;
    p.torque[i] = t;
    elastic_[i] = energy;
    contacts_[i] = static_cast<std::uint16_t>(count);
  }

  for (const ForceContribution& c : extra_forces) {
    force_add_.assign(n, Vec3{});
    c.add(p, force_add_);
    for (std::size_t i = 0; i < n; ++i) p.force[i] += force_add_[i];
  }

  if (params_.global_damping > 0.0) {
    const double g = params_.global_damping;
    auto damp_vec = [g](Vec3& f, const Vec3& v) {
      for (int c = 0; c < 3; ++c)
        if (v[c] != 0.0) f[c] -= g * std::abs(f[c]) * (v[c] > 0.0 ? 1.0 : -1.0);
    };
    for (std::size_t i = 0; i < n; ++i) {
      damp_vec(p.force[i], p.v[i]);
      damp_vec(p.torque[i], p.omega[i]);
    }
  }
}

DemStats DemSolver::stats(const Particles& p) const {
  const std::size_t n = p.n_owned;
  std::vector<double> terms(2 * n);
  std::int64_t local_int[4] = {static_cast<std::int64_t>(n), 0, 0, 0}, global_int[4];
  for (std::size_t i = 0; i < n; ++i) {
    const double r = p.radius[i] * radius_scale_;
    terms[2 * i] = 0.5 * p.mass[i] * dot(p.v[i], p.v[i]) +
                   0.2 * p.mass[i] * r * r * dot(p.omega[i], p.omega[i]);
    terms[2 * i + 1] = i < elastic_.size() ? elastic_[i] : 0.0;
    const std::int64_t c = i < contacts_.size() ? contacts_[i] : 0;
    local_int[1] += c;
    if (c >= 4) { local_int[2] += c; local_int[3] += 1; }
  }
  MPI_Allreduce(local_int, global_int, 4, MPI_INT64_T, MPI_SUM, decomp_.comm());
  const std::vector<double> sums = parallel::reproducible_sums(decomp_.comm(), terms, 2);
  double ov = 0.0;
  MPI_Allreduce(&max_overlap_, &ov, 1, MPI_DOUBLE, MPI_MAX, decomp_.comm());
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

}  // namespace wetpack::dem
