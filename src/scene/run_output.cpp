// RunRecorder: retention.csv, run.log, state snapshots (+XDMF), stage files, progress, PNGs.
#include "wetpack/scene/run_output.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <unordered_map>
#include <unordered_set>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/format.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/core/process.hpp"
#include "wetpack/core/stop_signal.hpp"
#include "wetpack/io/output_manifest.hpp"
#include "wetpack/io/provenance.hpp"
#include "wetpack/transport/bridge_report.hpp"
#include "wetpack/water/suction.hpp"

namespace fs = std::filesystem;

namespace wetpack::scene {
namespace {

double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

using transport::phase_name;

} // namespace

OutputParams read_output_params(OptionReader& opts, const std::string& default_dir) {
  OutputParams p;
  opts.section("Output");
  p.dir = opts.text("output_dir", default_dir, "directory of the run's files");
  p.overwrite = opts.flag("overwrite", false, "replace an existing wetpack output directory");
  p.snapshot_every = static_cast<int>(
      opts.integer("output_snapshot_every", 0,
                   "also write a state snapshot every N steps (0: turning points and end)",
                   IntRange{0, 2147483647}));
  p.snapshot_seconds =
      opts.real("output_snapshot_seconds", 0.0, "s",
                "also write a state snapshot every this many wall-clock seconds (0: off)",
                Range::non_negative());
  p.stages = opts.reals("output_stages", {0.3, 0.5, 0.7}, "",
                        "S_r at which per-cell and per-bridge stage files and frames are "
                        "written (the state inside the step that passes each)",
                        Range::open_unit());
  p.curve_dSr = opts.real(
      "output_curve_dSr", p.curve_dSr, "",
      "also write retention_curve.csv: every step and the sample at each multiple of this "
      "S_r inside a step, evaluated at the step's interpolated water (0: off)",
      Range::closed(0.0, 0.5));
  p.plots = opts.flag("output_plots", true, "make PNG figures at the end (python3-matplotlib)");
  p.quiet = opts.flag("quiet", false, "no progress line");
  if (p.dir.empty())
    throw InputError("option -output_dir must not be empty");
  // Each point costs one bridge and suction evaluation: a typo such as 1e-7 would ask for
  // millions of them.
  if (p.curve_dSr > 0.0 && p.curve_dSr < 1e-4)
    throw InputError("option -output_curve_dSr " + format_g(p.curve_dSr) +
                     ": must be 0 (no curve) or at least 1e-4 (each point costs a bridge "
                     "evaluation)");
  if (p.snapshot_every < 0)
    throw InputError("option -output_snapshot_every must be non-negative");
  if (!(p.snapshot_seconds >= 0.0 && std::isfinite(p.snapshot_seconds)))
    throw InputError("option -output_snapshot_seconds must be non-negative");
  for (double s : p.stages)
    if (!(s > 0 && s < 1))
      throw InputError("option -output_stages: values must lie in (0, 1)");
  return p;
}

void check_output_dir(MPI_Comm comm, const std::string& dir, bool overwrite,
                      const std::vector<std::string>& keep) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  const std::string problem = rank == 0 ? io::output_dir_problem(dir, overwrite, keep) : "";
  require_collective(comm, problem.empty(), problem);
}

void create_output_dir(MPI_Comm comm, const std::string& dir) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::string problem;
  if (rank == 0) {
    std::error_code ec;
    if (io::has_manifest(dir))
      problem = io::clear_output_dir(dir);
    if (problem.empty()) {
      fs::create_directories(dir, ec);
      if (!ec) {
        io::manifest_add(dir, "snapshots/");
        io::manifest_add(dir, "stages/");
        fs::create_directories(fs::path(dir) / "snapshots", ec);
        fs::create_directories(fs::path(dir) / "stages", ec);
      }
      if (ec)
        problem = "cannot create output directory " + dir + ": " + ec.message();
    }
  }
  require_collective(comm, problem.empty(), problem);
}

namespace {
/// One row of retention.csv, in the order of its header (RunRecorder's constructor).
std::vector<io::CsvValue> retention_row(const StepRecord& r) {
  return {r.time,
          std::string(phase_name(r.phase)),
          std::int64_t{r.cycle},
          r.Sr,
          r.psi,
          r.psi_bar,
          r.Theta,
          r.water,
          r.inflow_cumulative,
          r.dt,
          std::int64_t{r.snes_its},
          std::int64_t{r.ksp_its},
          r.p_eff,
          r.q_eff,
          r.p_cap,
          r.p_air,
          r.p_net,
          r.chi,
          r.porosity,
          r.void_ratio,
          r.volumetric_strain,
          r.axial_strain,
          r.sigma_zz_net,
          r.max_displacement,
          r.max_displacement_skeleton,
          r.dem_steps};
}
} // namespace

RunRecorder::RunRecorder(MPI_Comm comm, const OutputParams& params, const std::string& resolved,
                         const Sample& sample, transport::FlowProblem& flow,
                         transport::TimeStepper& stepper, ScanController& controller, double gamma)
    : comm_(comm), params_(params), resolved_options_(resolved), sample_(sample), flow_(flow),
      stepper_(stepper), controller_(controller), gamma_(gamma) {
  MPI_Comm_rank(comm, &rank_);
  wall_start_ = wall_now();
  if (rank_ == 0)
    for (const char* f : {"retention.csv", "stages/index.csv", "snapshots/series.xmf", "run.log"})
      io::manifest_add(params.dir, f);
  last_wall_snapshot_ = wall_start_;
  csv_ = io::CsvWriter::open_on_rank0(comm, params.dir + "/retention.csv",
                                      {"time",
                                       "phase",
                                       "cycle",
                                       "Sr",
                                       "psi",
                                       "psi_bar",
                                       "Theta",
                                       "water_volume",
                                       "inflow_cumulative",
                                       "dt",
                                       "snes_its",
                                       "ksp_its",
                                       "p_eff",
                                       "q_eff",
                                       "p_cap",
                                       "p_air",
                                       "p_net",
                                       "chi",
                                       "porosity",
                                       "void_ratio",
                                       "volumetric_strain",
                                       "axial_strain",
                                       "sigma_zz_net",
                                       "max_displacement",
                                       "max_displacement_skeleton",
                                       "dem_steps"});
  if (params.curve_dSr > 0.0) {
    if (rank_ == 0)
      io::manifest_add(params.dir, "retention_curve.csv");
    curve_ = io::CsvWriter::open_on_rank0(comm, params.dir + "/retention_curve.csv",
                                          {"time", "phase", "cycle", "Sr", "psi", "psi_bar",
                                           "Theta", "water_volume", "inflow_cumulative", "point"});
  }
  stage_index_ = io::CsvWriter::open_on_rank0(
      comm, params.dir + "/stages/index.csv",
      {"label", "phase", "cycle", "Sr", "psi_bar", "time", "snapshot_time", "snapshot_Sr"});
  series_ = std::make_unique<io::XdmfSeries>(comm, params.dir + "/snapshots/series.xmf");
  if (rank_ == 0) {
    std::ofstream log(params.dir + "/run.log");
    log << "# wetpack " << WETPACK_VERSION << " (" << io::build_commit()
        << ")\n# resolved options\n"
        << resolved;
    const auto& s = sample.summary();
    log << "# sample: " << s.n_grains << " grains (" << s.origin << "), porosity "
        << s.porosity_nominal << " (cells " << s.porosity_cells << "), coordination "
        << s.coordination << ", " << s.n_faces << " faces\n";
  }
}

void RunRecorder::log_line(const std::string& line) {
  if (rank_ != 0)
    return;
  std::ofstream log(params_.dir + "/run.log", std::ios::app);
  log << line << '\n';
}

void RunRecorder::progress(const StepRecord& r, bool force) {
  if (params_.quiet || rank_ != 0)
    return;
  const double now = wall_now();
  if (!force && now - last_progress_ < params_.progress_seconds)
    return;
  last_progress_ = now;
  const double elapsed = now - wall_start_;
  char eta[32] = "";
  if (total_path_ > 0.0 && path_ > 1e-3 * total_path_)
    std::snprintf(eta, sizeof eta, "  ~%.0fs left",
                  elapsed * std::max(total_path_ / path_ - 1.0, 0.0));
  std::printf("[%s c%d] t %-9.4g Sr %.4f psi_bar %-8.4g step %-6lld dt %-8.3g newton %d  %.0fs%s\n",
              phase_name(r.phase), r.cycle, r.time, r.Sr, r.psi_bar,
              static_cast<long long>(stepper_.state().steps), r.dt, r.snes_its, elapsed, eta);
  std::fflush(stdout);
}

void RunRecorder::write_curve(const StepRecord& r, bool step) {
  if (curve_)
    curve_->write_row({r.time, std::string(phase_name(r.phase)), std::int64_t{r.cycle}, r.Sr, r.psi,
                       r.psi_bar, r.Theta, r.water, r.inflow_cumulative,
                       std::string(step ? "step" : "within")});
}

void RunRecorder::on_curve(const StepRecord& r) {
  std::string failure;
  try {
    write_curve(r, false);
  } catch (const OutputError& e) {
    failure = e.what();
  }
  if (const std::string f = collective_failure(comm_, failure.empty(), failure); !f.empty())
    throw OutputError(f);
}

void RunRecorder::on_step(const StepRecord& r) {
  // Only rank 0 writes the table: a failed write (full disk) is agreed on, so every rank stops.
  std::string failure;
  if (csv_)
    try {
      csv_->write_row(retention_row(r));
      write_curve(r, true);
    } catch (const OutputError& e) {
      failure = e.what();
    }
  if (const std::string f = collective_failure(comm_, failure.empty(), failure); !f.empty())
    throw OutputError(f);
  // The stages passed inside this step (on_stage wrote their tables): index rows, and the
  // step's state as their snapshot (a state a run can continue from).
  if (!pending_stages_.empty()) {
    const auto pending = std::move(pending_stages_);
    pending_stages_.clear();
    if (stage_index_)
      for (const auto& [label, at] : pending)
        stage_index_->write_row({label, std::string(phase_name(at.phase)), std::int64_t{at.cycle},
                                 at.Sr, at.psi_bar, at.time, r.time, r.Sr});
    for (const auto& [label, at] : pending)
      snapshot("stage_" + label); // the frame src/plot/wetpack_render.py draws
  }
  if (steps_ > 0)
    path_ += std::abs(r.Sr - last_.Sr);
  ++steps_;
  last_ = r;
  if (steps_ == 2) {
    const auto st = flow_.bridge_statistics();
    // Only a run that uses Soulie's fit is warned (the exact law has no calibration range).
    if (st.outside_calibration > 0 && rank_ == 0 &&
        flow_.bridges().params().law == water::BridgeLaw::Soulie)
      std::fprintf(
          stderr,
          "wetpack: warning: %.0f %% of the bridges lie outside the range Soulie's force was "
          "fitted on (v <= 0.05, theta <= 50 deg); the share over the run is in run.log\n",
          100.0 * static_cast<double>(st.outside_calibration) /
              static_cast<double>(st.bridge_steps));
  }
  if (params_.snapshot_every > 0 && steps_ % params_.snapshot_every == 0)
    snapshot("step");
  progress(r, false);
  step_boundary();
}

void RunRecorder::step_boundary() {
  // One reduction per step: [stop signal (largest number on any rank), snapshot due (rank 0)].
  int flags[2] = {pending_stop_signal(), 0};
  if (rank_ == 0 && params_.snapshot_seconds > 0.0 &&
      wall_now() - last_wall_snapshot_ >= params_.snapshot_seconds)
    flags[1] = 1;
  MPI_Allreduce(MPI_IN_PLACE, flags, 2, MPI_INT, MPI_MAX, comm_);
  if (flags[0] != 0) {
    const double t0 = wall_now();
    const std::string path = snapshot("stop");
    char line[200];
    std::snprintf(line, sizeof line,
                  "# stopped by %s at t = %.17g after %lld steps; final snapshot (%.3f s) ",
                  signal_name(flags[0]).c_str(), stepper_.state().time,
                  static_cast<long long>(stepper_.state().steps), wall_now() - t0);
    log_line(line + path);
    throw StopRequested(flags[0], path);
  }
  if (flags[1] != 0) {
    snapshot("wall");
    last_wall_snapshot_ = wall_now();
  }
}

void RunRecorder::resume(const RecorderCounters& c, const StepRecord& r) {
  if (csv_) {
    csv_->write_row(retention_row(r));
    write_curve(r, true);
  }
  steps_ = c.steps;
  n_snapshots_ = static_cast<int>(c.snapshots);
  path_ = c.path;
  last_ = r;
}

void RunRecorder::on_turn(const StepRecord& r) {
  snapshot(std::string("turn_") + phase_name(r.phase));
  progress(r, true);
}

void RunRecorder::on_stage(const StepRecord& at, double S_stage) {
  char label[96];
  std::snprintf(label, sizeof label, "%s_c%d_S%.2f", phase_name(at.phase), at.cycle, S_stage);
  // The report is of the state inside the step (FlowProblem::within_water, within_eval). The
  // solver's scratch holds nothing the commit reads: its room holds the report and rows.
  flow_.release_scratch();
  const transport::BridgeReport rep = transport::bridge_report_within_step(flow_);
  const auto& g = flow_.graph();
  // Each rank writes its own rows into the shared file (nothing gathered on one rank).
  const std::string cells = params_.dir + "/stages/cells_" + label + ".csv";
  const std::string bridges = params_.dir + "/stages/bridges_" + label + ".csv";
  if (rank_ == 0) {
    io::manifest_add(params_.dir, std::string("stages/cells_") + label + ".csv");
    io::manifest_add(params_.dir, std::string("stages/bridges_") + label + ".csv");
  }
  std::string rows;
  char line[160];
  for (std::size_t b = 0; b < rep.i.size(); ++b) {
    std::snprintf(line, sizeof line, "%.6g,%.6g,%.6g\n", water::rad_to_deg(rep.theta[b]), rep.V[b],
                  rep.F[b]);
    rows += line;
  }
  io::write_rank_blocks(comm_, bridges, "theta_deg,V,F\n", rows);
  rows.clear();
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    std::snprintf(line, sizeof line, "%.6g,%.6g,%.6g,%.6g,%.6g\n", g.centre[i].z, rep.S[i],
                  rep.psi[i], rep.sigma_cap_mean[i], rep.sigma_air_mean[i]);
    rows += line;
  }
  io::write_rank_blocks(comm_, cells, "z,S,psi,sigma_cap,sigma_air\n", rows);
  rows.clear();
  rows.shrink_to_fit();
  write_stage_frame(label, at, rep);
  pending_stages_.emplace_back(label, at);
}

namespace {

/// The arrays ParaView shows of a snapshot or stage frame, in the order of earlier versions
/// (the static ones from the geometry file).
const std::vector<std::string> kShownArrays = {
    "radius", "id",     "volume",         "void_volume",   "S",
    "psi",    "du_air", "sigma_cap_mean", "sigma_air_mean"};

/// The state file `state` drawn on the grains of `geometry` with the arrays `order`: at the
/// state file's own positions when it holds them (a coupled run's DEM positions,
/// mech_dataset::kPosition), else at the geometry file's.
io::XdmfSnapshot drawn_on(const io::XdmfSnapshot& state, const io::XdmfSnapshot& geometry,
                          const std::vector<std::string>& order, bool own_positions) {
  io::XdmfSnapshot snap = io::with_geometry(state, geometry, order);
  if (own_positions) {
    snap.position_dataset = io::mech_dataset::kPosition;
    snap.position_reference = state.h5_reference;
  }
  return snap;
}

/// Size of a file just written (rank 0's view; 0 if it cannot be read).
std::uintmax_t file_bytes(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t n = fs::file_size(path, ec);
  return ec ? 0 : n;
}

/// This process's CPU time [s] (a shared machine stretches wall times, not this).
double cpu_now() {
  return static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
}

/// "NAME: B bytes in T s (R MB/s), C s CPU" for run.log (benchmarks/snapshot_io.py reads it).
std::string write_timing(const std::string& name, std::uintmax_t bytes, double seconds,
                         double cpu) {
  char line[200];
  std::snprintf(line, sizeof line, "%s: %ju bytes in %.6f s (%.1f MB/s), %.6f s CPU", name.c_str(),
                bytes, seconds, seconds > 0.0 ? 1e-6 * static_cast<double>(bytes) / seconds : 0.0,
                cpu);
  return line;
}

} // namespace

void RunRecorder::write_stage_frame(const std::string& label, const StepRecord& at,
                                    const transport::BridgeReport& rep) {
  StageGuard stage(log_stage("Output"));
  write_geometry_if_new(); // the cells of this step (the same as at its start)
  const std::string name = "frame_" + label + ".h5";
  const std::string path = params_.dir + "/stages/" + name;
  const std::string xmf = params_.dir + "/stages/frame_" + label + ".xmf";
  if (rank_ == 0) {
    io::manifest_add(params_.dir, "stages/" + name);
    io::manifest_add(params_.dir, "stages/frame_" + label + ".xmf");
  }
  const auto& g = flow_.graph();
  const double t0 = wall_now(), c0 = cpu_now();
  io::H5File f = io::H5File::create_atomic(comm_, path, true);
  f.write_1d("/grains/id", std::span<const std::int64_t>(g.gid.data(), g.n_owned));
  f.write_1d("/cells/S", rep.S);
  f.write_1d("/cells/psi", rep.psi, "pressure");
  f.write_1d("/cells/du_air", rep.du, "pressure");
  f.write_1d("/cells/sigma_cap_mean", rep.sigma_cap_mean, "pressure");
  f.write_1d("/cells/sigma_air_mean", rep.sigma_air_mean, "pressure");
  if (frame_positions_)
    frame_positions_(f);
  // Not a state a run continues from (no restart part): the state inside a step.
  f.write_attribute("/", "tag", "stage_" + label);
  f.write_attribute("/", io::kGeometryAttribute, "../snapshots/" + geometry_name_);
  f.write_attribute("/", "Sr", at.Sr);
  f.write_attribute("/", "time", at.time);
  io::write_provenance(
      f, io::make_provenance(comm_, {io::kStageFrameSchemaName, 1}, resolved_options_));
  const auto state = io::describe_snapshot(f, name, "",
                                           {"/grains/id", "/cells/S", "/cells/psi", "/cells/du_air",
                                            "/cells/sigma_cap_mean", "/cells/sigma_air_mean"},
                                           at.time);
  const bool current_positions = f.exists(io::mech_dataset::kPosition);
  f.commit();
  // The geometry file as seen from stages/.
  io::XdmfSnapshot geometry = geometry_xdmf_;
  const auto from_stages = [](std::string& ref) {
    if (!ref.empty())
      ref = "../snapshots/" + ref;
  };
  from_stages(geometry.h5_reference);
  from_stages(geometry.geometry_reference);
  from_stages(geometry.position_reference);
  for (io::XdmfAttribute& a : geometry.attributes)
    from_stages(a.h5_reference);
  const io::XdmfSnapshot snap = drawn_on(state, geometry, kShownArrays, current_positions);
  if (!stage_series_) {
    if (rank_ == 0)
      io::manifest_add(params_.dir, "stages/series.xmf");
    stage_series_ = std::make_unique<io::XdmfSeries>(comm_, params_.dir + "/stages/series.xmf");
  }
  stage_series_->add(snap);
  io::write_xdmf_snapshot(comm_, xmf, snap, true);
  if (rank_ == 0)
    log_line("# stage frame " +
             write_timing(name, file_bytes(path), wall_now() - t0, cpu_now() - c0));
}

void RunRecorder::write_geometry_if_new() {
  const std::shared_ptr<const geometry::CellGraph> cells = sample_.graph_ptr();
  if (!geometry_graph_.expired() && geometry_graph_.lock() == cells)
    return;
  const double t0 = wall_now(), c0 = cpu_now();
  char name[64];
  std::snprintf(name, sizeof name, "geometry_%04d.h5", n_geometries_++);
  const std::string path = params_.dir + "/snapshots/" + name;
  if (rank_ == 0)
    io::manifest_add(params_.dir, std::string("snapshots/") + name);
  io::H5File f = io::H5File::create_atomic(comm_, path, true);
  sample_.write(f); // /grains/{id,vertex,position,radius,velocity}, /cells/{...}, /faces/{...}
  const geometry::CellGraph& g = *cells;
  std::vector<double> gap(g.face_area.size());
  for (std::size_t k = 0; k < gap.size(); ++k)
    gap[k] = flow_.bridges().gap(k);
  f.write_1d("/faces/gap", gap, "length");
  if (geometry_extra_)
    geometry_extra_(f);
  f.write_attribute("/", "tessellation", n_geometries_ - 1);
  f.write_attribute("/", "time", stepper_.state().time);
  io::write_provenance(f, io::make_provenance(comm_, {"wetpack-geometry", 1}, resolved_options_));
  std::vector<std::string> fields = {"/grains/radius", "/cells/volume", "/cells/void_volume"};
  if (f.exists("/cells/sigma_eff_mean"))
    fields.push_back("/cells/sigma_eff_mean");
  geometry_xdmf_ = io::describe_snapshot(f, name, "/grains/position", fields);
  f.commit();
  geometry_graph_ = cells;
  geometry_name_ = name;
  if (rank_ == 0)
    log_line("# geometry " + write_timing(name, file_bytes(path), wall_now() - t0, cpu_now() - c0));
}

std::string RunRecorder::snapshot(const std::string& tag) {
  StageGuard stage(log_stage("Output"));
  flow_.release_scratch(); // its room holds this snapshot's report and checkpoint
  write_geometry_if_new();
  char name[64];
  std::snprintf(name, sizeof name, "state_%04d.h5", n_snapshots_++);
  const std::string path = params_.dir + "/snapshots/" + name;
  if (rank_ == 0) {
    io::manifest_add(params_.dir, std::string("snapshots/") + name);
    io::manifest_add(params_.dir,
                     "snapshots/" + std::string(name).replace(std::strlen(name) - 3, 3, ".xmf"));
  }
  const transport::BridgeReport rep = transport::bridge_report(flow_);
  // Everything is gathered before the file is opened (the timing line is the writing's).
  const io::Checkpoint checkpoint =
      make_checkpoint(comm_, sample_, flow_, stepper_, controller_, {steps_, n_snapshots_, path_});
  {
    // /bridges/F and A are rows of the restart part's bridges: the same faces, in the same order.
    std::size_t row = 0;
    bool same = true;
    const io::CheckpointFaces& d = checkpoint.faces;
    for (std::size_t k = 0; k < d.i.size(); ++k)
      if (d.i[k] < d.j[k])
        same = same && row < rep.i.size() && rep.i[row] == d.i[k] && rep.j[row++] == d.j[k];
    same = same && row == rep.i.size();
    const std::string f = collective_failure(comm_, same,
                                             "the bridge report is not in the order "
                                             "of the committed bridges");
    if (!f.empty())
      throw RunError(path + ": " + f);
  }
  const io::Provenance provenance = io::make_provenance(
      comm_, {io::kStateSchemaName, io::kStateSchemaVersion}, resolved_options_);
  const double t0 = wall_now(), c0 = cpu_now();
  io::H5File f = io::H5File::create_atomic(comm_, path, true);
  f.write_1d("/cells/S", rep.S);
  f.write_1d("/cells/psi", rep.psi, "pressure");
  f.write_1d("/cells/du_air", rep.du, "pressure");
  f.write_2d("/cells/sigma_cap", rep.sigma_cap, 9, "pressure");
  // σ_air is isotropic, (du_air V_cell / V_cell) I (water/stress.hpp): its tensor is not stored.
  f.write_1d("/cells/sigma_cap_mean", rep.sigma_cap_mean, "pressure");
  f.write_1d("/cells/sigma_air_mean", rep.sigma_air_mean, "pressure");
  if (snapshot_extra_)
    snapshot_extra_(f);
  // Per bridge: the grains, angle and volume are the restart part's rows (/bridges/{i,j,theta,V},
  // io/checkpoint.hpp), in the report's order; the gap is the geometry's /faces/gap.
  f.write_1d("/bridges/F", rep.F, "force");
  f.write_1d("/bridges/A", rep.A, "length^2");
  const auto& st = stepper_.state();
  f.write_attribute("/", "tag", tag);
  f.write_attribute("/", io::kGeometryAttribute, geometry_name_);
  io::write_checkpoint(f, checkpoint);
  io::write_provenance(f, provenance);
  std::vector<std::string> fields = {
      "/grains/id",           "/cells/S", "/cells/psi", "/cells/du_air", "/cells/sigma_cap_mean",
      "/cells/sigma_air_mean"};
  if (f.exists("/cells/sigma_eff_mean"))
    fields.push_back("/cells/sigma_eff_mean");
  const auto state = io::describe_snapshot(f, name, "", fields, st.time);
  // Moving grains (coupled mechanics): the DEM's current positions of this state, not the
  // cells' of the last tessellation, are what ParaView draws.
  const bool current_positions = f.exists(io::mech_dataset::kPosition);
  f.commit();
  const double seconds = wall_now() - t0, cpu = cpu_now() - c0;
  // The shown arrays and, where the state or the geometry file holds it, the contact stress.
  std::vector<std::string> order = kShownArrays;
  for (const io::XdmfSnapshot* d : {&state, static_cast<const io::XdmfSnapshot*>(&geometry_xdmf_)})
    for (const io::XdmfAttribute& a : d->attributes)
      if (a.name == "sigma_eff_mean" && order.back() != a.name)
        order.push_back(a.name);
  const io::XdmfSnapshot snap = drawn_on(state, geometry_xdmf_, order, current_positions);
  series_->add(snap);
  io::write_xdmf_snapshot(comm_, path.substr(0, path.size() - 3) + ".xmf", snap, true);
  if (rank_ == 0)
    log_line("# snapshot " + write_timing(name, file_bytes(path), seconds, cpu) + " " + tag);
  return path;
}

void RunRecorder::finish(const std::string& stop_reason) {
  snapshot("end");
  progress(last_, true);
  const auto s = flow_.sample_state();
  const auto st = flow_.bridge_statistics();
  const double share = st.bridge_steps ? static_cast<double>(st.outside_calibration) /
                                             static_cast<double>(st.bridge_steps)
                                       : 0.0;
  const auto pc = flow_.precheck_counts();
  char line[640];
  std::snprintf(
      line, sizeof line,
      "# end: %s after %lld steps (%lld failed solves), t = %.6g, Sr = %.6f; bridges %lld; "
      "bridge-steps %lld, outside the Soulie calibration %.1f %%, toroidal-area fallbacks %lld; "
      "pre-check: %lld Newton updates scaled to the fraction-to-boundary, %lld cells chopped at "
      "S_rc, %lld steps solved again without the chop; wall %.1f s",
      stop_reason.c_str(), static_cast<long long>(stepper_.state().steps),
      static_cast<long long>(stepper_.state().failures), stepper_.state().time, s.saturation,
      static_cast<long long>(s.bridges), static_cast<long long>(st.bridge_steps), 100.0 * share,
      static_cast<long long>(st.area_fallbacks), pc.scaled_updates, pc.chopped_cells,
      pc.unchopped_retries, wall_now() - wall_start_);
  log_line(line);
  RunSummaryInfo info{stop_reason,
                      resolved_options_,
                      stepper_.state().failures,
                      wall_now() - wall_start_,
                      stage_clock_.elapsed(comm_),
                      sample_.summary().n_grains,
                      sample_.summary().porosity_cells,
                      sample_.summary().mean_diameter};
  info.precheck_scaled = pc.scaled_updates;
  info.precheck_chopped = pc.chopped_cells;
  info.precheck_retries = pc.unchopped_retries;
  if (!controller_.curve_records().empty())
    info.curve = &controller_.curve_records();
  write_run_summary(comm_, params_.dir, controller_.records(), info);
  if (rank_ == 0 && params_.plots) {
    const std::string script = std::string(WETPACK_SOURCE_DIR) + "/src/plot/wetpack_plot.py";
    if (fs::exists(script) && fs::exists("/usr/bin/python3")) {
      io::manifest_add(params_.dir, "loop.png");
      io::manifest_add(params_.dir, "stages.png");
      // An argument vector, never a shell: the directory name is data, whatever it holds.
      const int rc1 = run_process({"/usr/bin/python3", script, "retention", "--overwrite", "-o",
                                   params_.dir + "/loop.png", params_.dir});
      const int rc2 = run_process({"/usr/bin/python3", script, "stages", "--overwrite", "-o",
                                   params_.dir + "/stages.png", params_.dir});
      int rc3 = 0;
      if (mechanics_plot_) {
        io::manifest_add(params_.dir, "mechanics.png");
        rc3 = run_process({"/usr/bin/python3", script, "mechanics", "--overwrite", "-o",
                           params_.dir + "/mechanics.png", params_.dir});
      }
      if (rc1 != 0 || rc2 != 0 || rc3 != 0)
        log_line("# warning: plotting failed (is python3-matplotlib installed?)");
    }
  }
}

} // namespace wetpack::scene
