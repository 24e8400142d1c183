// RunRecorder: retention.csv, run.log, state snapshots (+XDMF), stage files, progress, PNGs.
#include "wetpack/scene/run_output.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <unordered_map>
#include <unordered_set>

#include "wetpack/core/error.hpp"
#include "wetpack/io/provenance.hpp"
#include "wetpack/water/stress.hpp"
#include "wetpack/water/suction.hpp"

namespace fs = std::filesystem;

namespace wetpack::scene {
namespace {

double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

const char* phase_name(int direction) { return direction > 0 ? "wetting" : "drainage"; }

std::vector<double> owned_water(transport::FlowProblem& flow) {
  const PetscScalar* a = nullptr;
  PetscInt n = 0;
  WP_PETSC(VecGetLocalSize(flow.water(), &n));
  WP_PETSC(VecGetArrayRead(flow.water(), &a));
  std::vector<double> v(a, a + n);
  WP_PETSC(VecRestoreArrayRead(flow.water(), &a));
  return v;
}

/// The active bridges of owned cell i as stress contributions (with i's shares).
void cell_stress_bridges(const transport::FlowProblem& flow, const transport::BridgeEval& be,
                         std::size_t i, std::vector<water::StressBridge>& out) {
  const auto& g = flow.graph();
  out.clear();
  for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f)
    if (flow.bridges().active(f))
      out.push_back({be.F[f], g.face_distance[f], g.face_normal[f], flow.bridges().share(f)});
}

}  // namespace

OutputParams read_output_params(OptionReader& opts, const std::string& default_dir) {
  OutputParams p;
  opts.section("Output");
  p.dir = opts.text("output_dir", default_dir, "directory of the run's files");
  p.overwrite = opts.flag("overwrite", false, "replace an existing wetpack output directory");
  p.snapshot_every = static_cast<int>(opts.integer("output_snapshot_every", 0,
                                      "also write a state snapshot every N steps (0: turning points and end)"));
  p.stages = opts.reals("output_stages", {0.3, 0.5, 0.7}, "",
                        "S_r at which per-cell and per-bridge stage files are written");
  p.plots = opts.flag("output_plots", true, "make PNG figures at the end (python3-matplotlib)");
  p.quiet = opts.flag("quiet", false, "no progress line");
  if (p.dir.empty()) throw InputError("option -output_dir must not be empty");
  if (p.snapshot_every < 0) throw InputError("option -output_snapshot_every must be non-negative");
  for (double s : p.stages)
    if (!(s > 0 && s < 1)) throw InputError("option -output_stages: values must lie in (0, 1)");
  return p;
}

void prepare_output_dir(MPI_Comm comm, const std::string& dir, bool overwrite) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::string problem;
  if (rank == 0) {
    std::error_code ec;
    if (fs::exists(dir)) {
      const bool ours = fs::exists(fs::path(dir) / "run.log") || fs::exists(fs::path(dir) / "scene.log");
      if (!overwrite)
        problem = "output directory " + dir + " exists; pass -overwrite to replace it or choose -output_dir";
      else if (!ours && !fs::is_empty(dir, ec))
        problem = "output directory " + dir + " is not a wetpack output directory; refusing to empty it";
      else
        fs::remove_all(dir, ec);
    }
    if (problem.empty()) {
      fs::create_directories(fs::path(dir) / "snapshots", ec);
      fs::create_directories(fs::path(dir) / "stages", ec);
      if (ec) problem = "cannot create output directory " + dir + ": " + ec.message();
      else std::ofstream(fs::path(dir) / "run.log") << "# wetpack output directory (run starting)\n";
    }
  }
  require_collective(comm, rank != 0 || problem.empty(), problem);
}

RunRecorder::RunRecorder(MPI_Comm comm, const OutputParams& params, const std::string& resolved,
                         const Sample& sample, transport::FlowProblem& flow,
                         transport::TimeStepper& stepper, ScanController& controller, double gamma)
    : comm_(comm), params_(params), resolved_options_(resolved), sample_(sample), flow_(flow),
      stepper_(stepper), controller_(controller), gamma_(gamma) {
  MPI_Comm_rank(comm, &rank_);
  wall_start_ = wall_now();
  csv_ = io::CsvWriter::open_on_rank0(
      comm, params.dir + "/retention.csv",
      {"time", "phase", "cycle", "Sr", "psi", "psi_bar", "Theta", "water_volume",
       "inflow_cumulative", "dt", "snes_its", "ksp_its"});
  stage_index_ = io::CsvWriter::open_on_rank0(comm, params.dir + "/stages/index.csv",
                                              {"label", "phase", "cycle", "Sr", "psi_bar", "time"});
  series_ = std::make_unique<io::XdmfSeries>(comm, params.dir + "/snapshots/series.xmf");
  if (rank_ == 0) {
    std::ofstream log(params.dir + "/run.log");
    log << "# wetpack " << WETPACK_VERSION << " (" << WETPACK_GIT_COMMIT << ")\n# resolved options\n"
        << resolved;
    const auto& s = sample.summary();
    log << "# sample: " << s.n_grains << " grains (" << s.origin << "), porosity " << s.porosity_nominal
        << " (cells " << s.porosity_cells << "), coordination " << s.coordination << ", "
        << s.n_faces << " faces\n";
  }
}

void RunRecorder::log_line(const std::string& line) {
  if (rank_ != 0) return;
  std::ofstream log(params_.dir + "/run.log", std::ios::app);
  log << line << '\n';
}

void RunRecorder::progress(const StepRecord& r, bool force) {
  if (params_.quiet || rank_ != 0) return;
  const double now = wall_now();
  if (!force && now - last_progress_ < params_.progress_seconds) return;
  last_progress_ = now;
  const double elapsed = now - wall_start_;
  char eta[32] = "";
  if (total_path_ > 0.0 && path_ > 1e-3 * total_path_)
    std::snprintf(eta, sizeof eta, "  ~%.0fs left", elapsed * std::max(total_path_ / path_ - 1.0, 0.0));
  std::printf("[%s c%d] t %-9.4g Sr %.4f psi_bar %-8.4g step %-6lld dt %-8.3g newton %d  %.0fs%s\n",
              phase_name(r.direction), r.cycle, r.time, r.Sr, r.psi_bar,
              static_cast<long long>(stepper_.state().steps), r.dt, r.snes_its, elapsed, eta);
  std::fflush(stdout);
}

void RunRecorder::on_step(const StepRecord& r) {
  // Only rank 0 writes the table: a failed write (full disk) is agreed on, so every rank stops.
  std::string failure;
  if (csv_) try {
      csv_->write_row({r.time, std::string(phase_name(r.direction)), std::int64_t{r.cycle}, r.Sr, r.psi,
                       r.psi_bar, r.Theta, r.water, r.inflow_cumulative, r.dt, std::int64_t{r.snes_its},
                       std::int64_t{r.ksp_its}});
    } catch (const OutputError& e) {
      failure = e.what();
    }
  if (const std::string f = collective_failure(comm_, failure.empty(), failure); !f.empty()) throw OutputError(f);
  // Stage files when S_r crosses a requested value.
  if (steps_ > 0)
    for (std::size_t k = 0; k < params_.stages.size(); ++k) {
      const double s = params_.stages[k];
      if ((last_.Sr - s) * (r.Sr - s) <= 0.0 && last_.Sr != r.Sr && last_.cycle == r.cycle &&
          last_.direction == r.direction)
        write_stage(r, s);
    }
  if (steps_ > 0) path_ += std::abs(r.Sr - last_.Sr);
  ++steps_;
  last_ = r;
  if (steps_ == 2) {
    const auto st = flow_.bridge_statistics();
    if (st.outside_calibration > 0 && rank_ == 0)
      std::fprintf(stderr,
                   "wetpack: warning: %.0f %% of the bridges lie outside the range Soulie's force was "
                   "fitted on (v <= 0.05, theta <= 50 deg); the share over the run is in run.log\n",
                   100.0 * static_cast<double>(st.outside_calibration) / static_cast<double>(st.bridge_steps));
  }
  if (params_.snapshot_every > 0 && steps_ % params_.snapshot_every == 0) snapshot("step");
  progress(r, false);
}

void RunRecorder::on_turn(const StepRecord& r) {
  snapshot(std::string("turn_") + phase_name(r.direction));
  progress(r, true);
}

void RunRecorder::write_stage(const StepRecord& r, double S_stage) {
  char label[96];
  std::snprintf(label, sizeof label, "%s_c%d_S%.2f", phase_name(r.direction), r.cycle, S_stage);
  std::vector<double> S, psi, du;
  flow_.cell_fields(S, psi, du);
  const auto& g = flow_.graph();
  const auto& be = flow_.committed_bridges();
  const auto& net = flow_.bridges();
  // Gathered to rank 0 one rank at a time through the file (small per-rank pieces).
  int size = 1;
  MPI_Comm_size(comm_, &size);
  const std::string cells = params_.dir + "/stages/cells_" + label + ".csv";
  const std::string bridges = params_.dir + "/stages/bridges_" + label + ".csv";
  for (int turn = 0; turn < size; ++turn) {
    if (turn == rank_) {
      std::FILE* fc = std::fopen(cells.c_str(), turn == 0 ? "w" : "a");
      std::FILE* fb = std::fopen(bridges.c_str(), turn == 0 ? "w" : "a");
      if (fc && fb) {
        if (turn == 0) {
          std::fprintf(fc, "z,S,psi,sigma_cap,sigma_air\n");
          std::fprintf(fb, "theta_deg,V,F\n");
        }
        std::vector<water::StressBridge> sb;
        for (std::size_t i = 0; i < g.n_owned; ++i) {
          cell_stress_bridges(flow_, be, i, sb);
          for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f)
            if (net.active(f) && g.gid[i] < g.gid[g.face_cell[f]])
              std::fprintf(fb, "%.6g,%.6g,%.6g\n", water::rad_to_deg(be.theta[f]), be.V[f], be.F[f]);
          const double cap = water::mean_stress(water::capillary_stress(g.volume[i], sb));
          const double air = water::mean_stress(water::air_stress(du[i] * g.volume[i], g.volume[i]));
          std::fprintf(fc, "%.6g,%.6g,%.6g,%.6g,%.6g\n", g.centre[i].z, S[i], psi[i], cap, air);
        }
      }
      if (fc) std::fclose(fc);
      if (fb) std::fclose(fb);
    }
    MPI_Barrier(comm_);
  }
  if (stage_index_)
    stage_index_->write_row({std::string(label), std::string(phase_name(r.direction)),
                             std::int64_t{r.cycle}, r.Sr, r.psi_bar, r.time});
}

std::string RunRecorder::snapshot(const std::string& tag) {
  WP_PETSC(PetscLogStagePush(log_stage("Output")));
  char name[64];
  std::snprintf(name, sizeof name, "state_%04d.h5", n_snapshots_++);
  const std::string path = params_.dir + "/snapshots/" + name;
  io::H5File f = io::H5File::create_atomic(comm_, path, true);
  sample_.write(f);
  const auto& g = flow_.graph();
  const std::size_t n = g.n_owned;
  std::vector<double> S, psi, du;
  flow_.cell_fields(S, psi, du);
  const auto& be = flow_.committed_bridges();
  const auto& net = flow_.bridges();
  f.write_1d("/water/V", owned_water(flow_), "length^3");
  f.write_1d("/cells/S", S);
  f.write_1d("/cells/psi", psi, "pressure");
  f.write_1d("/cells/du_air", du, "pressure");
  std::vector<double> cap9(9 * n), air9(9 * n), cap_mean(n), air_mean(n);
  std::vector<std::int64_t> bi, bj;
  std::vector<double> bgap, bV, bth, bF, bA;
  std::vector<water::StressBridge> sb;
  for (std::size_t i = 0; i < n; ++i) {
    cell_stress_bridges(flow_, be, i, sb);
    for (int k = g.face_begin[i]; k < g.face_begin[i + 1]; ++k) {
      if (net.active(k) && g.gid[i] < g.gid[g.face_cell[k]]) {
        bi.push_back(g.gid[i]);
        bj.push_back(g.gid[g.face_cell[k]]);
        bgap.push_back(net.gap(k));
        bV.push_back(be.V[k]);
        bth.push_back(be.theta[k]);
        bF.push_back(be.F[k]);
        bA.push_back(be.A[k]);
      }
    }
    const Tensor3 c = water::capillary_stress(g.volume[i], sb);
    const Tensor3 a = water::air_stress(du[i] * g.volume[i], g.volume[i]);
    std::copy(c.begin(), c.end(), cap9.begin() + 9 * i);
    std::copy(a.begin(), a.end(), air9.begin() + 9 * i);
    cap_mean[i] = water::mean_stress(c);
    air_mean[i] = water::mean_stress(a);
  }
  f.write_2d("/cells/sigma_cap", cap9, 9, "pressure");
  f.write_2d("/cells/sigma_air", air9, 9, "pressure");
  f.write_1d("/cells/sigma_cap_mean", cap_mean, "pressure");
  f.write_1d("/cells/sigma_air_mean", air_mean, "pressure");
  f.write_1d("/bridges/i", bi);
  f.write_1d("/bridges/j", bj);
  f.write_1d("/bridges/gap", bgap, "length");
  f.write_1d("/bridges/V", bV, "length^3");
  f.write_1d("/bridges/theta", bth, "rad");
  f.write_1d("/bridges/F", bF, "force");
  f.write_1d("/bridges/A", bA, "length^2");
  const auto& st = stepper_.state();
  const auto& cs = controller_.state();
  f.write_attribute("/", "tag", tag);
  f.write_attribute("/", "time", st.time);
  f.write_attribute("/", "dt", st.dt);
  f.write_attribute("/", "steps", static_cast<std::int64_t>(st.steps));
  f.write_attribute("/", "failures", static_cast<std::int64_t>(st.failures));
  f.write_attribute("/", "direction", static_cast<std::int64_t>(cs.direction));
  f.write_attribute("/", "cycle", static_cast<std::int64_t>(cs.cycle));
  f.write_attribute("/", "water_initial", cs.water_initial);
  f.write_attribute("/", "inflow_cumulative", flow_.inflow_cumulative());
  f.write_attribute("/", "n_grains", static_cast<std::int64_t>(g.n_global));
  io::write_provenance(f, io::make_provenance(comm_, {"wetpack-state", kStateSchemaVersion}, resolved_options_));
  const auto snap = io::describe_snapshot(
      f, name, "/grains/position",
      {"/grains/radius", "/grains/id", "/cells/volume", "/cells/void_volume", "/cells/S", "/cells/psi",
       "/cells/du_air", "/cells/sigma_cap_mean", "/cells/sigma_air_mean"},
      st.time);
  f.commit();
  series_->add(snap);
  io::write_xdmf_snapshot(comm_, path.substr(0, path.size() - 3) + ".xmf", snap, true);
  WP_PETSC(PetscLogStagePop());
  return path;
}

void RunRecorder::finish(const std::string& stop_reason) {
  snapshot("end");
  progress(last_, true);
  const auto s = flow_.sample_state();
  const auto st = flow_.bridge_statistics();
  const double share = st.bridge_steps ? static_cast<double>(st.outside_calibration) / static_cast<double>(st.bridge_steps) : 0.0;
  char line[512];
  std::snprintf(line, sizeof line,
                "# end: %s after %lld steps (%lld failed solves), t = %.6g, Sr = %.6f; bridges %lld; "
                "bridge-steps %lld, outside the Soulie calibration %.1f %%, toroidal-area fallbacks %lld; wall %.1f s",
                stop_reason.c_str(), static_cast<long long>(stepper_.state().steps),
                static_cast<long long>(stepper_.state().failures), stepper_.state().time, s.saturation,
                static_cast<long long>(s.bridges), static_cast<long long>(st.bridge_steps), 100.0 * share,
                static_cast<long long>(st.area_fallbacks), wall_now() - wall_start_);
  log_line(line);
  if (rank_ == 0 && params_.plots) {
    const std::string script = std::string(WETPACK_SOURCE_DIR) + "/src/plot/wetpack_plot.py";
    if (fs::exists(script) && fs::exists("/usr/bin/python3")) {
      const std::string quiet = " >/dev/null 2>&1";
      const std::string d = "'" + params_.dir + "'";
      int rc1 = std::system(("/usr/bin/python3 '" + script + "' retention --overwrite -o " + d +
                             "/loop.png " + d + quiet).c_str());
      int rc2 = std::system(("/usr/bin/python3 '" + script + "' stages --overwrite -o " + d +
                             "/stages.png " + d + quiet).c_str());
      if (rc1 != 0 || rc2 != 0) log_line("# warning: plotting failed (is python3-matplotlib installed?)");
    }
  }
}

void load_state(MPI_Comm comm, const std::string& path, transport::FlowProblem& flow,
                transport::TimeStepper& stepper, ScanController& controller) {
  io::H5File f = io::H5File::open_read(comm, path);
  io::require_schema(f, "wetpack-state", kStateSchemaVersion, path);
  const auto& g = flow.graph();
  if (f.read_int_attribute("/", "n_grains") != g.n_global)
    throw InputError(path + ": holds " + std::to_string(f.read_int_attribute("/", "n_grains")) +
                     " grains but the sample has " + std::to_string(g.n_global));
  std::unordered_map<std::int64_t, std::size_t> owned;
  for (std::size_t i = 0; i < g.n_owned; ++i) owned[g.gid[i]] = i;
  std::vector<double> V(g.n_owned, -1.0);
  const std::int64_t n = f.row_count("/grains/id"), block = 1 << 16;
  for (std::int64_t b = 0; b < n; b += block) {
    const std::int64_t e = std::min(n, b + block);
    const auto id = f.read_rows<std::int64_t>("/grains/id", b, e);
    const auto w = f.read_rows<double>("/water/V", b, e);
    for (std::size_t k = 0; k < id.size(); ++k)
      if (auto it = owned.find(id[k]); it != owned.end()) V[it->second] = w[k];
  }
  const bool complete = std::none_of(V.begin(), V.end(), [](double v) { return v < 0; });
  require_collective(comm, complete, path + ": the state does not cover this sample's grains");
  std::vector<transport::BridgeRecord> records;
  const std::int64_t nb = f.row_count("/bridges/i");
  for (std::int64_t b = 0; b < nb; b += block) {
    const std::int64_t e = std::min(nb, b + block);
    const auto bi = f.read_rows<std::int64_t>("/bridges/i", b, e);
    const auto bj = f.read_rows<std::int64_t>("/bridges/j", b, e);
    const auto th = f.read_rows<double>("/bridges/theta", b, e);
    for (std::size_t k = 0; k < bi.size(); ++k)
      if (owned.count(bi[k]) || owned.count(bj[k]))
        records.push_back({std::min(bi[k], bj[k]), std::max(bi[k], bj[k]), th[k]});
  }
  flow.bridges().restore(records);
  flow.set_water(V, false);
  flow.set_inflow_cumulative(f.read_double_attribute("/", "inflow_cumulative"));
  transport::StepperState st;
  st.time = f.read_double_attribute("/", "time");
  st.dt = f.read_double_attribute("/", "dt");
  st.steps = f.read_int_attribute("/", "steps");
  st.failures = f.read_int_attribute("/", "failures");
  stepper.set_state(st);
  ControllerState cs;
  cs.direction = static_cast<int>(f.read_int_attribute("/", "direction"));
  cs.cycle = static_cast<int>(f.read_int_attribute("/", "cycle"));
  cs.water_initial = f.read_double_attribute("/", "water_initial");
  controller.set_state(cs);
}

}  // namespace wetpack::scene
