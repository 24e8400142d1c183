// The loop error: how far a run's retention loop lies from a reference's, the one accuracy
// measure every speed-accuracy comparison uses (README "Loop error and loop change").
//
//   e = sqrt( Σ_b Σ_k (ψ̄_run,b(S_k) − ψ̄_ref,b(S_k))² / Σ_b Σ_k ψ̄_ref,b(S_k)² ),
//
// over both branches b (drainage, wetting) of the last loop both runs completed, at 41 fixed
// points S_k = S_min + 0.02 + k (S_max − S_min − 0.04) / 40, ψ̄ interpolated linearly in S_r
// along each branch (branch_value). It is the relative RMS difference divided by the
// reference's RMS ψ̄. Its Python twin is src/plot/loop_error.py (tested against this one).
// The max-norm between two successive loops of one run, used by -scan_loop_tol, is
// loop_change (scan_controller.hpp).
#pragma once
#include <vector>

#include "wetpack/scene/scan_controller.hpp"

namespace wetpack::scene {

inline constexpr int kLoopErrorPoints = 41;
inline constexpr double kLoopErrorMargin = 0.02;

/// The 41 saturations at which the loop error compares ψ̄.
std::vector<double> loop_error_points(double S_min, double S_max);

/// The last loop (cycle ≥ 1) with both branches in both record sets; 0 when there is none.
int last_common_loop(const std::vector<StepRecord>& run, const std::vector<StepRecord>& reference);

/// The loop error of `run` against `reference` for the window [S_min, S_max]. NaN when they
/// share no complete loop or a branch does not cover a comparison point.
double loop_error(const std::vector<StepRecord>& run, const std::vector<StepRecord>& reference,
                  double S_min, double S_max);

} // namespace wetpack::scene
