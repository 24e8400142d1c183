// The coupled mechanics of one run (mechanics_run.hpp).
#include "wetpack/scene/mechanics_run.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/format.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/core/rendezvous.hpp"
#include "wetpack/core/sphere.hpp"
#include "wetpack/io/checkpoint.hpp"
#include "wetpack/mech/overfill.hpp"
#include "wetpack/mech/owner_rows.hpp"
#include "wetpack/parallel/reproducible_sum.hpp"

namespace wetpack::scene {

MechanicsRun::MechanicsRun(MPI_Comm comm, Sample& sample, const mech::MechParams& mech,
                           const water::WaterParams& water)
    : comm_(comm), sample_(sample), mech_(mech) {
  dem::Particles& p = sample.grains_for_motion();
  if (mech.grain_density != 1.0) // the packing's grains have density 1
    for (std::size_t i = 0; i < p.x.size(); ++i)
      p.mass[i] = mech.grain_density * sphere_volume(p.radius[i]);
  coupling_ = std::make_unique<mech::MechCoupling>(p, sample.decomposition(), sample.box(),
                                                   sample.options().dem, mech, water);
  {
    StageGuard stage(log_stage("DEM"));
    coupling_->start();
    sums_ = coupling_->stress_sums();
    keep_cell_terms();
  }
  std::vector<double> solid(p.n_owned);
  for (std::size_t i = 0; i < p.n_owned; ++i)
    solid[i] = sphere_volume(p.radius[i]);
  solid_volume_ = parallel::reproducible_sum(comm, solid); // the same bits on any rank count
  if (mech.mode == mech::MechMode::Frozen) {
    // Nothing more is computed: the grains as they were, the DEM (its list) freed, no
    // per-grain displacement tracking.
    box_start_ = sample.box();
    coupling_->drop_ghosts();
    coupling_.reset();
    p.shrink_to_fit(); // the DEM ghosts' room (up to the owned grains again) is freed too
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
    return;            // dynamic runs start from the same settled state as quasistatic ones
  if (!mech_.settle) { // from the packing as it was read (-mech_settle false)
    mark_start();
    return;
  }
  // Up to ten relaxations: the packing's own residual motion and the pull of the first bridges,
  // until one ends at rest under the bridges of the current tessellation: a re-tessellation
  // rebinds the bridges to new cells (V_br rebased), so their forces change and the grains
  // are no longer at rest. After a re-tessellation the initial bridges are formed anew on the
  // new cells (the state before any hydraulic step: the same water, θ_min), so pairs that the
  // settling brought together get their bridge now, not at the first hydraulic step.
  for (int k = 0; k < 10; ++k) {
    const mech::RelaxResult r = relax_and_retessellate(flow);
    settle_substeps_ += r.substeps;
    if (r.at_rest && !r.retessellated)
      break;
    if (r.retessellated)
      form_initial_bridges(flow);
  }
  last_substeps_ = 0;
  settle_displacement_ = max_displacement_;
  mark_start();
}

void MechanicsRun::form_initial_bridges(transport::FlowProblem& flow) {
  const PetscScalar* a = nullptr;
  PetscInt n = 0;
  WP_PETSC(VecGetLocalSize(flow.water(), &n));
  WP_PETSC(VecGetArrayRead(flow.water(), &a));
  const std::vector<double> V(a, a + n);
  WP_PETSC(VecRestoreArrayRead(flow.water(), &a));
  flow.set_water(V, true);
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
    // A dynamic hydraulic step that took no DEM step moved nothing and set no bonds: the
    // stresses stay those of the last DEM evaluation, even when a re-tessellation has since
    // re-set the bonds from the rebased bridges (the DEM evaluates them at its next step). A
    // continuation, whose restart set the bonds from the water it read, reports the snapshot's.
    if (r.substeps > 0 || dt < 0.0) {
      sums_ = coupling_->stress_sums();
      keep_cell_terms();
    }
  }
  if (r.box_changed)
    sample_.set_box(coupling_->box()); // the decomposition changed with the DEM's box
  const double mean_radius = 0.5 * sample_.summary().mean_diameter;
  // The step count is the coupling's relaxation count (every accepted hydraulic step; a
  // restart reads it back), so a continuation re-tessellates on the same steps.
  const double moved = coupling_->max_displacement(); // since the last tessellation
  const bool cadence =
      mech_.retess_every > 0 && coupling_->relaxations() % mech_.retess_every == 0 && moved > 0.0;
  if (r.owners_changed || cadence || moved > mech_.retess_fraction * mean_radius) {
    coupling_->drop_ghosts();
    sample_.tessellate(); // its own log stage
    flow.rebind(sample_.graph_ptr());
    coupling_->start();
    ++retessellations_;
    redistribute_overfill(flow);
    r.retessellated = true;
    faces_moved_ = false;
  } else {
    move_faces_with_grains(flow);
    faces_moved_ = true;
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

void MechanicsRun::move_faces_with_grains(transport::FlowProblem& flow) {
  const dem::Particles& p = sample_.grains();
  std::unordered_map<std::int64_t, std::size_t> at; // owned first, then the DEM's ghosts
  at.reserve(p.size());
  for (std::size_t k = 0; k < p.size(); ++k)
    at.emplace(p.id[k], k);
  geometry::CellGraph& g = sample_.graph_for_motion();
  const geometry::Box& box = coupling_->box();
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    const auto a = at.find(g.gid[i]);
    if (a == at.end())
      continue;
    for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f) {
      const std::int64_t gj = g.gid[static_cast<std::size_t>(g.face_cell[f])];
      const auto b = gj == g.gid[i] ? at.end() : at.find(gj);
      if (b == at.end()) // beyond the DEM's halo (no bridge reaches it), or its own image
        continue;
      // From the home positions (a ghost's z before its image shift): the two faces of a pair
      // across the z cut are then exact negations, as on one rank.
      const std::size_t ka = a->second, kb = b->second;
      const Vec3 d = box.minimum_image(Vec3{p.x[kb].x, p.x[kb].y, p.home_z(kb)} -
                                       Vec3{p.x[ka].x, p.x[ka].y, p.home_z(ka)});
      const double len = std::sqrt(dot(d, d));
      g.face_distance[f] = len;
      g.face_normal[f] = (1.0 / len) * d;
    }
  }
  // Ghost cells' faces are not read by the transport (only the owned cells' faces).
  long long changed = flow.refresh_face_geometry();
  MPI_Allreduce(MPI_IN_PLACE, &changed, 1, MPI_LONG_LONG, MPI_SUM, comm_);
  moved_bridge_changes_ += changed;
}

void MechanicsRun::redistribute_overfill(transport::FlowProblem& flow) {
  const geometry::CellGraph& g = flow.graph();
  if (mech_.overfill_keep) { // the authors' code: the water stays; counted only
    const PetscScalar* a = nullptr;
    WP_PETSC(VecGetArrayRead(flow.water(), &a));
    long long cells = 0;
    double excess = 0.0;
    for (std::size_t i = 0; i < g.n_owned; ++i)
      if (const double full = (1.0 - mech_.fill_margin) * g.void_volume[i]; a[i] > full) {
        ++cells;
        excess += a[i] - full;
      }
    WP_PETSC(VecRestoreArrayRead(flow.water(), &a));
    MPI_Allreduce(MPI_IN_PLACE, &cells, 1, MPI_LONG_LONG, MPI_SUM, comm_);
    MPI_Allreduce(MPI_IN_PLACE, &excess, 1, MPI_DOUBLE, MPI_SUM, comm_);
    overfilled_cells_ += cells;
    overfill_kept_ += excess;
    return;
  }
  transport::TransportState s = flow.state();
  const std::span<const double> voids(g.void_volume.data(), g.n_owned);
  const mech::OverfillResult r =
      mech::redistribute_overfill(g.face_begin, g.face_cell, s.water, voids, mech_.fill_margin);
  long long cells = r.cells;
  double amounts[2] = {r.moved, r.left};
  MPI_Allreduce(MPI_IN_PLACE, &cells, 1, MPI_LONG_LONG, MPI_SUM, comm_);
  MPI_Allreduce(MPI_IN_PLACE, amounts, 2, MPI_DOUBLE, MPI_SUM, comm_);
  if (cells == 0)
    return;
  if (amounts[1] > 0.0) { // what the same rank could not hold goes to neighbours elsewhere
    const mech::OverfillResult across = mech::redistribute_overfill_across(
        comm_, g.face_begin, g.face_cell, g.gid, s.water, voids, mech_.fill_margin);
    double more[2] = {across.moved, across.left};
    MPI_Allreduce(MPI_IN_PLACE, more, 2, MPI_DOUBLE, MPI_SUM, comm_);
    amounts[0] += more[0];
    amounts[1] = more[1];
  }
  if (amounts[1] > 0.0)
    throw RunError("coupled mechanics: after a re-tessellation " + std::to_string(cells) +
                   " cells hold more water than their void allows (-mech_fill_margin) and " +
                   format_g(amounts[1], 3) + " of it has no room in their neighbours");
  // BDF2 would read the moved water as part of the last step's change: its next step is
  // backward Euler's (backward Euler keeps its extrapolated Newton start, as before).
  if (flow.bdf2())
    s.last_dt = 0.0;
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

// Rows of the restart tables as they travel from the rank that read them to the grain's owner.
struct GrainRow {
  std::int64_t id;
  Vec3 x, v, omega, start;
  std::int32_t skeleton;
};
struct PositionRow {
  std::int64_t id;
  Vec3 x;
};
struct SpringRow {
  std::int64_t i, j;
  Vec3 xi;
};
struct RollRow {
  std::int64_t i, j;
  Vec3 theta;
  double twist;
};

/// This rank's block of a table of `n` rows (mech::row_block).
mech::RowBlock block_of(MPI_Comm comm, std::int64_t n) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  return mech::row_block(n, rank, size);
}

/// `rows` (this rank's block, in file order) delivered to the owners of their key grain
/// (`key`) among the ids `owned` of every rank, through the rendezvous by id: each owned
/// grain's rows in file order; rows of grains nobody owns are dropped. Collective.
template <class Row, class Key>
std::vector<Row> to_owners(MPI_Comm comm, std::span<const std::int64_t> owned,
                           const std::vector<Row>& rows, Key key) {
  std::vector<std::int64_t> ids(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k)
    ids[k] = key(rows[k]);
  std::vector<Row> out;
  for (const std::vector<Row>& of_grain :
       rendezvous_fetch<Row>(comm, ids, std::span<const Row>(rows), owned))
    out.insert(out.end(), of_grain.begin(), of_grain.end());
  return out;
}

/// The grains' positions of a geometry file (/grains/id, /grains/position), each row read by
/// one rank and sent to the owner of its grain among `owned`. Collective.
std::vector<PositionRow> positions_to_owners(MPI_Comm comm, const io::H5File& gf,
                                             std::span<const std::int64_t> owned) {
  const mech::RowBlock b = block_of(comm, gf.row_count(io::state_dataset::kGrainId));
  const std::vector<std::int64_t> id =
      gf.read_rows<std::int64_t>(io::state_dataset::kGrainId, b.begin, b.end);
  const std::vector<Vec3> x = gf.read_vec3_rows("/grains/position", b.begin, b.end);
  std::vector<PositionRow> rows(id.size());
  for (std::size_t k = 0; k < id.size(); ++k)
    rows[k] = {id[k], x[k]};
  return to_owners(comm, owned, rows, [](const PositionRow& r) { return r.id; });
}

/// Local index of every owned grain of `p` by id.
std::unordered_map<std::int64_t, std::size_t> owned_index(const dem::Particles& p) {
  std::unordered_map<std::int64_t, std::size_t> local;
  local.reserve(p.n_owned);
  for (std::size_t i = 0; i < p.n_owned; ++i)
    local[p.id[i]] = i;
  return local;
}

/// "" when every owned grain was found, else the InputError text naming `path` and the first
/// missing grain.
std::string missing_grain(const dem::Particles& p, const std::vector<std::uint8_t>& found,
                          const std::string& path) {
  for (std::size_t i = 0; i < p.n_owned; ++i)
    if (!found[i])
      return path + ": the snapshot does not hold grain " + std::to_string(p.id[i]);
  return {};
}

} // namespace

void MechanicsRun::restore_tessellation_positions(MPI_Comm comm, const std::string& path,
                                                  Sample& sample) {
  io::H5File f = io::H5File::open_read(comm, path);
  if (!f.exists(md::kPosition))
    throw InputError(path + ": holds no coupled-mechanics state (" + md::kPosition +
                     "): it comes from a frozen run; continue it with -mech_mode frozen");
  // The cells' positions are the geometry file's (one per tessellation, named by the snapshot).
  // Each rank reads a block of the file's rows and sends them to the grains' owners: O(N/P).
  const std::string geometry = io::state_geometry_path(f, path);
  const io::H5File gf = io::H5File::open_read(comm, geometry);
  dem::Particles& p = sample.grains_for_motion();
  p.clear_ghosts();
  const std::vector<PositionRow> rows =
      positions_to_owners(comm, gf, std::span<const std::int64_t>(p.id.data(), p.n_owned));
  const auto local = owned_index(p);
  std::vector<std::uint8_t> found(p.n_owned, 0);
  for (const PositionRow& r : rows) {
    const std::size_t i = local.at(r.id);
    p.x[i] = r.x;
    found[i] = 1;
  }
  const std::string problem = missing_grain(p, found, geometry);
  require_collective(comm, problem.empty(), problem);
  // The cells were tessellated in the box of that tessellation; a servo may have changed the
  // box since (snapshots before it was stored: the current box).
  geometry::Box box, tess;
  box.length = {f.read_double_attribute("/", "box_x"), f.read_double_attribute("/", "box_y"),
                f.read_double_attribute("/", "box_z")};
  tess = box;
  if (f.has_attribute(md::kGroup, "tess_box_x"))
    tess.length = {f.read_double_attribute(md::kGroup, "tess_box_x"),
                   f.read_double_attribute(md::kGroup, "tess_box_y"),
                   f.read_double_attribute(md::kGroup, "tess_box_z")};
  sample.decomposition().set_box(tess);
  sample.set_box(tess);
  sample.tessellate();
  if (tess.length.x != box.length.x || tess.length.y != box.length.y ||
      tess.length.z != box.length.z) {
    sample.decomposition().set_box(box);
    sample.set_box(box);
  }
}

void MechanicsRun::write_positions(io::H5File& f) {
  if (mech_.mode == mech::MechMode::Frozen)
    return;
  const dem::Particles& p = sample_.grains();
  const geometry::CellGraph& g = sample_.graph();
  bool same = p.n_owned == g.n_owned;
  for (std::size_t i = 0; same && i < g.n_owned; ++i)
    same = p.id[i] == g.gid[i];
  require_collective(comm_, same,
                     "coupled mechanics: the DEM's grains are not the cells' at a stage frame");
  f.write_vec3(md::kPosition, std::span<const Vec3>(p.x.data(), g.n_owned), "length");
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
  put("tess_box_x", coupling_->tessellation_box().length.x);
  put("tess_box_y", coupling_->tessellation_box().length.y);
  put("tess_box_z", coupling_->tessellation_box().length.z);
  put("max_displacement", max_displacement_);
  put("max_displacement_skeleton", max_displacement_skeleton_);
  put("settle_displacement", settle_displacement_);
  put("overfill_moved", overfill_moved_);
  put("overfill_kept", overfill_kept_);
  put("clock_lag", coupling_->clock_lag());
  put_int("relaxations", coupling_->relaxations());
  put_int("substeps", coupling_->total_substeps());
  put_int("not_at_rest", coupling_->not_at_rest());
  put_int("retessellations", retessellations_);
  put_int("settle_substeps", settle_substeps_);
  put_int("overfilled_cells", overfilled_cells_);
  put_int("moved_bridge_changes", moved_bridge_changes_);
  put_int("last_substeps", last_substeps_);
  put_int("servo_phase", coupling_->servo_phase());
  put_int("faces_moved", faces_moved_ ? 1 : 0);
  // The stress sums of the last relaxation, which the snapshot's row reports: a restart has no
  // force evaluation of that relaxation to sum them from (a dynamic run's re-tessellation
  // advances the tangential springs once more after them).
  for (std::size_t c = 0; c < 9; ++c) {
    put(("stress_contact_" + std::to_string(c)).c_str(), sums_.contact[c]);
    put(("stress_bonds_" + std::to_string(c)).c_str(), sums_.bonds[c]);
  }
}

void MechanicsRun::read_restart(const std::string& path, transport::FlowProblem& flow) {
  if (mech_.mode == mech::MechMode::Frozen)
    return;
  // Every table is read in one block per rank and its rows sent to the owners of their
  // grains (core/rendezvous.hpp): O(N/P) rows per rank, whatever the rank count of the run
  // that wrote it.
  io::H5File f = io::H5File::open_read(comm_, path);
  dem::Particles& p = sample_.grains_for_motion();
  coupling_->drop_ghosts();
  const std::span<const std::int64_t> owned(p.id.data(), p.n_owned);
  const auto local = owned_index(p);
  std::vector<GrainRow> grains;
  {
    const mech::RowBlock b = block_of(comm_, f.row_count(io::state_dataset::kGrainId));
    const std::vector<std::int64_t> id =
        f.read_rows<std::int64_t>(io::state_dataset::kGrainId, b.begin, b.end);
    const std::vector<Vec3> x = f.read_vec3_rows(md::kPosition, b.begin, b.end),
                            v = f.read_vec3_rows(md::kVelocity, b.begin, b.end),
                            w = f.read_vec3_rows(md::kOmega, b.begin, b.end),
                            start = f.read_vec3_rows(md::kRunStart, b.begin, b.end);
    const std::vector<std::int32_t> skel = f.read_rows<std::int32_t>(md::kSkeleton, b.begin, b.end);
    std::vector<GrainRow> rows(id.size());
    for (std::size_t k = 0; k < id.size(); ++k)
      rows[k] = {id[k], x[k], v[k], w[k], start[k], skel[k]};
    grains = to_owners(comm_, owned, rows, [](const GrainRow& r) { return r.id; });
  }
  // The positions of the last tessellation are the snapshot's geometry file's (own row order).
  const std::string geometry = io::state_geometry_path(f, path);
  const std::vector<PositionRow> tess =
      positions_to_owners(comm_, io::H5File::open_read(comm_, geometry), owned);
  std::vector<SpringRow> springs;
  {
    const mech::RowBlock b = block_of(comm_, f.row_count(md::kSpringI));
    const std::vector<std::int64_t> i = f.read_rows<std::int64_t>(md::kSpringI, b.begin, b.end),
                                    j = f.read_rows<std::int64_t>(md::kSpringJ, b.begin, b.end);
    const std::vector<Vec3> xi = f.read_vec3_rows(md::kSpring, b.begin, b.end);
    std::vector<SpringRow> rows(i.size());
    for (std::size_t k = 0; k < i.size(); ++k)
      rows[k] = {i[k], j[k], xi[k]};
    springs = to_owners(comm_, owned, rows, [](const SpringRow& r) { return r.i; });
  }
  std::vector<RollRow> rolls;
  {
    const mech::RowBlock b = block_of(comm_, f.row_count(md::kRollI));
    const std::vector<std::int64_t> i = f.read_rows<std::int64_t>(md::kRollI, b.begin, b.end),
                                    j = f.read_rows<std::int64_t>(md::kRollJ, b.begin, b.end);
    const std::vector<Vec3> theta = f.read_vec3_rows(md::kRollTheta, b.begin, b.end);
    const std::vector<double> twist = f.read_rows<double>(md::kRollTwist, b.begin, b.end);
    std::vector<RollRow> rows(i.size());
    for (std::size_t k = 0; k < i.size(); ++k)
      rows[k] = {i[k], j[k], theta[k], twist[k]};
    rolls = to_owners(comm_, owned, rows, [](const RollRow& r) { return r.i; });
  }
  std::unordered_map<std::int64_t, Vec3> reference;
  x_run_start_.clear();
  skeleton_.clear();
  std::vector<std::uint8_t> found(p.n_owned, 0), found_tess(p.n_owned, 0);
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    p.springs[i].clear();
    p.rolls[i].clear();
  }
  for (const GrainRow& r : grains) {
    const std::size_t i = local.at(r.id);
    p.x[i] = r.x;
    p.v[i] = r.v;
    p.omega[i] = r.omega;
    x_run_start_[r.id] = r.start;
    if (r.skeleton)
      skeleton_.insert(r.id);
    found[i] = 1;
  }
  for (const PositionRow& r : tess) {
    reference[r.id] = r.x;
    found_tess[local.at(r.id)] = 1;
  }
  std::string problem = missing_grain(p, found, path);
  if (problem.empty())
    problem = missing_grain(p, found_tess, geometry);
  require_collective(comm_, problem.empty(), problem);
  // Rows arrive in file order, which lists each grain's histories sorted by the other id.
  for (const SpringRow& r : springs)
    p.springs[local.at(r.i)].push_back({r.j, r.xi});
  for (const RollRow& r : rolls)
    p.rolls[local.at(r.i)].push_back({r.j, r.theta, r.twist});
  const auto get = [&](const char* name) { return f.read_double_attribute(md::kGroup, name); };
  const auto get_int = [&](const char* name) { return f.read_int_attribute(md::kGroup, name); };
  box_start_.length = {get("box0_x"), get("box0_y"), get("box0_z")};
  max_displacement_ = get("max_displacement");
  max_displacement_skeleton_ = get("max_displacement_skeleton");
  settle_displacement_ = get("settle_displacement");
  overfill_moved_ = get("overfill_moved");
  overfill_kept_ = f.has_attribute(md::kGroup, "overfill_kept") ? get("overfill_kept") : 0.0;
  retessellations_ = get_int("retessellations");
  settle_substeps_ = get_int("settle_substeps");
  overfilled_cells_ = get_int("overfilled_cells");
  // Absent in snapshots written before it was kept (a continuation then counts from 0).
  moved_bridge_changes_ =
      f.has_attribute(md::kGroup, "moved_bridge_changes") ? get_int("moved_bridge_changes") : 0;
  last_substeps_ = get_int("last_substeps");
  {
    StageGuard stage(log_stage("DEM"));
    // servo_phase: absent in snapshots written before the dynamic servo (0 then).
    const std::int64_t servo_phase =
        f.has_attribute(md::kGroup, "servo_phase") ? get_int("servo_phase") : 0;
    coupling_->resume(flow, reference, get("clock_lag"), get_int("relaxations"),
                      get_int("substeps"), get_int("not_at_rest"), servo_phase);
    coupling_->set_tessellation_box(sample_.box()); // as read by restore_tessellation_positions
    if (f.has_attribute(md::kGroup, "tess_box_x"))
      coupling_->set_tessellation_box(
          geometry::Box{{get("tess_box_x"), get("tess_box_y"), get("tess_box_z")}});
    sums_ = coupling_->stress_sums();
    keep_cell_terms();
    if (f.has_attribute(md::kGroup, "stress_contact_0")) // (older snapshots: as summed here)
      for (std::size_t c = 0; c < 9; ++c) {
        sums_.contact[c] = get(("stress_contact_" + std::to_string(c)).c_str());
        sums_.bonds[c] = get(("stress_bonds_" + std::to_string(c)).c_str());
      }
  }
  // The faces where the grains were when the snapshot was written, as the run had them: moved
  // with the grains since the tessellation, or the tessellation's own when the snapshot's step
  // ended with one. (The two compute a face across the periodic z boundary in another order, so
  // moving faces the run had not moved made its continuation differ in the last bits.)
  // Snapshots written before the flag was kept: moved, as before.
  faces_moved_ = !f.has_attribute(md::kGroup, "faces_moved") || get_int("faces_moved") != 0;
  if (faces_moved_)
    move_faces_with_grains(flow);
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
  char line[640];
  if (mech_.mode == mech::MechMode::Frozen)
    std::snprintf(line, sizeof line,
                  "mechanics: frozen (no DEM step; contact stress computed once)");
  else
    std::snprintf(
        line, sizeof line,
        "mechanics: %s, %lld relaxations, %lld DEM steps of %.4g, %lld stopped at "
        "-mech_max_substeps, %lld re-tessellations; settling %lld DEM steps, %.3g d; "
        "then largest displacement %.3g d (%.3g d of the grains with >= 4 contacts); "
        "%lld overfilled cells %s %.3g of water; %lld bridges "
        "ruptured or formed as the grains moved between tessellations",
        std::string(mech::to_string(mech_.mode)).c_str(),
        static_cast<long long>(coupling_->relaxations()),
        static_cast<long long>(coupling_->total_substeps()), coupling_->solver().dt(),
        static_cast<long long>(coupling_->not_at_rest()), static_cast<long long>(retessellations_),
        static_cast<long long>(settle_substeps_),
        settle_displacement_ / sample_.summary().mean_diameter,
        max_displacement_ / sample_.summary().mean_diameter,
        max_displacement_skeleton_ / sample_.summary().mean_diameter,
        static_cast<long long>(overfilled_cells_),
        mech_.overfill_keep ? "kept (above 1 - margin of their void)" : "gave their neighbours",
        mech_.overfill_keep ? overfill_kept_ : overfill_moved_,
        static_cast<long long>(moved_bridge_changes_));
  return line;
}

} // namespace wetpack::scene
