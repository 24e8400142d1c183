// The coupled mechanics of one run (mechanics_run.hpp).
#include "wetpack/scene/mechanics_run.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/core/sphere.hpp"
#include "wetpack/io/checkpoint.hpp"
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
  double solid = 0.0;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    solid += sphere_volume(p.radius[i]);
  MPI_Allreduce(&solid, &solid_volume_, 1, MPI_DOUBLE, MPI_SUM, comm);
  if (mech.mode == mech::MechMode::Frozen) {
    // Nothing more is computed: the grains as they were, the DEM (its list) freed, no
    // per-grain displacement tracking.
    box_start_ = sample.box();
    coupling_->drop_ghosts();
    coupling_.reset();
    return;
  }
  mark_start();
}

const geometry::Box& MechanicsRun::current_box() const {
  return coupling_ ? coupling_->box() : sample_.box();
}

void MechanicsRun::mark_start() {
  const dem::Particles& p = sample_.grains();
  box_start_ = coupling_->box();
  x_run_start_.clear();
  skeleton_.clear();
  for (std::size_t i = 0; i < p.n_owned; ++i)
    x_run_start_[p.id[i]] = p.x[i];
  for (const std::int64_t id : coupling_->grains_with_contacts(4))
    skeleton_.insert(id);
  max_displacement_ = max_displacement_skeleton_ = 0.0;
}

void MechanicsRun::settle(transport::FlowProblem& flow) {
  if (mech_.mode == mech::MechMode::Frozen || resumed_)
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

namespace {

namespace md = io::mech_dataset;

/// Index of every grain id of a whole-file /grains/id.
std::unordered_map<std::int64_t, std::size_t> id_index(const std::vector<std::int64_t>& ids) {
  std::unordered_map<std::int64_t, std::size_t> index;
  index.reserve(ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k)
    index[ids[k]] = k;
  return index;
}

/// The row of grain `gid` in the file, or an InputError naming the file (agreed on by the
/// caller's collective check).
std::size_t row_of(const std::unordered_map<std::int64_t, std::size_t>& index, std::int64_t gid,
                   const std::string& path) {
  const auto it = index.find(gid);
  if (it == index.end())
    throw InputError(path + ": the snapshot does not hold grain " + std::to_string(gid));
  return it->second;
}

} // namespace

void MechanicsRun::restore_tessellation_positions(MPI_Comm comm, const std::string& path,
                                                  Sample& sample) {
  io::H5File f = io::H5File::open_read(comm, path);
  if (!f.exists(md::kPosition))
    throw InputError(path + ": holds no coupled-mechanics state (" + md::kPosition +
                     "): it comes from a frozen run; continue it with -mech_mode frozen");
  // The cells' positions are the geometry file's (one per tessellation, named by the snapshot).
  const std::string geometry = io::state_geometry_path(f, path);
  const io::H5File gf = io::H5File::open_read(comm, geometry);
  const std::vector<std::int64_t> ids = gf.read_all<std::int64_t>(io::state_dataset::kGrainId);
  const std::vector<Vec3> x =
      gf.read_vec3_rows("/grains/position", 0, gf.row_count("/grains/position"));
  const auto index = id_index(ids);
  dem::Particles& p = sample.grains_for_motion();
  p.clear_ghosts();
  std::string problem;
  for (std::size_t i = 0; i < p.n_owned && problem.empty(); ++i)
    try {
      p.x[i] = x[row_of(index, p.id[i], geometry)];
    } catch (const InputError& e) {
      problem = e.what();
    }
  require_collective(comm, problem.empty(), problem);
  geometry::Box box;
  box.length = {f.read_double_attribute("/", "box_x"), f.read_double_attribute("/", "box_y"),
                f.read_double_attribute("/", "box_z")};
  sample.decomposition().set_box(box);
  sample.set_box(box);
  sample.tessellate();
}

void MechanicsRun::write_restart(io::H5File& f) {
  if (mech_.mode == mech::MechMode::Frozen)
    return;
  const dem::Particles& p = sample_.grains();
  const geometry::CellGraph& g = sample_.graph();
  const std::size_t n = g.n_owned;
  bool same = p.n_owned == n;
  for (std::size_t i = 0; same && i < n; ++i)
    same = p.id[i] == g.gid[i];
  require_collective(comm_, same,
                     "coupled mechanics: the DEM's grains are not the cells' at a snapshot");
  std::vector<Vec3> start(n);
  std::vector<std::int32_t> skeleton(n);
  std::vector<std::int64_t> si, sj, ri, rj;
  std::vector<Vec3> xi, theta;
  std::vector<double> twist;
  for (std::size_t i = 0; i < n; ++i) {
    const auto it = x_run_start_.find(p.id[i]);
    start[i] = it == x_run_start_.end() ? p.x[i] : it->second;
    skeleton[i] = skeleton_.count(p.id[i]) ? 1 : 0;
    for (const dem::ContactSpring& c : p.springs[i]) {
      si.push_back(p.id[i]);
      sj.push_back(c.other_id);
      xi.push_back(c.spring);
    }
    for (const dem::ContactRoll& c : p.rolls[i]) {
      ri.push_back(p.id[i]);
      rj.push_back(c.other_id);
      theta.push_back(c.theta);
      twist.push_back(c.twist);
    }
  }
  f.write_vec3(md::kPosition, std::span<const Vec3>(p.x.data(), n), "length");
  f.write_vec3(md::kVelocity, std::span<const Vec3>(p.v.data(), n), "length/time");
  f.write_vec3(md::kOmega, std::span<const Vec3>(p.omega.data(), n), "1/time");
  f.write_vec3(md::kRunStart, start, "length");
  f.write_1d(md::kSkeleton, skeleton);
  f.write_1d(md::kSpringI, si);
  f.write_1d(md::kSpringJ, sj);
  f.write_vec3(md::kSpring, xi, "length");
  f.write_1d(md::kRollI, ri);
  f.write_1d(md::kRollJ, rj);
  f.write_vec3(md::kRollTheta, theta, "rad");
  f.write_1d(md::kRollTwist, twist, "rad");
  const auto put = [&](const char* name, double v) { f.write_attribute(md::kGroup, name, v); };
  const auto put_int = [&](const char* name, std::int64_t v) {
    f.write_attribute(md::kGroup, name, v);
  };
  put("box0_x", box_start_.length.x);
  put("box0_y", box_start_.length.y);
  put("box0_z", box_start_.length.z);
  put("max_displacement", max_displacement_);
  put("max_displacement_skeleton", max_displacement_skeleton_);
  put("settle_displacement", settle_displacement_);
  put("overfill_moved", overfill_moved_);
  put("clock_lag", coupling_->clock_lag());
  put_int("relaxations", coupling_->relaxations());
  put_int("substeps", coupling_->total_substeps());
  put_int("not_at_rest", coupling_->not_at_rest());
  put_int("retessellations", retessellations_);
  put_int("settle_substeps", settle_substeps_);
  put_int("overfilled_cells", overfilled_cells_);
  put_int("last_substeps", last_substeps_);
}

void MechanicsRun::read_restart(const std::string& path, transport::FlowProblem& flow) {
  if (mech_.mode == mech::MechMode::Frozen)
    return;
  io::H5File f = io::H5File::open_read(comm_, path);
  const std::vector<std::int64_t> ids = f.read_all<std::int64_t>(io::state_dataset::kGrainId);
  const auto index = id_index(ids);
  const auto all_vec3 = [&](const char* d) { return f.read_vec3_rows(d, 0, f.row_count(d)); };
  const std::vector<Vec3> x = all_vec3(md::kPosition), v = all_vec3(md::kVelocity),
                          w = all_vec3(md::kOmega), start = all_vec3(md::kRunStart);
  // The positions of the last tessellation are the snapshot's geometry file's (own row order).
  const std::string geometry = io::state_geometry_path(f, path);
  const io::H5File gf = io::H5File::open_read(comm_, geometry);
  const auto tess_index = id_index(gf.read_all<std::int64_t>(io::state_dataset::kGrainId));
  const std::vector<Vec3> tess =
      gf.read_vec3_rows("/grains/position", 0, gf.row_count("/grains/position"));
  const std::vector<std::int32_t> skel = f.read_all<std::int32_t>(md::kSkeleton);
  const std::vector<std::int64_t> si = f.read_all<std::int64_t>(md::kSpringI),
                                  sj = f.read_all<std::int64_t>(md::kSpringJ),
                                  ri = f.read_all<std::int64_t>(md::kRollI),
                                  rj = f.read_all<std::int64_t>(md::kRollJ);
  const std::vector<Vec3> xi = all_vec3(md::kSpring), theta = all_vec3(md::kRollTheta);
  const std::vector<double> twist = f.read_all<double>(md::kRollTwist);
  dem::Particles& p = sample_.grains_for_motion();
  coupling_->drop_ghosts();
  std::unordered_map<std::int64_t, std::size_t> local;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    local[p.id[i]] = i;
  std::unordered_map<std::int64_t, Vec3> reference;
  x_run_start_.clear();
  skeleton_.clear();
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const std::size_t k = row_of(index, p.id[i], path);
    p.x[i] = x[k];
    p.v[i] = v[k];
    p.omega[i] = w[k];
    p.springs[i].clear();
    p.rolls[i].clear();
    reference[p.id[i]] = tess[row_of(tess_index, p.id[i], geometry)];
    x_run_start_[p.id[i]] = start[k];
    if (skel[k])
      skeleton_.insert(p.id[i]);
  }
  for (std::size_t k = 0; k < si.size(); ++k)
    if (const auto it = local.find(si[k]); it != local.end())
      p.springs[it->second].push_back({sj[k], xi[k]});
  for (std::size_t k = 0; k < ri.size(); ++k)
    if (const auto it = local.find(ri[k]); it != local.end())
      p.rolls[it->second].push_back({rj[k], theta[k], twist[k]});
  const auto get = [&](const char* name) { return f.read_double_attribute(md::kGroup, name); };
  const auto get_int = [&](const char* name) { return f.read_int_attribute(md::kGroup, name); };
  box_start_.length = {get("box0_x"), get("box0_y"), get("box0_z")};
  max_displacement_ = get("max_displacement");
  max_displacement_skeleton_ = get("max_displacement_skeleton");
  settle_displacement_ = get("settle_displacement");
  overfill_moved_ = get("overfill_moved");
  retessellations_ = get_int("retessellations");
  settle_substeps_ = get_int("settle_substeps");
  overfilled_cells_ = get_int("overfilled_cells");
  last_substeps_ = get_int("last_substeps");
  {
    StageGuard stage(log_stage("DEM"));
    coupling_->resume(flow, reference, get("clock_lag"), get_int("relaxations"),
                      get_int("substeps"), get_int("not_at_rest"));
    sums_ = coupling_->stress_sums();
    keep_cell_terms();
  }
  resumed_ = true;
}

void MechanicsRun::annotate(StepRecord& r, const transport::SampleState& s) {
  const double V = current_box().volume();
  const auto contact = mech::mean_and_deviator(sums_.contact, V);
  r.p_eff = contact[0];
  r.q_eff = contact[1];
  r.p_cap = s.sum_F_ell / (3.0 * s.cell_volume);
  r.p_air = s.sum_du_V != 0.0 ? -s.sum_du_V / s.cell_volume : 0.0;
  r.p_net = r.p_eff - r.p_cap - r.p_air;
  r.chi = s.psi != 0.0 ? (r.p_eff - r.p_net) / s.psi : 0.0;
  r.porosity = 1.0 - solid_volume_ / V; // changes only with a stress-controlled box
  r.void_ratio = r.porosity / (1.0 - r.porosity);
  const geometry::Box& box = current_box();
  r.volumetric_strain = 1.0 - V / box_start_.volume();
  r.axial_strain = 1.0 - box.length.z / box_start_.length.z;
  // What the oedometric servo holds: the grains' own zz sums (contacts and bridges at current
  // positions) over the box, minus the held air pressure.
  r.sigma_zz_net = (sums_.contact[8] + sums_.bonds[8]) / V - r.p_air;
  r.max_displacement = max_displacement_ / sample_.summary().mean_diameter;
  r.max_displacement_skeleton = max_displacement_skeleton_ / sample_.summary().mean_diameter;
  r.dem_steps = last_substeps_; // set by each step's relaxation (0 before the first)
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
