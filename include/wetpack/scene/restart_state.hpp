// The restart part of a state snapshot (schema and names: io/checkpoint.hpp): everything the
// next step depends on, so that a run restarted from any snapshot at the same rank count
// repeats the uninterrupted run bit for bit (and to solver tolerance at another rank count).
// This file only maps the run's objects to and from io::Checkpoint: the transport's state by
// grain id (FlowProblem::state / restore_state), Δt and the stepping counters, the controller
// (phase, cycle, turning times, stall count, the step records the loop test and material
// tables use), the bridge statistics, RunRecorder's counters, and the packing's identity
// (options key, hashes of (id, radius) and of the initial positions).
#pragma once
#include <mpi.h>

#include <cstdint>
#include <string>

#include "wetpack/io/checkpoint.hpp"
#include "wetpack/io/hdf5_file.hpp"
#include "wetpack/scene/sample.hpp"
#include "wetpack/scene/scan_controller.hpp"
#include "wetpack/transport/flow_problem.hpp"
#include "wetpack/transport/time_stepper.hpp"

namespace wetpack::scene {

/// What RunRecorder keeps between steps.
struct RecorderCounters {
  std::int64_t steps = 0;     ///< rows written (on_step calls)
  std::int64_t snapshots = 0; ///< number of the next snapshot file
  double path = 0.0;          ///< Σ |ΔS_r| so far (progress estimate)
};

/// The restart data and the stepping and controller attributes of the run now (what
/// write_restart_state writes), gathered before a snapshot file is opened. Collective.
io::Checkpoint make_checkpoint(MPI_Comm comm, const Sample& sample, transport::FlowProblem& flow,
                               const transport::TimeStepper& stepper,
                               const ScanController& controller, const RecorderCounters& counters);

/// Writes the restart data and the stepping and controller attributes into snapshot `f`.
/// Collective.
void write_restart_state(io::H5File& f, const Sample& sample, transport::FlowProblem& flow,
                         const transport::TimeStepper& stepper, const ScanController& controller,
                         const RecorderCounters& counters);

/// Reads a state snapshot into `flow`, `stepper` and `controller` and returns the recorder's
/// counters. The file must have passed check_state_file and check_state_sample; the water is
/// checked against this sample's void volumes here. InputError. Collective.
RecorderCounters load_state(MPI_Comm comm, const std::string& path, transport::FlowProblem& flow,
                            transport::TimeStepper& stepper, ScanController& controller);

} // namespace wetpack::scene
