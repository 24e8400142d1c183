// Opt-in sign-change diagnostic (see the header).
#include "wetpack/scene/sign_change_diagnostic.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "wetpack/io/output_manifest.hpp"

namespace wetpack::scene {

namespace {
constexpr double kNoise = 1e-9; // |ΔS| below this is not a change of sign
} // namespace

bool SignChangeDiagnostic::read_option(OptionReader& opts) {
  return opts.flag(
      "diag_sign_changes", false,
      "write sign_changes.csv: per step the cells whose dS flipped sign in >= 3 successive "
      "steps, and min/max S (stability studies)");
}

SignChangeDiagnostic::SignChangeDiagnostic(MPI_Comm comm, bool on, const std::string& dir)
    : comm_(comm), on_(on), path_(dir + "/sign_changes.csv") {
  int rank = 0;
  MPI_Comm_rank(comm_, &rank);
  if (!on_ || rank != 0)
    return;
  io::manifest_add(dir, "sign_changes.csv");
  if (std::FILE* f = std::fopen(path_.c_str(), "w")) {
    std::fputs("step,time,dt,oscillating_cells,max_flip_run,S_min,S_max\n", f);
    std::fclose(f);
  }
}

void SignChangeDiagnostic::on_step(transport::FlowProblem& flow, double time, double dt) {
  if (!on_)
    return;
  flow.cell_fields(S_, psi_, du_);
  const std::size_t n = S_.size();
  double counts[2] = {0, 0}; // oscillating cells, longest flip run
  double lo = 1.0, hi = 0.0;
  if (S_prev_.size() != n) { // first step
    S_prev_ = S_;
    dS_prev_.assign(n, 0.0);
    run_.assign(n, 0);
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const double dS = S_[i] - S_prev_[i];
      S_prev_[i] = S_[i];
      if (std::abs(dS) < kNoise)
        continue; // no change at solver-tolerance level: the run goes on
      const bool flip = (dS > 0 && dS_prev_[i] < 0) || (dS < 0 && dS_prev_[i] > 0);
      run_[i] = flip ? run_[i] + 1 : 0;
      if (run_[i] >= 3)
        counts[0] += 1;
      counts[1] = std::max(counts[1], static_cast<double>(run_[i]));
      dS_prev_[i] = dS;
    }
  }
  for (double s : S_)
    lo = std::min(lo, s), hi = std::max(hi, s);
  MPI_Allreduce(MPI_IN_PLACE, &counts[0], 1, MPI_DOUBLE, MPI_SUM, comm_);
  MPI_Allreduce(MPI_IN_PLACE, &counts[1], 1, MPI_DOUBLE, MPI_MAX, comm_);
  MPI_Allreduce(MPI_IN_PLACE, &lo, 1, MPI_DOUBLE, MPI_MIN, comm_);
  MPI_Allreduce(MPI_IN_PLACE, &hi, 1, MPI_DOUBLE, MPI_MAX, comm_);
  ++step_;
  int rank = 0;
  MPI_Comm_rank(comm_, &rank);
  if (rank != 0)
    return;
  if (std::FILE* f = std::fopen(path_.c_str(), "a")) {
    std::fprintf(f, "%lld,%.17g,%.17g,%.0f,%.0f,%.17g,%.17g\n", step_, time, dt, counts[0],
                 counts[1], lo, hi);
    std::fclose(f);
  }
}

} // namespace wetpack::scene
