// The read-only output report of the committed state or of a state inside a step (see
// bridge_report.hpp).
#include "wetpack/transport/bridge_report.hpp"

#include <span>

#include "wetpack/core/error.hpp"
#include "wetpack/water/stress.hpp"

namespace wetpack::transport {

namespace {

/// The stresses and bridge rows of `r` (its S, ψ, Δu set) from the bridge values `be`.
void fill_report(FlowProblem& flow, const BridgeEval& be, BridgeReport& r) {
  const geometry::CellGraph& g = flow.graph();
  const BridgeNetwork& net = flow.bridges();
  const std::size_t n = g.n_owned;
  r.sigma_cap.resize(9 * n);
  r.sigma_air.resize(9 * n);
  r.sigma_cap_mean.resize(n);
  r.sigma_air_mean.resize(n);
  // Sized once (each bridge once, as counted_faces lists them): grown by doubling, the report
  // of a snapshot set the run's peak memory.
  const std::size_t n_bridges = net.counted_faces().size();
  for (auto* v : {&r.gap, &r.V, &r.theta, &r.F, &r.A})
    v->reserve(n_bridges);
  r.i.reserve(n_bridges);
  r.j.reserve(n_bridges);
  std::vector<water::StressBridge> sb;
  for (std::size_t c = 0; c < n; ++c) {
    sb.clear();
    for (int f = g.face_begin[c]; f < g.face_begin[c + 1]; ++f) {
      if (!net.active(f))
        continue;
      sb.push_back({be.F[f], g.face_distance[f], g.face_normal[f], net.share(f)});
      if (g.gid[c] >= g.gid[g.face_cell[f]])
        continue;
      r.i.push_back(g.gid[c]);
      r.j.push_back(g.gid[g.face_cell[f]]);
      r.gap.push_back(net.gap(f));
      r.V.push_back(be.V[f]);
      r.theta.push_back(be.theta[f]);
      r.F.push_back(be.F[f]);
      r.A.push_back(be.A[f]);
    }
    const water::StressTensor cap = water::capillary_stress(g.volume[c], sb);
    const water::StressTensor air = water::air_stress(r.du[c] * g.volume[c], g.volume[c]);
    water::copy_row_major(cap, &r.sigma_cap[9 * c]);
    water::copy_row_major(air, &r.sigma_air[9 * c]);
    r.sigma_cap_mean[c] = water::mean_stress(cap);
    r.sigma_air_mean[c] = water::mean_stress(air);
  }
}

} // namespace

BridgeReport bridge_report(FlowProblem& flow) {
  BridgeReport r;
  flow.cell_fields(r.S, r.psi, r.du);
  fill_report(flow, flow.committed_bridges(), r);
  return r;
}

BridgeReport bridge_report_within_step(FlowProblem& flow) {
  BridgeReport r;
  const geometry::CellGraph& g = flow.graph();
  const FlowEval& e = flow.within_eval();
  const std::span<const double> V = flow.within_water();
  if (V.size() < g.n_owned || e.psi.size() < g.n_owned || e.du.size() < g.n_owned)
    throw RunError("internal: bridge_report_within_step() without sample_within_step()");
  flow.diagnostics().cell_fields_of(e, V, r.S, r.psi, r.du);
  fill_report(flow, e.bridges, r);
  return r;
}

} // namespace wetpack::transport
