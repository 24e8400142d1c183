// Writing and reading the restart data of state snapshots (see restart_state.hpp).
#include "wetpack/scene/restart_state.hpp"

#include <algorithm>
#include <bit>
#include <unordered_map>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/io/provenance.hpp"
#include "wetpack/scene/state_check.hpp"

namespace wetpack::scene {
namespace {

std::vector<double> flatten(const std::vector<StepRecord>& records) {
  std::vector<double> out;
  out.reserve(records.size() * kRecordColumns);
  for (const auto& r : records)
    out.insert(out.end(),
               {r.time, double(transport::sign(r.phase)), double(r.cycle), r.Sr, r.psi, r.psi_bar, r.Theta,
                r.water, r.inflow_cumulative, r.dt, double(r.snes_its), double(r.ksp_its)});
  return out;
}

std::vector<StepRecord> unflatten(const std::vector<double>& v) {
  std::vector<StepRecord> out;
  for (std::size_t k = 0; k + kRecordColumns <= v.size(); k += kRecordColumns) {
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

void write_attributes(io::H5File& f, const Sample& sample, transport::FlowProblem& flow,
                      const transport::TimeStepper& stepper, const ScanController& controller,
                      const RecorderCounters& counters) {
  const auto& st = stepper.state();
  const auto& cs = controller.state();
  const auto stats = flow.bridge_statistics();
  const SampleHashes h = sample_hashes(f.comm(), flow.graph());
  f.write_attribute("/", "time", st.time);
  f.write_attribute("/", "dt", st.dt);
  f.write_attribute("/", "steps", static_cast<std::int64_t>(st.steps));
  f.write_attribute("/", "failures", static_cast<std::int64_t>(st.failures));
  f.write_attribute("/", "direction", static_cast<std::int64_t>(transport::sign(cs.phase)));
  f.write_attribute("/", "cycle", static_cast<std::int64_t>(cs.cycle));
  f.write_attribute("/", "water_initial", cs.water_initial);
  f.write_attribute("/", "stalled_steps", static_cast<std::int64_t>(cs.stalled));
  f.write_attribute("/", "inflow_cumulative", flow.inflow_cumulative());
  f.write_attribute("/", "predictor_dt", flow.predictor_dt());
  f.write_attribute("/", "n_grains", static_cast<std::int64_t>(flow.graph().n_global));
  f.write_attribute("/", "packing_key", sample.packing_key());
  f.write_attribute("/", "packing_origin", sample.summary().origin);
  f.write_attribute("/", "hash_grains", std::bit_cast<std::int64_t>(h.grains));
  f.write_attribute("/", "hash_positions", std::bit_cast<std::int64_t>(h.positions));
  f.write_attribute("/", "box_x", sample.box().length.x);
  f.write_attribute("/", "box_y", sample.box().length.y);
  f.write_attribute("/", "box_z", sample.box().length.z);
  f.write_attribute("/", "stat_bridge_steps", static_cast<std::int64_t>(stats.bridge_steps));
  f.write_attribute("/", "stat_outside_calibration",
                    static_cast<std::int64_t>(stats.outside_calibration));
  f.write_attribute("/", "stat_area_fallbacks", static_cast<std::int64_t>(stats.area_fallbacks));
  f.write_attribute("/", "recorder_steps", counters.steps);
  f.write_attribute("/", "recorder_snapshots", counters.snapshots);
  f.write_attribute("/", "recorder_path", counters.path);
}

} // namespace

void write_restart_state(io::H5File& f, const Sample& sample, transport::FlowProblem& flow,
                         const transport::TimeStepper& stepper, const ScanController& controller,
                         const RecorderCounters& counters) {
  write_attributes(f, sample, flow, stepper, controller, counters);
  f.write_1d("/restart/last_change", flow.predictor_change(), "length^3");
  const auto faces = flow.bridges().directed_state();
  std::vector<std::int64_t> fi, fj;
  std::vector<double> th, vr;
  for (const auto& b : faces) {
    fi.push_back(b.gid_i);
    fj.push_back(b.gid_j);
    th.push_back(b.theta);
    vr.push_back(b.V_ref);
  }
  f.write_1d("/restart/faces/i", fi);
  f.write_1d("/restart/faces/j", fj);
  f.write_1d("/restart/faces/theta", th, "rad");
  f.write_1d("/restart/faces/V_ref", vr, "length^3");
  // Records and turning times are the same on every rank: rank 0 writes them.
  int rank = 0;
  MPI_Comm_rank(f.comm(), &rank);
  const std::vector<double> none;
  const auto records = flatten(controller.records());
  f.write_2d("/restart/records", rank == 0 ? records : none, kRecordColumns);
  f.write_1d("/restart/turning_times", rank == 0 ? controller.state().turning_times : none, "time");
}

namespace {

/// Water and predictor change of the owned cells, by grain id; checked against this sample.
void read_water(MPI_Comm comm, io::H5File& f, const std::string& path, const geometry::CellGraph& g,
                std::vector<double>& V, std::vector<double>& dV) {
  std::unordered_map<std::int64_t, std::size_t> owned;
  for (std::size_t i = 0; i < g.n_owned; ++i)
    owned[g.gid[i]] = i;
  V.assign(g.n_owned, -1.0);
  dV.assign(g.n_owned, 0.0);
  const std::int64_t n = f.row_count("/grains/id"), block = 1 << 16;
  for (std::int64_t b = 0; b < n; b += block) {
    const std::int64_t e = std::min(n, b + block);
    const auto id = f.read_rows<std::int64_t>("/grains/id", b, e);
    const auto w = f.read_rows<double>("/water/V", b, e);
    const auto d = f.read_rows<double>("/restart/last_change", b, e);
    for (std::size_t k = 0; k < id.size(); ++k)
      if (auto it = owned.find(id[k]); it != owned.end())
        V[it->second] = w[k], dV[it->second] = d[k];
  }
  std::string problem;
  for (std::size_t i = 0; i < g.n_owned && problem.empty(); ++i)
    if (V[i] < 0.0)
      problem =
          path + ": the state does not cover grain " + std::to_string(g.gid[i]) + " of this sample";
    else if (!(V[i] < g.void_volume[i]))
      problem = path + ": the water of grain " + std::to_string(g.gid[i]) +
                " exceeds its cell's void volume";
  require_collective(comm, problem.empty(), problem);
}

/// The directed bridge faces whose own cell is owned here.
std::vector<transport::DirectedBridge> read_faces(io::H5File& f, const geometry::CellGraph& g) {
  std::unordered_map<std::int64_t, std::size_t> owned;
  for (std::size_t i = 0; i < g.n_owned; ++i)
    owned[g.gid[i]] = i;
  std::vector<transport::DirectedBridge> out;
  const std::int64_t n = f.row_count("/restart/faces/i"), block = 1 << 16;
  for (std::int64_t b = 0; b < n; b += block) {
    const std::int64_t e = std::min(n, b + block);
    const auto i = f.read_rows<std::int64_t>("/restart/faces/i", b, e);
    const auto j = f.read_rows<std::int64_t>("/restart/faces/j", b, e);
    const auto th = f.read_rows<double>("/restart/faces/theta", b, e);
    const auto vr = f.read_rows<double>("/restart/faces/V_ref", b, e);
    for (std::size_t k = 0; k < i.size(); ++k)
      if (owned.count(i[k]))
        out.push_back({i[k], j[k], th[k], vr[k]});
  }
  return out;
}

} // namespace

RecorderCounters load_state(MPI_Comm comm, const std::string& path, transport::FlowProblem& flow,
                            transport::TimeStepper& stepper, ScanController& controller) {
  io::H5File f = io::H5File::open_read(comm, path);
  io::require_schema(f, "wetpack-state", kStateSchemaVersion, path);
  const auto& g = flow.graph();
  std::vector<double> V, dV;
  read_water(comm, f, path, g, V, dV);
  const auto faces = read_faces(f, g);
  flow.bridges_for_restore().restore_directed(faces, false);
  flow.set_water(V, false);                     // rebuilds W and V_br^n, drops the predictor
  flow.bridges_for_restore().restore_directed(faces, true); // V_br^n exactly as committed
  flow.set_inflow_cumulative(f.read_double_attribute("/", "inflow_cumulative"));
  transport::StepperState st;
  st.time = f.read_double_attribute("/", "time");
  st.dt = f.read_double_attribute("/", "dt");
  st.steps = f.read_int_attribute("/", "steps");
  st.failures = f.read_int_attribute("/", "failures");
  stepper.set_state(st);
  ControllerState cs;
  cs.phase = transport::phase_of_sign(f.read_int_attribute("/", "direction"));
  cs.cycle = static_cast<int>(f.read_int_attribute("/", "cycle"));
  cs.water_initial = f.read_double_attribute("/", "water_initial");
  cs.stalled = static_cast<int>(f.read_int_attribute("/", "stalled_steps"));
  cs.turning_times = f.read_all<double>("/restart/turning_times");
  controller.set_state(cs);
  controller.set_records(unflatten(f.read_all<double>("/restart/records")));
  controller.apply_loading(); // before the predictor: a change of loading drops it
  flow.set_predictor(dV, f.read_double_attribute("/", "predictor_dt"));
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  // Totals on rank 0, so the sums over ranks go on from the stored totals.
  transport::FlowProblem::BridgeStatistics stats{
      f.read_int_attribute("/", "stat_bridge_steps"),
      f.read_int_attribute("/", "stat_outside_calibration"),
      f.read_int_attribute("/", "stat_area_fallbacks")};
  flow.set_local_statistics(rank == 0 ? stats : transport::FlowProblem::BridgeStatistics{});
  return {f.read_int_attribute("/", "recorder_steps"),
          f.read_int_attribute("/", "recorder_snapshots"),
          f.read_double_attribute("/", "recorder_path")};
}

} // namespace wetpack::scene
