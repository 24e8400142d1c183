// The run's objects to and from the restart part of state snapshots (see restart_state.hpp);
// the file layout itself is io/checkpoint.cpp's.
#include "wetpack/scene/restart_state.hpp"

#include <cmath>

#include "wetpack/core/collective.hpp"
#include "wetpack/scene/state_check.hpp"

namespace wetpack::scene {
namespace {

std::vector<double> flatten(const std::vector<StepRecord>& records) {
  std::vector<double> out;
  out.reserve(records.size() * io::kRecordColumns);
  for (const auto& r : records)
    out.insert(out.end(), {r.time, double(transport::sign(r.phase)), double(r.cycle), r.Sr, r.psi,
                           r.psi_bar, r.Theta, r.water, r.inflow_cumulative, r.dt,
                           double(r.snes_its), double(r.ksp_its)});
  return out;
}

std::vector<StepRecord> unflatten(const std::vector<double>& v) {
  std::vector<StepRecord> out;
  for (std::size_t k = 0; k + io::kRecordColumns <= v.size(); k += io::kRecordColumns) {
    StepRecord r;
    r.time = v[k];
    r.phase = transport::phase_of_sign(static_cast<long long>(v[k + 1]));
    r.cycle = static_cast<int>(v[k + 2]);
    r.Sr = v[k + 3], r.psi = v[k + 4], r.psi_bar = v[k + 5], r.Theta = v[k + 6];
    r.water = v[k + 7], r.inflow_cumulative = v[k + 8], r.dt = v[k + 9];
    r.snes_its = static_cast<int>(v[k + 10]);
    r.ksp_its = static_cast<int>(v[k + 11]);
    out.push_back(r);
  }
  return out;
}

io::CheckpointHeader header_of(MPI_Comm comm, const Sample& sample, transport::FlowProblem& flow,
                               const transport::TimeStepper& stepper,
                               const ScanController& controller, const RecorderCounters& counters) {
  const auto& st = stepper.state();
  const auto& cs = controller.state();
  const auto stats = flow.bridge_statistics();
  const SampleHashes hashes = sample_hashes(comm, flow.graph());
  io::CheckpointHeader h;
  h.time = st.time;
  h.dt = st.dt;
  h.steps = st.steps;
  h.failures = st.failures;
  h.direction = transport::sign(cs.phase);
  h.cycle = cs.cycle;
  h.stalled_steps = cs.stalled;
  h.load_rate_volume = cs.rate_volume;
  h.inflow_cumulative = flow.inflow_cumulative();
  h.predictor_dt = flow.predictor_dt();
  h.n_grains = flow.graph().n_global;
  h.packing_key = sample.packing_key();
  h.packing_origin = sample.summary().origin;
  h.hash_grains = hashes.grains;
  h.hash_positions = hashes.positions;
  h.box = sample.box().length;
  h.stat_bridge_steps = stats.bridge_steps;
  h.stat_outside_calibration = stats.outside_calibration;
  h.stat_area_fallbacks = stats.area_fallbacks;
  h.recorder_steps = counters.steps;
  h.recorder_snapshots = counters.snapshots;
  h.recorder_path = counters.path;
  return h;
}

} // namespace

void write_restart_state(io::H5File& f, const Sample& sample, transport::FlowProblem& flow,
                         const transport::TimeStepper& stepper, const ScanController& controller,
                         const RecorderCounters& counters) {
  io::write_checkpoint(f, make_checkpoint(f.comm(), sample, flow, stepper, controller, counters));
}

io::Checkpoint make_checkpoint(MPI_Comm comm, const Sample& sample, transport::FlowProblem& flow,
                               const transport::TimeStepper& stepper,
                               const ScanController& controller, const RecorderCounters& counters) {
  io::Checkpoint c;
  c.header = header_of(comm, sample, flow, stepper, controller, counters);
  transport::TransportState s = flow.state();
  c.grains = {std::move(s.gid), std::move(s.water), std::move(s.last_change)};
  // Sized once: a snapshot's transient arrays set the run's peak memory when they grow by
  // doubling.
  c.faces.i.reserve(s.bridges.size());
  c.faces.j.reserve(s.bridges.size());
  c.faces.theta.reserve(s.bridges.size());
  c.faces.V_ref.reserve(s.bridges.size());
  for (const auto& b : s.bridges) {
    c.faces.i.push_back(b.gid_i);
    c.faces.j.push_back(b.gid_j);
    c.faces.theta.push_back(b.theta);
    c.faces.V_ref.push_back(b.V_ref);
  }
  c.records = flatten(controller.records());
  return c;
}

RecorderCounters load_state(MPI_Comm comm, const std::string& path, transport::FlowProblem& flow,
                            transport::TimeStepper& stepper, ScanController& controller) {
  const auto& g = flow.graph();
  io::H5File f = io::H5File::open_read(comm, path);
  const std::span<const std::int64_t> owned(g.gid.data(), g.n_owned);
  io::Checkpoint c = io::read_checkpoint(comm, f, path, owned);
  std::string problem;
  // The bounds by the void volume (the file's checks could not: the cells are the rebuilt ones).
  for (std::size_t i = 0; i < g.n_owned && problem.empty(); ++i)
    if (!(c.grains.water[i] < g.void_volume[i]) && !flow.overfull_allowed())
      problem = path + ": the water of grain " + std::to_string(g.gid[i]) +
                " exceeds its cell's void volume";
    else if (!(std::abs(c.grains.last_change[i]) < g.void_volume[i]))
      problem = path + ": /restart/last_change of grain " + std::to_string(g.gid[i]) +
                " exceeds its cell's void volume";
  require_collective(comm, problem.empty(), problem);
  const io::CheckpointHeader& h = c.header;
  transport::TransportState s{
      std::move(c.grains.gid), std::move(c.grains.water), std::move(c.grains.last_change), 0.0, {}};
  for (std::size_t k = 0; k < c.faces.i.size(); ++k)
    s.bridges.push_back({c.faces.i[k], c.faces.j[k], c.faces.theta[k], c.faces.V_ref[k]});
  flow.restore_state(s, true); // V_br^n exactly as committed
  flow.set_inflow_cumulative(h.inflow_cumulative);
  stepper.set_state({h.time, h.dt, h.steps, h.failures});
  ControllerState cs;
  cs.phase = transport::phase_of_sign(h.direction);
  cs.cycle = h.cycle;
  cs.stalled = h.stalled_steps;
  cs.rate_volume = h.load_rate_volume;
  controller.set_state(cs);
  controller.set_records(unflatten(c.records));
  controller.apply_loading(); // before the predictor: a change of loading drops it
  flow.set_predictor(s.last_change, h.predictor_dt);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  // Totals on rank 0, so the sums over ranks go on from the stored totals.
  const transport::FlowProblem::BridgeStatistics stats{
      h.stat_bridge_steps, h.stat_outside_calibration, h.stat_area_fallbacks};
  flow.set_local_statistics(rank == 0 ? stats : transport::FlowProblem::BridgeStatistics{});
  return {h.recorder_steps, h.recorder_snapshots, h.recorder_path};
}

} // namespace wetpack::scene
