// The coupled mechanics of one run (mechanics_run.hpp).
#include "wetpack/scene/mechanics_run.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/mech/overfill.hpp"

namespace wetpack::scene {

MechanicsRun::MechanicsRun(MPI_Comm comm, Sample& sample, const mech::MechParams& mech,
                           const water::WaterParams& water)
    : comm_(comm), sample_(sample), mech_(mech) {
  dem::Particles& p = sample.grains_for_motion();
  coupling_ = std::make_unique<mech::MechCoupling>(p, sample.decomposition(), sample.box(),
                                                   sample.options().dem, mech, water);
  {
    StageGuard stage(log_stage("DEM"));
    coupling_->start();
    sums_ = coupling_->stress_sums();
    keep_cell_terms();
  }
  if (mech.mode == mech::MechMode::Frozen)
    coupling_->drop_ghosts(); // the sample's grains as they were; nothing more is computed
  double solid = 0.0;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    solid += 4.0 / 3.0 * std::numbers::pi * p.radius[i] * p.radius[i] * p.radius[i];
  MPI_Allreduce(&solid, &solid_volume_, 1, MPI_DOUBLE, MPI_SUM, comm);
  mark_start();
}

void MechanicsRun::mark_start() {
  const dem::Particles& p = sample_.grains();
  box_start_ = coupling_->box();
  x_run_start_.clear();
  skeleton_.clear();
  for (std::size_t i = 0; i < p.n_owned; ++i)
    x_run_start_[p.id[i]] = p.x[i];
  for (const std::int64_t id : coupling_->grains_with_contacts(4))
    skeleton_[id] = 1;
  max_displacement_ = max_displacement_skeleton_ = 0.0;
}

void MechanicsRun::settle(transport::FlowProblem& flow) {
  if (mech_.mode == mech::MechMode::Frozen)
    return; // dynamic runs start from the same settled state as quasistatic ones
  // Up to ten relaxations: the packing's own residual motion and the pull of the first bridges.
  for (int k = 0; k < 10; ++k) {
    const mech::RelaxResult r = relax_and_retessellate(flow);
    settle_substeps_ += r.substeps;
    if (r.at_rest)
      break;
  }
  last_substeps_ = 0;
  settle_displacement_ = max_displacement_;
  mark_start();
}

void MechanicsRun::after_accept(transport::FlowProblem& flow, double dt) {
  if (mech_.mode == mech::MechMode::Frozen)
    return;
  last_substeps_ =
      relax_and_retessellate(flow, mech_.mode == mech::MechMode::Dynamic ? dt : -1.0).substeps;
}

mech::RelaxResult MechanicsRun::relax_and_retessellate(transport::FlowProblem& flow, double dt) {
  mech::RelaxResult r;
  {
    StageGuard stage(log_stage("DEM"));
    r = dt < 0.0 ? coupling_->relax(flow) : coupling_->advance(flow, dt);
    sums_ = coupling_->stress_sums();
    keep_cell_terms();
  }
  if (r.box_changed)
    sample_.set_box(coupling_->box()); // the decomposition changed with the DEM's box
  const double mean_radius = 0.5 * sample_.summary().mean_diameter;
  if (r.owners_changed || coupling_->max_displacement() > mech_.retess_fraction * mean_radius) {
    coupling_->drop_ghosts();
    sample_.tessellate(); // its own log stage
    flow.rebind(sample_.graph_ptr());
    coupling_->start();
    ++retessellations_;
    redistribute_overfill(flow);
  }
  // Largest displacement since the run began (the grains' wrapped positions, minimum image),
  // of all grains and of the load-bearing ones (the rattlers are free to be pulled far).
  const dem::Particles& p = sample_.grains();
  double local[2] = {0.0, 0.0}, global[2];
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const auto it = x_run_start_.find(p.id[i]);
    if (it == x_run_start_.end())
      continue; // owned elsewhere at the start: its first owner measured it until it left
    const Vec3 d = sample_.box().minimum_image(p.x[i] - it->second);
    const double len = std::sqrt(dot(d, d));
    local[0] = std::max(local[0], len);
    if (skeleton_.count(p.id[i]))
      local[1] = std::max(local[1], len);
  }
  MPI_Allreduce(local, global, 2, MPI_DOUBLE, MPI_MAX, comm_);
  max_displacement_ = std::max(max_displacement_, global[0]);
  max_displacement_skeleton_ = std::max(max_displacement_skeleton_, global[1]);
  return r;
}

void MechanicsRun::redistribute_overfill(transport::FlowProblem& flow) {
  transport::TransportState s = flow.state();
  const geometry::CellGraph& g = flow.graph();
  const mech::OverfillResult r = mech::redistribute_overfill(
      g.face_begin, g.face_cell, s.water, std::span<const double>(g.void_volume.data(), g.n_owned),
      mech_.fill_margin);
  long long cells = r.cells;
  double amounts[2] = {r.moved, r.left};
  MPI_Allreduce(MPI_IN_PLACE, &cells, 1, MPI_LONG_LONG, MPI_SUM, comm_);
  MPI_Allreduce(MPI_IN_PLACE, amounts, 2, MPI_DOUBLE, MPI_SUM, comm_);
  if (cells == 0)
    return;
  if (amounts[1] > 0.0)
    throw RunError("coupled mechanics: after a re-tessellation " + std::to_string(cells) +
                   " cells hold more water than their void allows (-mech_fill_margin) and " +
                   std::to_string(amounts[1]) +
                   " of it has no room in their neighbours on the same rank");
  flow.restore_state(s); // bridges and angles kept, V_br^n rebuilt with the moved water
  overfilled_cells_ += cells;
  overfill_moved_ += amounts[0];
}

void MechanicsRun::keep_cell_terms() {
  const std::vector<double> t = coupling_->solver().pair_stress_terms(sample_.grains());
  const std::size_t n = t.size() / 18;
  cell_terms_.resize(9 * n);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 9; ++c)
      cell_terms_[9 * i + c] = t[18 * i + c];
}

void MechanicsRun::write_cell_stress(io::H5File& f) {
  const geometry::CellGraph& g = sample_.graph();
  const std::size_t n = g.n_owned;
  if (cell_terms_.size() != 9 * n)
    throw RunError("coupled mechanics: the cell stresses do not match the cells (" +
                   std::to_string(cell_terms_.size() / 9) + " grains, " + std::to_string(n) +
                   " cells)");
  std::vector<double> sigma(9 * n), mean(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 9; ++c)
      sigma[9 * i + c] = cell_terms_[9 * i + c] / g.volume[i];
    mean[i] = (sigma[9 * i] + sigma[9 * i + 4] + sigma[9 * i + 8]) / 3.0;
  }
  f.write_2d("/cells/sigma_eff", sigma, 9, "pressure");
  f.write_1d("/cells/sigma_eff_mean", mean, "pressure");
}

void MechanicsRun::annotate(StepRecord& r, const transport::SampleState& s) {
  const double V = coupling_->box().volume();
  const auto contact = mech::mean_and_deviator(sums_.contact, V);
  r.p_eff = contact[0];
  r.q_eff = contact[1];
  r.p_cap = s.sum_F_ell / (3.0 * s.cell_volume);
  r.p_air = s.sum_du_V != 0.0 ? -s.sum_du_V / s.cell_volume : 0.0;
  r.p_net = r.p_eff - r.p_cap - r.p_air;
  r.chi = s.psi != 0.0 ? (r.p_eff - r.p_net) / s.psi : 0.0;
  r.porosity = 1.0 - solid_volume_ / V; // changes only with a stress-controlled box
  r.void_ratio = r.porosity / (1.0 - r.porosity);
  const geometry::Box& box = coupling_->box();
  r.volumetric_strain = 1.0 - V / box_start_.volume();
  r.axial_strain = 1.0 - box.length.z / box_start_.length.z;
  r.max_displacement = max_displacement_ / sample_.summary().mean_diameter;
  r.max_displacement_skeleton = max_displacement_skeleton_ / sample_.summary().mean_diameter;
  r.dem_steps = last_substeps_;
  last_substeps_ = 0;
}

std::string MechanicsRun::summary() const {
  char line[512];
  if (mech_.mode == mech::MechMode::Frozen)
    std::snprintf(line, sizeof line,
                  "mechanics: frozen (no DEM step; contact stress computed once)");
  else
    std::snprintf(line, sizeof line,
                  "mechanics: %s, %lld relaxations, %lld DEM steps, %lld stopped at "
                  "-mech_max_substeps, %lld re-tessellations; settling %lld DEM steps, %.3g d; "
                  "then largest displacement %.3g d (%.3g d of the grains with >= 4 contacts); "
                  "%lld overfilled cells gave %.3g of water to their neighbours",
                  std::string(mech::to_string(mech_.mode)).c_str(),
                  static_cast<long long>(coupling_->relaxations()),
                  static_cast<long long>(coupling_->total_substeps()),
                  static_cast<long long>(coupling_->not_at_rest()),
                  static_cast<long long>(retessellations_),
                  static_cast<long long>(settle_substeps_),
                  settle_displacement_ / sample_.summary().mean_diameter,
                  max_displacement_ / sample_.summary().mean_diameter,
                  max_displacement_skeleton_ / sample_.summary().mean_diameter,
                  static_cast<long long>(overfilled_cells_), overfill_moved_);
  return line;
}

} // namespace wetpack::scene
