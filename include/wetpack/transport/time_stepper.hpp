// Adaptive hydraulic time stepping around FlowProblem (issue: implicit transport §5).
// Implicit: Δt grows at most 2× after easy steps, shrinks after hard ones, and aims at a
// target max |ΔS_i| per step; a diverged solve halves Δt and retries, up to max_retries times,
// then the run stops with a clear message. Explicit (baseline): fixed Δt, no retries; a state
// leaving (0, 1) stops the run and reports the stability estimate.
#pragma once
#include <cstdint>

#include "wetpack/transport/flow_problem.hpp"

namespace wetpack::transport {

/// Everything the stepper remembers between steps (for checkpoints).
struct StepperState {
  double time = 0.0;
  double dt = 0.1; ///< proposal for the next step
  std::int64_t steps = 0;
  std::int64_t failures = 0; ///< diverged solves so far (each halved Δt)
};

class TimeStepper {
public:
  /// Not owned: flow.
  TimeStepper(FlowProblem& flow, const TransportParams& params);

  struct Trial {
    double dt = 0.0; ///< the step actually tried (after any halvings)
    FlowProblem::StepResult result;
    int retries = 0;
  };
  /// Tries a step of min(proposal, dt_limit), halving on failure. Throws RunError when even
  /// max_retries halvings fail (the caller writes the state first: see on_give_up()).
  Trial try_step(double dt_limit);
  /// Accepts the last trial: commits the flow state and proposes the next Δt.
  void accept(const Trial& t);
  /// Drops the last trial (e.g. it overshot a turning point).
  void reject() { flow_.reject(); }

  const StepperState& state() const { return state_; }
  void set_state(const StepperState& s) { state_ = s; }
  bool implicit() const { return implicit_; }

private:
  FlowProblem& flow_; // not owned
  TransportParams params_;
  StepperState state_;
  bool implicit_ = true;
};

} // namespace wetpack::transport
