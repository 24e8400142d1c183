// Capillary bonds and the quasistatic relaxation (coupling.hpp).
#include "wetpack/mech/coupling.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <tuple>
#include <vector>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/water/bridge_rules.hpp"
#include "wetpack/water/capillary_force.hpp"
#include "wetpack/water/entrapped_air.hpp"
#include "wetpack/water/exact_bridge.hpp"

namespace wetpack::mech {

// Coefficients: c[0] the rupture gap, c[1] 1 when the rupture test is δ ≥ D (authors) and 0
// for δ > D; Soulié: c[2] π γ √(R_i R_j), c[3] a, c[4] R2, c[5] b, c[6] c, so that the force
// at gap δ is c[2] (c[6] + exp(c[3] max(δ, 0) / c[4] + c[5])), the expression and order of
// water::soulie_force (the same bits); exact law: c[2] V_br, c[3] θ, c[4] R_i, c[5] R_j.
dem::BondLaw bridge_bond_law(const water::WaterParams& wp) {
  dem::BondLaw law;
  law.prepare = [wp](const dem::GrainBond& b, double ri, double rj) {
    dem::BondCoefficients k;
    const double V = b.a, theta = b.b;
    k.c[0] = bridge_reach(wp, V, theta, ri, rj);
    k.c[1] = wp.rupture == water::RuptureRule::Authors ? 1.0 : 0.0;
    if (wp.law == water::BridgeLaw::Exact) {
      k.c[2] = V;
      k.c[3] = theta;
      k.c[4] = ri;
      k.c[5] = rj;
      return k;
    }
    const double R2 = std::max(ri, rj);
    const double v_raw = V / (R2 * R2 * R2);
    const double v = v_raw > water::kMinReducedVolume ? v_raw : water::kMinReducedVolume;
    const double ln_v = std::log(v);
    k.c[2] = std::numbers::pi * wp.gamma * std::sqrt(ri * rj);
    k.c[3] = -1.1 * std::pow(v, -0.53);
    k.c[4] = R2;
    k.c[5] = (-0.148 * ln_v - 0.96) * theta * theta - 0.0082 * ln_v + 0.48;
    k.c[6] = 0.0018 * ln_v + 0.078;
    if (wp.force_at_contact)
      k.c[3] = 0.0; // -bridge_force_gap contact: the force at D = 0 at every gap (same bits)
    return k;
  };
  const bool exact = wp.law == water::BridgeLaw::Exact;
  const double gamma = wp.gamma;
  law.force = [exact, gamma](const dem::BondCoefficients& k, double gap) {
    if (k.c[1] != 0.0 ? gap >= k.c[0] : gap > k.c[0])
      return 0.0;
    if (exact)
      return water::bridge_force(water::BridgeLaw::Exact, k.c[4], k.c[5], gap, k.c[2], gamma,
                                 k.c[3])
          .F;
    const double D = std::max(gap, 0.0);
    return k.c[2] * (k.c[6] + std::exp(k.c[3] * D / k.c[4] + k.c[5]));
  };
  return law;
}

double bridge_reach(const water::WaterParams& wp, double V, double theta, double ri, double rj) {
  if (wp.rupture == water::RuptureRule::Exact)
    return water::exact_rupture_gap(ri, rj, V, theta);
  return water::rupture_distance(wp.rupture, V, theta);
}

double bonds_from_bridges(transport::FlowProblem& flow, dem::Particles& p,
                          const water::WaterParams& wp) {
  const geometry::CellGraph& g = flow.graph();
  bool same = p.n_owned == g.n_owned;
  for (std::size_t i = 0; same && i < g.n_owned; ++i)
    same = p.id[i] == g.gid[i];
  if (!same)
    throw RunError("coupled mechanics: the DEM's owned grains are not the owned cells of the "
                   "tessellation (a grain changed rank without a re-tessellation)");
  const transport::BridgeEval& eval = flow.committed_bridges();
  const transport::BridgeNetwork& net = flow.bridges();
  double reach = 0.0;
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    std::vector<dem::GrainBond>& bonds = p.bonds[i];
    bonds.clear();
    for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f) {
      if (!net.active(static_cast<std::size_t>(f)))
        continue;
      const int j = g.face_cell[f];
      const double V = eval.V[f], theta = net.committed_theta(static_cast<std::size_t>(f));
      bonds.push_back({g.gid[j], V, theta});
      reach = std::max(reach, bridge_reach(wp, V, theta, g.radius[i], g.radius[j]));
    }
    std::sort(bonds.begin(), bonds.end(), [](const dem::GrainBond& a, const dem::GrainBond& b) {
      return a.other_id < b.other_id;
    });
  }
  return reach;
}

std::vector<Vec3> face_air_forces(transport::FlowProblem& flow) {
  const geometry::CellGraph& g = flow.graph();
  // Δu of every local cell (owned and ghost): the committed evaluation's (what the suction
  // read: eq. (4) at S_i, clamped at the fill end under -transport_limit_literal), the ghosts'
  // by one exchange. (Before 25 Dec it was recomputed here from the ghosted water, reading a
  // ghost's void volume past the owned cells' array on more than one rank, and unclamped: a
  // cell overfilled under -mech_overfill keep gave an infinite force.)
  std::vector<double> S, psi, du_owned;
  flow.cell_fields(S, psi, du_owned);
  const VecHandle exchange = duplicate(flow.water());
  {
    PetscScalar* a = nullptr;
    WP_PETSC(VecGetArray(exchange, &a));
    std::copy(du_owned.begin(), du_owned.end(), a);
    WP_PETSC(VecRestoreArray(exchange, &a));
  }
  transport::ghost_update(exchange);
  std::vector<double> du;
  transport::local_values(exchange, g.n_local(), du);
  std::vector<Vec3> out(g.n_owned);
  std::vector<int> faces;
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    faces.clear();
    for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f)
      faces.push_back(f);
    // The neighbours' id order (a periodic image pair: then its normal) makes the sum the
    // same on any rank grid.
    std::sort(faces.begin(), faces.end(), [&](int a, int b) {
      const std::int64_t ga = g.gid[static_cast<std::size_t>(g.face_cell[a])];
      const std::int64_t gb = g.gid[static_cast<std::size_t>(g.face_cell[b])];
      if (ga != gb)
        return ga < gb;
      const Vec3 &na = g.face_normal[a], &nb = g.face_normal[b];
      return std::tie(na.x, na.y, na.z) < std::tie(nb.x, nb.y, nb.z);
    });
    Vec3 F{};
    for (const int f : faces) {
      const auto fu = static_cast<std::size_t>(f);
      const double p = 0.5 * (du[i] + du[static_cast<std::size_t>(g.face_cell[fu])]);
      if (p != 0.0)
        F -= (p * g.face_area[fu]) * g.face_normal[fu];
    }
    out[i] = F;
  }
  return out;
}

std::array<double, 2> mean_and_deviator(const std::array<double, 9>& sum, double volume) {
  double s[9];
  for (int c = 0; c < 9; ++c)
    s[c] = sum[c] / volume;
  const double p = (s[0] + s[4] + s[8]) / 3.0;
  double ss = 0.0;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      const double sym = 0.5 * (s[3 * a + b] + s[3 * b + a]) - (a == b ? p : 0.0);
      ss += sym * sym;
    }
  return {p, std::sqrt(1.5 * ss)};
}

MechCoupling::MechCoupling(dem::Particles& grains, parallel::Decomposition& decomp,
                           const geometry::Box& box, const dem::DemParams& dem,
                           const MechParams& mech, const water::WaterParams& water)
    : grains_(grains), decomp_(decomp), mech_(mech), water_(water), solver_(box, decomp, dem),
      law_(bridge_bond_law(water)), box_(box) {
  const bool quasistatic = mech.mode == MechMode::Quasistatic;
  solver_.set_global_damping(quasistatic ? mech.global_damping : dem.global_damping);
  // The force balance of every evaluation is recorded for the rest test of relax().
  solver_.set_track_unbalanced(true);
  // The flow's cells are the owned grains until the next tessellation: no grain changes rank
  // in between, so when the sample is re-tessellated does not depend on the rank grid.
  solver_.set_keep_owners(true);
}

void MechCoupling::start() {
  if (mech_.mode == MechMode::Quasistatic)
    at_rest();
  solver_.setup(grains_);
  // The setup's force evaluation advanced the contact histories; the grains hold them now, as
  // the next neighbour-list build would store them, so a snapshot written before that build
  // holds what the run goes on from (a continuation from it was off in the last bits).
  solver_.store_springs(grains_);
  long long n = static_cast<long long>(grains_.n_owned);
  MPI_Allreduce(MPI_IN_PLACE, &n, 1, MPI_LONG_LONG, MPI_SUM, decomp_.comm());
  n_global_ = n;
  x_start_.clear();
  for (std::size_t i = 0; i < grains_.n_owned; ++i)
    x_start_[grains_.id[i]] = grains_.x[i];
  tess_box_ = box_;
  started_ = true;
}

RelaxResult MechCoupling::relax(transport::FlowProblem& flow) {
  RelaxResult r;
  const std::vector<std::int64_t> owners_before = owned_ids();
  at_rest(); // a sequence of equilibria: no velocity is carried from one to the next
  // No rigid drift of the periodic sample while it relaxes (Cundall's damping does not conserve
  // momentum); a dynamic run's own steps (advance) keep their momentum as it is.
  solver_.set_zero_momentum(true);
  set_bridge_bonds(flow);
  const bool servoed = mech_.box == BoxControl::Stress;
  const double p_air = servoed ? held_air_pressure(flow) : 0.0;
  const geometry::Box box_before = box_;
  for (;;) {
    const std::int64_t n = std::min(mech_.check_every, mech_.max_substeps - r.substeps);
    for (std::int64_t k = 0; k < n; ++k)
      solver_.step(grains_);
    r.substeps += n;
    r.kinetic_energy_per_grain = solver_.kinetic_energy(grains_) / static_cast<double>(n_global_);
    if (servoed)
      r.stress_error = servo(p_air);
    // At rest: slow, in force balance (checked only once slow: the ratio costs a contact
    // loop) and, with a servo, at the target stress.
    bool rest = r.kinetic_energy_per_grain < mech_.ke_threshold &&
                !(std::abs(r.stress_error) > mech_.stress_tolerance);
    if (rest) {
      r.unbalanced = solver_.unbalanced_force_ratio(grains_);
      rest = r.unbalanced <= mech_.force_tolerance;
    }
    if (rest) {
      r.at_rest = true;
      break;
    }
    if (r.substeps >= mech_.max_substeps)
      break;
  }
  solver_.set_zero_momentum(false);
  solver_.store_springs(grains_);
  r.owners_changed = owners_changed(owners_before);
  r.box_changed = box_.length.x != box_before.length.x || box_.length.y != box_before.length.y ||
                  box_.length.z != box_before.length.z;
  total_substeps_ += r.substeps;
  ++relaxations_;
  not_at_rest_ += r.at_rest ? 0 : 1;
  return r;
}

void MechCoupling::resume(transport::FlowProblem& flow,
                          const std::unordered_map<std::int64_t, Vec3>& reference, double clock_lag,
                          std::int64_t relaxations, std::int64_t substeps, std::int64_t not_at_rest,
                          std::int64_t servo_phase) {
  solver_.setup(grains_, false); // the histories as stored, not advanced once more
  set_bridge_bonds(flow, false);
  long long n = static_cast<long long>(grains_.n_owned);
  MPI_Allreduce(MPI_IN_PLACE, &n, 1, MPI_LONG_LONG, MPI_SUM, decomp_.comm());
  n_global_ = n;
  x_start_ = reference;
  clock_lag_ = clock_lag;
  relaxations_ = relaxations;
  total_substeps_ = substeps;
  not_at_rest_ = not_at_rest;
  servo_phase_ = servo_phase;
  started_ = true;
}

void MechCoupling::set_bridge_bonds(transport::FlowProblem& flow, bool evaluate) {
  grains_.clear_ghosts();
  double reach = bonds_from_bridges(flow, grains_, water_);
  MPI_Allreduce(MPI_IN_PLACE, &reach, 1, MPI_DOUBLE, MPI_MAX, decomp_.comm());
  solver_.extra_forces.clear();
  if (mech_.air_force) {
    // Held with the water until the next call; the owned grains are the graph's owned cells
    // in order (bonds_from_bridges checked it) and stay so until the next re-tessellation.
    auto air = std::make_shared<const std::vector<Vec3>>(face_air_forces(flow));
    solver_.extra_forces.push_back(
        {"face-based air force", [air](const dem::Particles& p, std::vector<Vec3>& add) {
           const std::size_t n = std::min(p.n_owned, air->size());
           for (std::size_t i = 0; i < n; ++i)
             add[i] += (*air)[i];
         }});
  }
  solver_.set_bonds(grains_, law_, reach, mech_.friction_capillary, evaluate);
}

RelaxResult MechCoupling::advance(transport::FlowProblem& flow, double duration) {
  RelaxResult r;
  clock_lag_ += duration;
  const double dt = solver_.dt();
  const auto n = static_cast<std::int64_t>(std::floor(clock_lag_ / dt));
  if (n == 0) {
    // A hydraulic step shorter than what is left of the DEM step (explicit transport): no DEM
    // step is due, so nothing moves; the bonds are set from the water of the step that takes
    // the next DEM step (setting them now would only rebuild the list and re-evaluate).
    r.kinetic_energy_per_grain = solver_.kinetic_energy(grains_) / static_cast<double>(n_global_);
    ++relaxations_;
    return r;
  }
  const std::vector<std::int64_t> owners_before = owned_ids();
  set_bridge_bonds(flow);
  // A stress-controlled box: the servo acts every check_every DEM steps of the DEM clock (the
  // count carries over from one hydraulic step to the next), on the held water's air pressure.
  const bool servoed = mech_.box == BoxControl::Stress;
  const double p_air = servoed ? held_air_pressure(flow) : 0.0;
  const geometry::Box box_before = box_;
  for (std::int64_t k = 0; k < n; ++k) {
    solver_.step(grains_);
    if (servoed && ++servo_phase_ >= mech_.check_every) {
      servo_phase_ = 0;
      r.stress_error = servo(p_air);
    }
  }
  clock_lag_ -= static_cast<double>(n) * dt;
  solver_.store_springs(grains_);
  r.substeps = n;
  r.kinetic_energy_per_grain = solver_.kinetic_energy(grains_) / static_cast<double>(n_global_);
  r.owners_changed = owners_changed(owners_before);
  r.box_changed = box_.length.x != box_before.length.x || box_.length.y != box_before.length.y ||
                  box_.length.z != box_before.length.z;
  total_substeps_ += n;
  ++relaxations_;
  return r;
}

double MechCoupling::held_air_pressure(transport::FlowProblem& flow) const {
  const transport::SampleState s = flow.sample_state();
  return s.sum_du_V != 0.0 ? -s.sum_du_V / s.cell_volume : 0.0;
}

double MechCoupling::max_displacement() const {
  double local = 0.0;
  for (std::size_t i = 0; i < grains_.n_owned; ++i) {
    const auto it = x_start_.find(grains_.id[i]);
    if (it == x_start_.end()) {
      local = std::numeric_limits<double>::infinity(); // came from another rank
      continue;
    }
    const Vec3 d = box_.minimum_image(grains_.x[i] - it->second);
    local = std::max(local, std::sqrt(dot(d, d)));
  }
  double global = 0.0;
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MAX, decomp_.comm());
  return global;
}

std::vector<std::int64_t> MechCoupling::grains_with_contacts(int min_contacts) const {
  std::vector<std::int64_t> out;
  for (std::size_t i = 0; i < grains_.n_owned && i < solver_.neighbor_list().n_owned(); ++i) {
    int c = 0;
    solver_.for_each_contact(grains_, i, [&](auto&&...) { ++c; });
    if (c >= min_contacts)
      out.push_back(grains_.id[i]);
  }
  return out;
}

// The servo of a stress-controlled box: the net stress of the grains (Love–Weber sums of the
// contacts and bonds over the box, compression positive, minus the held air pressure) against
// the target; the box lengths, and with them every grain position (affinely), change by the
// strain ε = clamp(gain (σ − σ_target) Δt, ±max_rate Δt) over the Δt of one check interval:
// too much stress expands the box. Isotropic: every length on the mean stress; oedometric:
// Lz on σ_zz, Lx and Ly fixed. The DEM list is rebuilt for the new box.
double MechCoupling::servo(double p_air) {
  const dem::PairStressSums sums = solver_.pair_stress_sums(grains_);
  const double V = box_.volume();
  const bool oedometric = mech_.path == StressPath::Oedometric;
  double sigma = 0.0;
  if (oedometric)
    sigma = (sums.contact[8] + sums.bonds[8]) / V - p_air;
  else
    sigma = (sums.contact[0] + sums.contact[4] + sums.contact[8] + sums.bonds[0] + sums.bonds[4] +
             sums.bonds[8]) /
                (3.0 * V) -
            p_air;
  const double error = sigma - mech_.stress_target;
  if (std::abs(error) <= mech_.stress_tolerance)
    return error;
  const double dt = solver_.dt() * static_cast<double>(mech_.check_every);
  const double cap = mech_.max_strain_rate * dt;
  const double eps = std::clamp(mech_.servo_gain * error * dt, -cap, cap);
  geometry::Box box = box_;
  for (int c = oedometric ? 2 : 0; c < 3; ++c)
    box.length[c] *= 1.0 + eps;
  grains_.clear_ghosts();
  for (std::size_t i = 0; i < grains_.n_owned; ++i)
    for (int c = oedometric ? 2 : 0; c < 3; ++c)
      grains_.x[i][c] *= 1.0 + eps;
  box_ = box;
  solver_.set_box(grains_, box);
  return error;
}

std::vector<std::int64_t> MechCoupling::owned_ids() const {
  return {grains_.id.begin(), grains_.id.begin() + static_cast<long>(grains_.n_owned)};
}

bool MechCoupling::owners_changed(const std::vector<std::int64_t>& before) const {
  int changed = owned_ids() != before;
  MPI_Allreduce(MPI_IN_PLACE, &changed, 1, MPI_INT, MPI_MAX, decomp_.comm());
  return changed != 0;
}

void MechCoupling::at_rest() {
  for (std::size_t i = 0; i < grains_.n_owned; ++i) {
    grains_.v[i] = Vec3{};
    grains_.omega[i] = Vec3{};
  }
}

void MechCoupling::drop_ghosts() {
  grains_.clear_ghosts();
}

} // namespace wetpack::mech
