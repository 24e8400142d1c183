// Loop error of a run against a reference (see the header for the definition).
#include "wetpack/scene/loop_error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace wetpack::scene {
namespace {

bool complete(const Loop& l) {
  return l.S_drain.size() >= 2 && l.S_wet.size() >= 2;
}

int last_cycle(const std::vector<StepRecord>& records) {
  int c = 0;
  for (const auto& r : records)
    c = std::max(c, r.cycle);
  return c;
}

} // namespace

std::vector<double> loop_error_points(double S_min, double S_max) {
  std::vector<double> S(kLoopErrorPoints);
  const double lo = S_min + kLoopErrorMargin, hi = S_max - kLoopErrorMargin;
  for (int k = 0; k < kLoopErrorPoints; ++k)
    S[k] = lo + (hi - lo) * k / (kLoopErrorPoints - 1);
  return S;
}

int last_common_loop(const std::vector<StepRecord>& run, const std::vector<StepRecord>& reference) {
  for (int c = std::min(last_cycle(run), last_cycle(reference)); c >= 1; --c)
    if (complete(extract_loop(run, c)) && complete(extract_loop(reference, c)))
      return c;
  return 0;
}

double loop_error(const std::vector<StepRecord>& run, const std::vector<StepRecord>& reference,
                  double S_min, double S_max) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const int c = last_common_loop(run, reference);
  if (c == 0)
    return nan;
  const Loop a = extract_loop(run, c), b = extract_loop(reference, c);
  double diff2 = 0.0, ref2 = 0.0;
  for (double s : loop_error_points(S_min, S_max)) {
    const double values[4] = {
        branch_value(a.S_drain, a.psi_drain, s), branch_value(b.S_drain, b.psi_drain, s),
        branch_value(a.S_wet, a.psi_wet, s), branch_value(b.S_wet, b.psi_wet, s)};
    for (double v : values)
      if (!std::isfinite(v))
        return nan;
    diff2 += (values[0] - values[1]) * (values[0] - values[1]) +
             (values[2] - values[3]) * (values[2] - values[3]);
    ref2 += values[1] * values[1] + values[3] * values[3];
  }
  return ref2 > 0.0 ? std::sqrt(diff2 / ref2) : nan;
}

} // namespace wetpack::scene
