// Opt-in diagnostic for the stability map (benchmarks/speed/stability_map.py): per accepted
// step, how many cells had their change of saturation ΔS_i flip sign in at least 3 successive
// steps, and the extreme S_i. -diag_sign_changes writes <output_dir>/sign_changes.csv.
#pragma once

#include <mpi.h>

#include <string>
#include <vector>

#include "wetpack/core/options.hpp"
#include "wetpack/transport/flow_problem.hpp"

namespace wetpack::scene {

class SignChangeDiagnostic {
public:
  static bool read_option(OptionReader& opts);
  /// Opens <dir>/sign_changes.csv (rank 0, listed in the manifest) when `on`.
  SignChangeDiagnostic(MPI_Comm comm, bool on, const std::string& dir);
  /// After each accepted step (collective).
  void on_step(transport::FlowProblem& flow, double time, double dt);

private:
  MPI_Comm comm_;
  bool on_;
  std::string path_;
  long long step_ = 0;
  std::vector<double> S_prev_, dS_prev_;
  std::vector<int> run_; // successive sign flips of ΔS per cell
  std::vector<double> psi_, du_, S_;
};

} // namespace wetpack::scene
