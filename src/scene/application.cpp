// The wetpack application: every option is read and validated first; then the sample is set
// up once and each run of the scene (scanning window × contact-angle pair) is carried out in
// its own output directory.
#include "wetpack/scene/application.hpp"

#include <petscsnes.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "wetpack/core/error.hpp"
#include "wetpack/core/format.hpp"
#include "wetpack/core/options.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/core/process.hpp"
#include "wetpack/core/stop_signal.hpp"
#include "wetpack/io/output_manifest.hpp"
#include "wetpack/io/provenance.hpp"
#include "wetpack/mech/mech_params.hpp"
#include "wetpack/scene/material_output.hpp"
#include "wetpack/scene/mechanics_run.hpp"
#include "wetpack/scene/run_output.hpp"
#include "wetpack/scene/sample.hpp"
#include "wetpack/scene/scan_controller.hpp"
#include "wetpack/scene/sign_change_diagnostic.hpp"
#include "wetpack/scene/state_check.hpp"
#include "wetpack/scene/water_options.hpp"
#include "wetpack/transport/flow_problem.hpp"
#include "wetpack/transport/nonlinear_solver.hpp"
#include "wetpack/transport/solver_probe.hpp"
#include "wetpack/transport/time_stepper.hpp"

namespace wetpack::scene {
namespace {

struct RunSpec {
  std::string label;
  double S_min, S_max, theta_min_deg, theta_max_deg;
};

/// Runs of the scene: the product of the windows and angle pairs given (each a flat list of
/// pairs), or the single window / angle pair of the -scan_ and -water_ options.
std::vector<RunSpec> scene_runs(OptionReader& opts, const ScanParams& scan,
                                const water::WaterParams& wp) {
  opts.section("Scene");
  const auto windows =
      opts.reals("scene_windows", {}, "", "scanning windows as pairs Smin,Smax,... (one run each)",
                 Range::open_unit());
  const auto angles =
      opts.reals("scene_angles", {}, "deg", "contact-angle pairs thmin,thmax,... (one run each)",
                 Range{0.0, 180.0, false, true});
  const auto pick =
      opts.integer("scene_run", -1, "run only this one of the scene's runs (0-based; -1 all)",
                   IntRange{-1, 1000000});
  const bool zip = opts.flag(
      "scene_zip", false,
      "pair the k-th window with the k-th angle pair (one run each) instead of running every "
      "combination");
  if (windows.size() % 2 || angles.size() % 2)
    throw InputError(std::string("option ") +
                     (windows.size() % 2 ? "-scene_windows" : "-scene_angles") +
                     " needs pairs of values");
  if (zip && windows.size() != angles.size())
    throw InputError("option -scene_zip: -scene_windows has " + std::to_string(windows.size() / 2) +
                     " windows but -scene_angles has " + std::to_string(angles.size() / 2) +
                     " angle pairs");
  std::vector<std::pair<double, double>> w, a;
  for (std::size_t k = 0; k < windows.size(); k += 2) {
    if (!(windows[k] > 0 && windows[k + 1] < 1 && windows[k] < windows[k + 1]))
      throw InputError("option -scene_windows: window " + format_g(windows[k]) + "-" +
                       format_g(windows[k + 1]) + " must satisfy 0 < Smin < Smax < 1");
    if (!(scan.S_initial >= windows[k] && scan.S_initial <= windows[k + 1]))
      throw InputError("option -scene_windows: the initial saturation " + format_g(scan.S_initial) +
                       " lies outside the window " + format_g(windows[k]) + "-" +
                       format_g(windows[k + 1]));
    w.emplace_back(windows[k], windows[k + 1]);
  }
  for (std::size_t k = 0; k < angles.size(); k += 2) {
    if (!(angles[k] >= 0 && angles[k + 1] < 180 && angles[k] <= angles[k + 1]))
      throw InputError("option -scene_angles: pair " + format_g(angles[k]) + "-" +
                       format_g(angles[k + 1]) + " must satisfy 0 <= thmin <= thmax < 180 deg");
    a.emplace_back(angles[k], angles[k + 1]);
  }
  if (w.empty())
    w.emplace_back(scan.S_min, scan.S_max);
  if (a.empty())
    a.emplace_back(water::rad_to_deg(wp.theta_min), water::rad_to_deg(wp.theta_max));
  std::vector<RunSpec> runs;
  auto add_run = [&runs](std::pair<double, double> win, std::pair<double, double> ang) {
    char label[96];
    std::snprintf(label, sizeof label, "w%g-%g_t%g-%g", win.first, win.second, ang.first,
                  ang.second);
    runs.push_back({label, win.first, win.second, ang.first, ang.second});
  };
  if (zip)
    for (std::size_t k = 0; k < w.size(); ++k)
      add_run(w[k], a[k]);
  else
    for (const auto& win : w)
      for (const auto& ang : a)
        add_run(win, ang);
  if (pick >= static_cast<PetscInt>(runs.size()))
    throw InputError("option -scene_run " + std::to_string(pick) + ": the scene has only " +
                     std::to_string(runs.size()) + " runs");
  if (pick >= 0)
    runs = {runs[static_cast<std::size_t>(pick)]};
  return runs;
}

void print_summary(MPI_Comm comm, const SampleSummary& s) {
  const std::string origin =
      s.tiles > 1 ? s.origin + ", " + std::to_string(s.tiles) + " tiled copies" : s.origin;
  PetscPrintf(comm,
              "wetpack: sample of %lld grains (%s): porosity %.4f (cells %.4f), coordination %.2f, "
              "%lld faces; packing %.1f s, tessellation %.2f s\n",
              static_cast<long long>(s.n_grains), origin.c_str(), s.porosity_nominal,
              s.porosity_cells, s.coordination, static_cast<long long>(s.n_faces),
              s.seconds_packing, s.seconds_tessellation);
  PetscPrintf(comm, "wetpack: decomposition: rank grid %s, tessellation ghost halo %.3f\n",
              s.rank_grid.c_str(), s.tess_halo);
  if (s.dem_steps > 0)
    PetscPrintf(comm, "wetpack: packing protocol: %lld DEM steps, %d quenches\n",
                static_cast<long long>(s.dem_steps), s.quenches);
}

/// With -help, lets PETSc list the options of the flow solver (prefix flow_) too.
void show_solver_help(MPI_Comm comm) {
  SnesHandle snes;
  WP_PETSC(SNESCreate(comm, snes.out()));
  WP_PETSC(SNESSetOptionsPrefix(snes, "flow_"));
  WP_PETSC(SNESSetFromOptions(snes));
}

/// Writes what -run dry produces: the sample as HDF5 + XDMF and the resolved options.
void write_dry_outputs(MPI_Comm comm, const OptionReader& opts, const Sample& sample,
                       const std::string& dir) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  if (rank == 0)
    for (const char* f : {"sample.h5", "sample.xmf", "run.log"})
      io::manifest_add(dir, f);
  io::H5File f = io::H5File::create_atomic(comm, dir + "/sample.h5", true);
  sample.write(f);
  io::write_provenance(f, io::make_provenance(comm, {"wetpack-sample", 1}, opts.resolved()));
  const auto snap = io::describe_snapshot(
      f, "sample.h5", "/grains/position",
      {"/grains/radius", "/grains/id", "/cells/volume", "/cells/void_volume"});
  f.commit();
  io::write_xdmf_snapshot(comm, dir + "/sample.xmf", snap, true);
  if (rank == 0)
    std::ofstream(dir + "/run.log") << opts.resolved();
}

/// The combined loops.png of a multi-run scene (rank 0; the script is started without a shell).
void plot_scene(const std::string& dir, const std::vector<RunSpec>& runs) {
  const std::string script = std::string(WETPACK_SOURCE_DIR) + "/src/plot/wetpack_plot.py";
  if (!std::filesystem::exists(script))
    return;
  io::manifest_add(dir, "loops.png");
  std::vector<std::string> argv = {"/usr/bin/python3", script, "retention",
                                   "--overwrite",      "-o",   dir + "/loops.png"};
  for (const auto& r : runs)
    argv.insert(argv.end(), {"--label", r.label});
  for (const auto& r : runs)
    argv.push_back(dir + "/" + r.label);
  if (run_process(argv) != 0)
    std::fprintf(stderr, "wetpack: warning: the scene plot failed (python3-matplotlib?)\n");
}

/// What an -initial_state file must match, from the options alone (before any packing work).
StateExpectation state_expectation(const SampleOptions& o, const std::vector<RunSpec>& runs,
                                   const std::string& dir, const std::string& resolved) {
  const bool imported = !o.packing.import_file.empty();
  StateExpectation e{imported ? "" : o.options_key,
                     imported ? -1 : o.packing.n_grains * o.tiles.count(),
                     1e300,
                     -1e300,
                     dir,
                     resolved};
  for (const auto& r : runs) {
    e.theta_min = std::min(e.theta_min, water::deg_to_rad(r.theta_min_deg));
    e.theta_max = std::max(e.theta_max, water::deg_to_rad(r.theta_max_deg));
  }
  return e;
}

/// Everything the options say, read and validated before any work (step 1).
struct AppConfig {
  std::string scene, mode, initial_state;
  bool diag_sign_changes = false;
  SampleOptions sample;
  water::WaterParams water;
  transport::TransportParams transport;
  ScanParams scan;
  std::vector<RunSpec> runs;
  MaterialOptions materials;
  mech::MechParams mech;
  OutputParams out;
  bool several() const { return runs.size() > 1; }
  bool moving() const { return mech.mode != mech::MechMode::Frozen; }
};

AppConfig read_config(OptionReader& opts) {
  AppConfig c;
  opts.section("Scene");
  c.scene = opts.choice(
      "scene", "custom",
      {"custom", "fig3a", "fig3b", "fig3c", "fig4", "fig5", "fig6", "capdem", "drying", "collapse"},
      "scene name (set by inputs/<scene>.opts; sets the default output directory)");
  c.mode =
      opts.choice("run", "scan", {"scan", "dry"},
                  "scan: wetting-drainage cycles; dry: packing, tessellation and snapshot only "
                  "(-flow_* options are checked as for scan, then ignored)");
  c.initial_state = opts.text("initial_state", "", "start from this state snapshot (HDF5)");
  c.diag_sign_changes = SignChangeDiagnostic::read_option(opts);
  c.sample = read_sample_options(opts);
  c.water = read_water_params(opts);
  c.transport = transport::read_transport_params(opts);
  if (int size = 1;
      c.transport.limits.literal && (MPI_Comm_size(PETSC_COMM_WORLD, &size), size > 1))
    throw InputError("option -transport_limit_literal: one rank only (the pass takes the pairs "
                     "one after another, each reading what the last one left)");
  c.scan = read_scan_params(opts);
  c.runs = scene_runs(opts, c.scan, c.water);
  c.materials = read_material_options(opts);
  c.mech = mech::read_mech_params(opts);
  if (c.mech.overfill_keep && !c.transport.limits.literal)
    throw InputError("option -mech_overfill keep: needs -transport_limit_literal (its pass takes "
                     "water back from an overfilled cell; the other schemes need every S_i < 1)");
  // Moving grains change the gaps, and re-tessellations carry bridges onto new faces, so a
  // face may come to hold a bridge: J then keeps every face.
  if (c.transport.jacobian_pattern == "auto")
    c.transport.jacobian_pattern = c.moving() ? "all" : "formable";
  // BDF2 reads each grain's last change V^n − V^{n−1}, which follows the grain through a
  // re-tessellation and a restart; coupled runs still take backward Euler steps unless asked
  // (their loops were measured with it; README "Coupled mechanics").
  if (c.transport.time_scheme == "auto")
    c.transport.time_scheme = c.moving() ? "be" : "bdf2";
  // The step control: the curve inside the steps (-output_curve_dSr) carries the retention
  // curve's accuracy since the seventeenth session, but the mechanics columns (p_eff, porosity,
  // strains) exist only at the steps, and the grains relax once per step. Coupled runs keep the
  // step control they were measured with, each value unless given (README "The retention
  // curve between steps").
  if (c.moving()) {
    if (!opts.was_set("dt_target_dS"))
      opts.set_resolved_real("dt_target_dS", c.transport.target_dS = 0.1);
    if (!opts.was_set("dt_max"))
      opts.set_resolved_real("dt_max", c.transport.dt_max = std::max(
                                           {500.0, c.transport.dt_min, c.transport.dt_initial}));
    if (!opts.was_set("dt_target_dSr"))
      opts.set_resolved_real("dt_target_dSr", c.transport.target_dSr = 0.035);
  }
  c.out = read_output_params(opts, "out/" + c.scene);
  return c;
}

/// Step 3: the output directories may be written and the initial state fits (checked only: a
/// refused run changes nothing).
void check_outputs(MPI_Comm comm, const AppConfig& c, const OptionReader& opts) {
  const std::vector<std::string> inputs = {c.initial_state, c.sample.packing.import_file};
  check_output_dir(comm, c.out.dir, c.out.overwrite, inputs);
  if (c.several())
    for (const auto& r : c.runs)
      check_output_dir(comm, c.out.dir + "/" + r.label, c.out.overwrite, inputs);
  if (c.initial_state.empty())
    return;
  StateExpectation e = state_expectation(c.sample, c.runs, c.out.dir, opts.resolved());
  // J's formable pattern: the file's bridges must lie on faces this run can form them on.
  if (c.transport.jacobian_pattern == "formable")
    e.formable_gap = c.water.formation_gap;
  check_state_file(comm, c.initial_state, e);
}

/// Step 4b: the output directory of the scene and those of its runs.
void create_outputs(MPI_Comm comm, const AppConfig& c, const OptionReader& opts) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  create_output_dir(comm, c.out.dir);
  if (!c.several())
    return;
  if (rank == 0) {
    io::manifest_add(c.out.dir, "scene.log");
    std::ofstream(c.out.dir + "/scene.log") << opts.resolved();
  }
  for (const auto& r : c.runs) {
    if (rank == 0)
      io::manifest_add(c.out.dir, r.label + "/");
    create_output_dir(comm, c.out.dir + "/" + r.label);
  }
}

/// One run of the scene (window × angle pair `index`) on `sample`: its transport, stepper,
/// controller, mechanics and recorder, from a uniform saturation or the initial state.
/// Returns 0, or kExitStopped after a stop signal (state saved).
int run_one(MPI_Comm comm, const AppConfig& c, const OptionReader& opts, Sample& sample,
            std::size_t index) {
  const RunSpec& spec = c.runs[index];
  water::WaterParams wp = c.water;
  wp.theta_min = water::deg_to_rad(spec.theta_min_deg);
  wp.theta_max = water::deg_to_rad(spec.theta_max_deg);
  ScanParams sp = c.scan;
  sp.S_min = spec.S_min;
  sp.S_max = spec.S_max;
  OutputParams op = c.out;
  if (c.several())
    op.dir = c.out.dir + "/" + spec.label;
  PetscPrintf(comm, "wetpack: run %s -> %s\n", spec.label.c_str(), op.dir.c_str());
  transport::FlowProblem flow(comm, sample.graph_ptr(), wp, c.transport);
  transport::TimeStepper stepper(flow, c.transport);
  ScanController controller(flow, stepper, sp, sample.summary().mean_diameter, wp.gamma);
  if (c.mech.overfill_keep)
    flow.allow_overfull();
  MechanicsRun mechanics(comm, sample, c.mech, wp);
  controller.set_accept_hook([&](double dt) { mechanics.after_accept(flow, dt); });
  controller.set_record_hook(
      [&](StepRecord& r, const transport::SampleState& s) { mechanics.annotate(r, s); });
  RecorderCounters resumed;
  if (c.initial_state.empty()) {
    flow.set_uniform_saturation(sp.S_initial);
  } else {
    resumed = load_state(comm, c.initial_state, flow, stepper, controller);
    mechanics.read_restart(c.initial_state, flow);
  }
  mechanics.settle(flow);
  if (!stepper.implicit())
    PetscPrintf(comm,
                "wetpack: explicit scheme, dt = %g; forward-Euler stability estimate at the "
                "start: dt < %g\n",
                c.transport.dt_initial, flow.explicit_stability_limit());
  RunRecorder recorder(comm, op, opts.resolved(), sample, flow, stepper, controller, wp.gamma);
  recorder.set_mechanics_plot(c.moving());
  // Frozen grains: the contact stress is computed once, so it is part of the geometry file.
  const bool moving = c.moving();
  if (!moving)
    recorder.set_geometry_extra([&](io::H5File& f) { mechanics.write_cell_stress(f); });
  if (moving)
    recorder.set_frame_positions([&](io::H5File& f) { mechanics.write_positions(f); });
  recorder.set_snapshot_extra([&, moving](io::H5File& f) {
    if (moving)
      mechanics.write_cell_stress(f);
    mechanics.write_restart(f);
  });
  // Progress estimate: the saturation path of the whole scan (initial branch + loops).
  recorder.set_total_path(std::abs(sp.S_max - sp.S_initial) +
                          2.0 * (sp.S_max - sp.S_min) * sp.cycles);
  if (!controller.records().empty()) {
    StepRecord first = controller.records().back(); // the checkpoint has no mechanics columns
    mechanics.annotate(first, flow.sample_state());
    recorder.resume(resumed, first);
  }
  if (op.curve_dSr > 0.0)
    controller.set_curve_hook(op.curve_dSr, [&](const StepRecord& r) { recorder.on_curve(r); });
  if (!recorder.stages().empty())
    controller.set_stage_hook(recorder.stages(), [&](const StepRecord& at, double S_stage) {
      recorder.on_stage(at, S_stage);
    });
  SignChangeDiagnostic diag(comm, c.diag_sign_changes, op.dir);
  try {
    controller.run(
        [&](const StepRecord& r) {
          diag.on_step(flow, r.time, r.dt);
          recorder.on_step(r);
        },
        [&](const StepRecord& r) { recorder.on_turn(r); });
  } catch (const StopRequested& e) {
    const std::string pick = c.several() ? " -scene_run " + std::to_string(index) : "";
    PetscPrintf(comm,
                "wetpack: %s at t = %.6g (step %lld); state saved in %s; continue with the "
                "same options%s and -initial_state %s -output_dir <new directory>\n",
                e.what(), stepper.state().time, static_cast<long long>(stepper.state().steps),
                e.snapshot.c_str(), pick.c_str(), e.snapshot.c_str());
    return kExitStopped;
  } catch (const OutputError&) {
    throw; // a failed write (disk full): another snapshot would fail too and hide which
  } catch (const RunError& e) {
    const std::string path = recorder.snapshot("failure");
    throw RunError(std::string(e.what()) + "; state written to " + path);
  } catch (const transport::SolverCallbackError& e) {
    // Rank-local: with several ranks the others may wait inside the solve, so no collective
    // write is possible (main aborts them; the last periodic snapshot is the restart point).
    // On one rank the committed state (never the failed trial) is written as after a RunError.
    int size = 1;
    MPI_Comm_size(comm, &size);
    if (size > 1)
      throw;
    const std::string path = recorder.snapshot("failure");
    throw transport::SolverCallbackError(std::string(e.what()) + "; state written to " + path);
  }
  recorder.log_line("# " + mechanics.summary());
  PetscPrintf(comm, "wetpack: %s\n", mechanics.summary().c_str());
  if (c.transport.limits.literal) {
    char line[200];
    std::snprintf(line, sizeof line,
                  "literal limiters: %.6g of water destroyed by the boundary clamps (%.4g of "
                  "the void)",
                  flow.literal_destroyed(),
                  flow.literal_destroyed() / flow.sample_state().void_volume);
    recorder.log_line(std::string("# ") + line);
    PetscPrintf(comm, "wetpack: %s\n", line);
  }
  for (const auto& lc : controller.loop_comparisons()) {
    char line[160];
    std::snprintf(line, sizeof line, "# loop change: loop %d against loop %d %.17g (%s)", lc.cycle,
                  lc.cycle - 1, lc.change, lc.curve ? "retention_curve.csv" : "retention.csv");
    recorder.log_line(line);
  }
  recorder.finish(controller.stop_reason());
  for (const auto& line :
       write_material_tables(comm, op.dir, controller.records(), controller.curve_records(),
                             c.materials, sample.summary().porosity_cells))
    PetscPrintf(comm, "wetpack: %s\n", line.c_str() + 2);
  return 0;
}

} // namespace

int run_application(MPI_Comm comm) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  // 1. Every option is read and validated; nothing is created before step 4.
  install_stop_handlers(); // after PetscInitialize: replaces PETSc's handlers for these signals
  OptionReader opts(comm);
  const AppConfig c = read_config(opts);
  if (opts.help_requested()) {
    show_solver_help(comm);
    return 0;
  }
  // 2. The flow solver reads its PETSc options now, so that every option left unread is a
  // mistake: refused here, before any file is created.
  transport::probe_flow_solver_options(comm, c.transport);
  opts.check_unknown();
  if (water::should_warn_angles(c.water))
    PetscPrintf(comm,
                "wetpack: warning: theta_max above 90 deg: the Soulie force stays attractive there "
                "although real bridges repel (MODEL.md §2)\n");
  // 3. The output directories may be written (checked only).
  check_outputs(comm, c, opts);
  // 4. The sample (its packing cache is written only once its inputs were read and valid),
  // then the output directories. A restarted coupled run tessellates the snapshot's cells.
  Sample sample(comm, c.sample);
  if (!c.initial_state.empty() && c.moving())
    MechanicsRun::restore_tessellation_positions(comm, c.initial_state, sample);
  if (!c.initial_state.empty())
    check_state_sample(comm, c.initial_state, sample.graph());
  print_summary(comm, sample.summary());
  create_outputs(comm, c, opts);
  if (c.mode == "dry") {
    write_dry_outputs(comm, opts, sample, c.out.dir);
  } else {
    // Moving grains: each run of a scene starts from the same packing.
    const dem::Particles packing = c.moving() ? sample.grains() : dem::Particles{};
    const geometry::Box box = sample.box(); // a stress-controlled run changes it
    for (std::size_t k = 0; k < c.runs.size(); ++k) {
      if (c.moving() && k > 0) {
        sample.grains_for_motion() = packing;
        sample.decomposition().set_box(box);
        sample.set_box(box);
        sample.tessellate();
      }
      if (const int status = run_one(comm, c, opts, sample, k); status != 0)
        return status;
    }
    if (c.several() && rank == 0 && c.out.plots)
      plot_scene(c.out.dir, c.runs);
  }
  // Options that nothing used fail the run (a safety net: check_unknown refused them earlier).
  return report_unused_options(comm) > 0 ? 2 : 0;
}

} // namespace wetpack::scene
