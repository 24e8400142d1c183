// Adaptive time-step controller for the implicit transport and the fixed-step explicit baseline.
#include "wetpack/transport/time_stepper.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "wetpack/core/error.hpp"
#include "wetpack/core/test_fault.hpp"

namespace wetpack::transport {

TimeStepper::TimeStepper(FlowProblem& flow, const TransportParams& params)
    : flow_(flow), params_(params), implicit_(params.scheme == "implicit") {
  state_.dt = params.dt_initial;
}

TimeStepper::Trial TimeStepper::try_step(double dt_limit) {
  Trial t;
  t.dt = std::min(implicit_ ? state_.dt : params_.dt_initial, dt_limit);
  if (!implicit_) {
    t.result = flow_.try_explicit_step(t.dt);
    if (!t.result.converged) {
      char msg[256];
      std::snprintf(msg, sizeof msg,
                    "explicit scheme left 0 < S < 1 at t = %.6g with dt = %.3g (stability "
                    "estimate dt < %.3g); use -transport_scheme implicit or a smaller -dt_initial",
                    state_.time, t.dt, flow_.explicit_stability_limit());
      throw RunError(msg);
    }
    return t;
  }
  const TestFault& fault = test_fault();
  std::string cut_report; // what made the first failed trial of this step fail, if not finite
  for (;;) {
    const bool poisoned = fault.kind != TestFault::Kind::None && state_.steps + 1 == fault.step &&
                          (fault.count < 0 || t.retries < fault.count);
    flow_.set_fault(poisoned ? fault.kind : TestFault::Kind::None);
    t.result = flow_.try_step(t.dt);
    flow_.set_fault(TestFault::Kind::None);
    const std::string report = flow_.take_nonfinite_report(); // collective
    if (t.result.converged) {
      if (!cut_report.empty()) {
        MPI_Comm comm = PetscObjectComm(reinterpret_cast<PetscObject>(flow_.snes()));
        PetscPrintf(
            comm,
            "wetpack: warning: %s at t = %.6g; the step was cut to dt = %.3g and went through\n",
            cut_report.c_str(), state_.time, t.dt);
      }
      return t;
    }
    if (cut_report.empty())
      cut_report = report;
    ++state_.failures;
    if (t.retries >= params_.max_retries || t.dt * 0.5 < params_.dt_min) {
      char msg[256];
      std::snprintf(msg, sizeof msg,
                    "the water solve failed %d times at t = %.6g (last dt = %.3g, reason %s)",
                    t.retries + 1, state_.time, t.dt, t.result.reason.c_str());
      throw RunError(report.empty() ? std::string(msg) : std::string(msg) + "; " + report);
    }
    flow_.reject();
    t.dt *= 0.5;
    ++t.retries;
  }
}

void TimeStepper::accept(const Trial& t) {
  flow_.accept();
  state_.time += t.dt;
  ++state_.steps;
  if (!implicit_)
    return;
  if (!params_.adapt) { // fixed step: a halved or landing step does not change the next one
    state_.dt = params_.dt_initial;
    return;
  }
  // Aim at the target |ΔS|: grow at most 2×, shrink after hard or retried steps.
  double factor = t.result.max_dS > 0 ? params_.target_dS / t.result.max_dS : 2.0;
  // and at most the target |ΔS_r| of the sample: under boundary driving the cells at the
  // boundary decide max |ΔS_i| while S_r moves slowly; under homogeneous loading both move
  // together and this limit decides (README "The 10 s target: the air unknown and a sample step
  // limit").
  const double dSr = std::abs(t.result.sample_dS);
  if (params_.target_dSr > 0.0 && dSr > 0.0)
    factor = std::min(factor, params_.target_dSr / dSr);
  factor = std::clamp(factor, 0.25, 2.0);
  if (t.result.snes_iterations > params_.hard_iterations)
    factor = std::min(factor, 0.7);
  if (t.retries > 0)
    factor = std::min(factor, 1.0);
  // A step shortened by the caller (landing on a turning point) keeps the earlier proposal.
  const double base = (t.retries == 0 && t.dt < state_.dt) ? state_.dt : t.dt;
  state_.dt = std::clamp(base * factor, params_.dt_min, params_.dt_max);
}

} // namespace wetpack::transport
