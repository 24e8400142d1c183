// The wetpack application: every option is read and validated first; then the sample is set
// up once and each run of the scene (scanning window × contact-angle pair) is carried out in
// its own output directory.
#include "wetpack/scene/application.hpp"

#include <petscsnes.h>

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

} // namespace

int run_application(MPI_Comm comm) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  // 1. Every option is read and validated; nothing is created before step 4.
  install_stop_handlers(); // after PetscInitialize: replaces PETSc's handlers for these signals
  OptionReader opts(comm);
  opts.section("Scene");
  const std::string scene = opts.choice(
      "scene", "custom",
      {"custom", "fig3a", "fig3b", "fig3c", "fig4", "fig5", "fig6", "capdem", "drying", "collapse"},
      "scene name (set by inputs/<scene>.opts; sets the default output directory)");
  const std::string mode =
      opts.choice("run", "scan", {"scan", "dry"},
                  "scan: wetting-drainage cycles; dry: packing, tessellation and snapshot only "
                  "(-flow_* options are checked as for scan, then ignored)");
  const std::string initial_state =
      opts.text("initial_state", "", "start from this state snapshot (HDF5)");
  const bool diag_sign_changes = SignChangeDiagnostic::read_option(opts);
  SampleOptions sample_opts = read_sample_options(opts);
  const water::WaterParams water_params = read_water_params(opts);
  const transport::TransportParams transport_params = transport::read_transport_params(opts);
  const ScanParams scan_params = read_scan_params(opts);
  const auto runs = scene_runs(opts, scan_params, water_params);
  const MaterialOptions materials = read_material_options(opts);
  const mech::MechParams mech_params = mech::read_mech_params(opts);
  OutputParams out = read_output_params(opts, "out/" + scene);
  if (opts.help_requested()) {
    show_solver_help(comm);
    return 0;
  }
  // 2. The flow solver reads its PETSc options now, so that every option left unread is a
  // mistake: refused here, before any file is created.
  transport::probe_flow_solver_options(comm, transport_params);
  opts.check_unknown();
  if (water::should_warn_angles(water_params))
    PetscPrintf(comm,
                "wetpack: warning: theta_max above 90 deg: the Soulie force stays attractive there "
                "although real bridges repel (MODEL.md §2)\n");
  // 3. The output directories may be written (checked only: a refused run changes nothing).
  const bool several = runs.size() > 1;
  const std::vector<std::string> inputs = {initial_state, sample_opts.packing.import_file};
  check_output_dir(comm, out.dir, out.overwrite, inputs);
  if (several)
    for (const auto& r : runs)
      check_output_dir(comm, out.dir + "/" + r.label, out.overwrite, inputs);
  if (!initial_state.empty())
    check_state_file(comm, initial_state,
                     state_expectation(sample_opts, runs, out.dir, opts.resolved()));

  // 4. The sample (its packing cache is written only once its inputs were read and valid),
  // then the output directories.
  Sample sample(comm, sample_opts);
  if (!initial_state.empty() && mech_params.mode != mech::MechMode::Frozen)
    MechanicsRun::restore_tessellation_positions(comm, initial_state, sample);
  if (!initial_state.empty())
    check_state_sample(comm, initial_state, sample.graph());
  print_summary(comm, sample.summary());
  create_output_dir(comm, out.dir);
  if (several) {
    if (rank == 0) {
      io::manifest_add(out.dir, "scene.log");
      std::ofstream(out.dir + "/scene.log") << opts.resolved();
    }
    for (const auto& r : runs) {
      if (rank == 0)
        io::manifest_add(out.dir, r.label + "/");
      create_output_dir(comm, out.dir + "/" + r.label);
    }
  }
  if (mode == "dry") {
    write_dry_outputs(comm, opts, sample, out.dir);
  } else {
    // Quasistatic runs move the grains: each run of a scene starts from the same packing.
    const bool moving = mech_params.mode != mech::MechMode::Frozen;
    const dem::Particles packing = moving ? sample.grains() : dem::Particles{};
    for (const auto& spec : runs) {
      if (moving && &spec != runs.data()) {
        sample.grains_for_motion() = packing;
        sample.tessellate();
      }
      water::WaterParams wp = water_params;
      wp.theta_min = water::deg_to_rad(spec.theta_min_deg);
      wp.theta_max = water::deg_to_rad(spec.theta_max_deg);
      ScanParams sp = scan_params;
      sp.S_min = spec.S_min;
      sp.S_max = spec.S_max;
      OutputParams op = out;
      if (several)
        op.dir = out.dir + "/" + spec.label;
      PetscPrintf(comm, "wetpack: run %s -> %s\n", spec.label.c_str(), op.dir.c_str());
      transport::FlowProblem flow(comm, sample.graph_ptr(), wp, transport_params);
      transport::TimeStepper stepper(flow, transport_params);
      ScanController controller(flow, stepper, sp, sample.summary().mean_diameter, wp.gamma);
      MechanicsRun mechanics(comm, sample, mech_params, wp);
      controller.set_accept_hook([&](double dt) { mechanics.after_accept(flow, dt); });
      controller.set_record_hook(
          [&](StepRecord& r, const transport::SampleState& s) { mechanics.annotate(r, s); });
      RecorderCounters resumed;
      if (initial_state.empty()) {
        flow.set_uniform_saturation(sp.S_initial);
      } else {
        resumed = load_state(comm, initial_state, flow, stepper, controller);
      }
      if (!initial_state.empty())
        mechanics.read_restart(initial_state);
      mechanics.settle(flow);
      if (!stepper.implicit())
        PetscPrintf(comm,
                    "wetpack: explicit scheme, dt = %g; forward-Euler stability estimate at the "
                    "start: dt < %g\n",
                    transport_params.dt_initial, flow.explicit_stability_limit());
      RunRecorder recorder(comm, op, opts.resolved(), sample, flow, stepper, controller, wp.gamma);
      recorder.set_mechanics_plot(mech_params.mode != mech::MechMode::Frozen);
      recorder.set_snapshot_extra([&](io::H5File& f) {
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
      SignChangeDiagnostic diag(comm, diag_sign_changes, op.dir);
      try {
        controller.run(
            [&](const StepRecord& r) {
              diag.on_step(flow, r.time, r.dt);
              recorder.on_step(r);
            },
            [&](const StepRecord& r) { recorder.on_turn(r); });
      } catch (const StopRequested& e) {
        PetscPrintf(comm,
                    "wetpack: %s at t = %.6g (step %lld); state saved in %s; continue with the "
                    "same options%s and "
                    "-initial_state %s -output_dir <new directory>\n",
                    e.what(), stepper.state().time, static_cast<long long>(stepper.state().steps),
                    e.snapshot.c_str(),
                    several ? (" -scene_run " + std::to_string(&spec - runs.data())).c_str() : "",
                    e.snapshot.c_str());
        return kExitStopped;
      } catch (const OutputError&) {
        throw; // a failed write (disk full): another snapshot would fail too and hide which
      } catch (const RunError& e) {
        const std::string path = recorder.snapshot("failure");
        throw RunError(std::string(e.what()) + "; state written to " + path);
      }
      recorder.log_line("# " + mechanics.summary());
      PetscPrintf(comm, "wetpack: %s\n", mechanics.summary().c_str());
      recorder.finish(controller.stop_reason());
      for (const auto& line : write_material_tables(comm, op.dir, controller.records(), materials,
                                                    sample.summary().porosity_cells))
        PetscPrintf(comm, "wetpack: %s\n", line.c_str() + 2);
    }
    if (several && rank == 0 && out.plots)
      plot_scene(out.dir, runs);
  }
  // Options that nothing used fail the run (a safety net: check_unknown refused them earlier).
  return report_unused_options(comm) > 0 ? 2 : 0;
}

} // namespace wetpack::scene
