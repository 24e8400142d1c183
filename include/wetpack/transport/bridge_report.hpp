// A read-only report of the committed water state (or of a state inside a step) for outputs
// (snapshots, stage tables): per owned cell the saturation, suction, air pressure and the capillary
// and air stress tensors of eq. (6) with the cell's shares (water/stress.hpp, MODEL.md §3), and per
// bridge, counted once on the face whose own grain has the lower id, its grains, gap, volume,
// angle, force and conduction area. The output code reads these arrays; it does not walk the cell
// graph's faces or touch the bridge network.
#pragma once
#include <cstdint>
#include <vector>

#include "wetpack/transport/flow_problem.hpp"

namespace wetpack::transport {

struct BridgeReport {
  // Per owned cell.
  std::vector<double> S, psi, du;                     ///< S_i, ψ_i, Δu_i
  std::vector<double> sigma_cap, sigma_air;           ///< 9 values per cell, row-major
  std::vector<double> sigma_cap_mean, sigma_air_mean; ///< −tr/3 of each
  // Per bridge of an owned cell (lower grain id side).
  std::vector<std::int64_t> i, j;          ///< grain ids
  std::vector<double> gap, V, theta, F, A; ///< θ in rad
};

/// The report of `flow`'s committed state (evaluates the committed bridges once, cached by
/// the flow). Local to this rank: no communication.
BridgeReport bridge_report(FlowProblem& flow);
/// The report of the state inside the trial step that the last FlowProblem::sample_within_step
/// evaluated: its water and evaluation on the committed bridges' faces (the faces and shares
/// sample_within_step sums over). Local to this rank: no communication.
BridgeReport bridge_report_within_step(FlowProblem& flow);

} // namespace wetpack::transport
