// Outputs of one run, in one directory (written as the run goes, so a crash leaves usable
// partial results): retention.csv, run.log, HDF5 state snapshots with XDMF companions (which
// double as restartable state), per-stage CSV files for the profile/histogram figures, PNGs.
// The static geometry (grains, cells, faces) goes to snapshots/geometry_NNNN.h5, written at
// the first snapshot of each tessellation (once for frozen grains, again after every
// re-tessellation of a coupled run); each state_NNNN.h5 holds only the evolving state and
// names its geometry file (root attribute "geometry"), and its .xmf takes the positions and
// the static per-cell arrays from there.
#pragma once
#include <mpi.h>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "wetpack/core/options.hpp"
#include "wetpack/io/csv_writer.hpp"
#include "wetpack/io/xdmf.hpp"
#include "wetpack/scene/restart_state.hpp"
#include "wetpack/scene/run_summary.hpp"
#include "wetpack/scene/sample.hpp"
#include "wetpack/scene/scan_controller.hpp"
#include "wetpack/transport/bridge_report.hpp"
#include "wetpack/transport/flow_problem.hpp"
#include "wetpack/transport/time_stepper.hpp"

namespace wetpack::scene {

struct OutputParams {
  std::string dir;        ///< run directory
  bool overwrite = false; ///< replace an existing wetpack output directory
  int snapshot_every = 0; ///< also snapshot every N steps (0: turning points and end)
  std::vector<double> stages{0.3, 0.5, 0.7}; ///< S_r at which stage files are written
  bool plots = true;                         ///< make PNG figures at the end
  bool quiet = false;
  double progress_seconds = 2.0; ///< wall-clock interval of the progress line
  double snapshot_seconds = 0.0; ///< also snapshot every this many wall seconds (0: off)
  /// retention_curve.csv: the steps' rows and the sample at every multiple of this S_r
  /// inside a step (0: no file; README "The retention curve between steps")
  double curve_dSr = 0.01;
};

/// Reads -output_* options, -overwrite and -quiet.
OutputParams read_output_params(OptionReader& opts, const std::string& default_dir);

/// Checks, before any work, that `dir` may be written: absent or empty, or a wetpack output
/// directory (it has a manifest) and `overwrite` given, and clearing it would not delete a
/// file in `keep` (inputs of this run). InputError otherwise; changes nothing. Collective.
void check_output_dir(MPI_Comm comm, const std::string& dir, bool overwrite,
                      const std::vector<std::string>& keep);

/// Clears what dir's manifest lists (if it has one) and creates dir with snapshots/ and
/// stages/, listed in a new manifest. Call once every input is validated. Collective.
void create_output_dir(MPI_Comm comm, const std::string& dir);

class RunRecorder {
public:
  /// Not owned: sample, flow, stepper, controller.
  RunRecorder(MPI_Comm comm, const OutputParams& params, const std::string& resolved_options,
              const Sample& sample, transport::FlowProblem& flow, transport::TimeStepper& stepper,
              ScanController& controller, double gamma);

  void on_step(const StepRecord& r);
  /// A point of the retention curve inside a step (ScanController::set_curve_hook).
  void on_curve(const StepRecord& r);
  void on_turn(const StepRecord& r);
  /// A requested stage (-output_stages) passed inside a step, at the sample `at`
  /// (ScanController::set_stage_hook): writes its cell and bridge tables from the state there;
  /// its index row and snapshot follow with the step's record (on_step). Collective.
  void on_stage(const StepRecord& at, double S_stage);
  /// The stages on_stage is to be called for (the -output_stages values).
  const std::vector<double>& stages() const { return params_.stages; }
  /// Final snapshot, summary lines in run.log, summary.json, figures.
  void finish(const std::string& stop_reason);

  /// Total |ΔS_r| the scan will cover, for the remaining-time estimate of the progress line.
  void set_total_path(double path) { total_path_ = path; }

  /// Writes a state snapshot now; returns its path.
  std::string snapshot(const std::string& tag);

  /// Continues a restarted run: the last restored record becomes the first row of
  /// retention.csv and the counters (snapshot numbers, periodic schedule) go on from `c`.
  void resume(const RecorderCounters& c, const StepRecord& last);

  /// Writes more per-cell datasets into every snapshot (the mechanics' stress tensors).
  void set_snapshot_extra(std::function<void(io::H5File&)> f) { snapshot_extra_ = std::move(f); }
  /// Writes the grains' current positions into every stage frame (moving grains).
  void set_frame_positions(std::function<void(io::H5File&)> f) { frame_positions_ = std::move(f); }
  /// Writes more per-cell datasets into every geometry file (what is static with the cells,
  /// e.g. a frozen packing's contact stress).
  void set_geometry_extra(std::function<void(io::H5File&)> f) { geometry_extra_ = std::move(f); }
  /// Also draw mechanics.png at the end (coupled runs).
  void set_mechanics_plot(bool on) { mechanics_plot_ = on; }
  /// Appends a line to run.log (rank 0).
  void log_line(const std::string& line);

private:
  /// The stages passed in the step being recorded: label and sample (on_stage), waiting for
  /// the step's record and snapshot.
  std::vector<std::pair<std::string, StepRecord>> pending_stages_;
  /// stages/frame_<label>.h5 (+ .xmf, listed in stages/series.xmf): the per-cell fields of
  /// `rep`, the state at the stage inside its step, drawn on the grains of the current
  /// geometry file. Collective.
  void write_stage_frame(const std::string& label, const StepRecord& at,
                         const transport::BridgeReport& rep);
  std::unique_ptr<io::XdmfSeries> stage_series_;
  std::function<void(io::H5File&)> frame_positions_;
  /// Writes snapshots/geometry_NNNN.h5 of the current cells if no file holds them yet.
  void write_geometry_if_new();
  void progress(const StepRecord& r, bool force);

  MPI_Comm comm_;
  int rank_ = 0;
  OutputParams params_;
  std::string resolved_options_;    ///< every option as "-name value" lines (file provenance)
  const Sample& sample_;            // not owned
  transport::FlowProblem& flow_;    // not owned
  transport::TimeStepper& stepper_; // not owned
  ScanController& controller_;      // not owned
  double gamma_;
  std::optional<io::CsvWriter> csv_, stage_index_, curve_;
  /// Writes r to retention_curve.csv (if open) as a step's row or a point inside a step.
  void write_curve(const StepRecord& r, bool step);
  std::unique_ptr<io::XdmfSeries> series_;
  int n_snapshots_ = 0;
  std::int64_t steps_ = 0;
  double last_progress_ = -1e300;
  double wall_start_ = 0.0;
  StepRecord last_;
  double total_path_ = 0.0, path_ = 0.0;
  StageClock stage_clock_;          ///< PETSc stage times since this run started (summary.json)
  double last_wall_snapshot_ = 0.0; ///< wall time of the last periodic snapshot (rank 0)
  /// At a step boundary: one reduction agrees on a stop signal (any rank) and on a periodic
  /// wall-time snapshot (rank 0's clock); writes the snapshot; throws StopRequested.
  void step_boundary();
  bool mechanics_plot_ = false;
  std::function<void(io::H5File&)> snapshot_extra_, geometry_extra_;
  std::weak_ptr<const geometry::CellGraph> geometry_graph_; ///< cells of the newest geometry file
  int n_geometries_ = 0;
  std::string geometry_name_;      ///< newest geometry file, relative to snapshots/
  io::XdmfSnapshot geometry_xdmf_; ///< its positions and static per-cell arrays
};

} // namespace wetpack::scene
