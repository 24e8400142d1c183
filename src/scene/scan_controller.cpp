// Scanning controller and loop analysis (MODEL.md §5).
#include "wetpack/scene/scan_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "wetpack/core/error.hpp"
#include "wetpack/water/suction.hpp"

namespace wetpack::scene {

ScanParams read_scan_params(OptionReader& opts) {
  ScanParams p;
  const ScanParams d; // the defaults, defined once (scan_controller.hpp)
  opts.section("Scanning cycles and loading");
  p.S_initial = opts.real("scan_s_initial", d.S_initial, "", "initial uniform saturation",
                          Range::open_unit());
  p.S_min = opts.real("scan_s_min", d.S_min, "", "turning point of drainage (sample S_r)",
                      Range::open_unit());
  p.S_max = opts.real("scan_s_max", d.S_max, "", "turning point of wetting (sample S_r)",
                      Range::open_unit());
  p.cycles = static_cast<int>(opts.integer("scan_cycles", d.cycles,
                                           "loops (drainage + wetting) after the initial wetting",
                                           IntRange{0, 1000000}));
  p.loop_tolerance = opts.real(
      "scan_loop_tol", d.loop_tolerance, "",
      "stop once successive loops differ by less than this share of the psi_bar range (0: off)",
      Range::closed(0.0, 1.0));
  p.loading = opts.choice("load_mode", d.loading, {"boundary", "reservoir", "homogeneous"},
                          "fixed boundary flux, boundary reservoir, or homogeneous source");
  p.delta_p = opts.real("load_delta_p", d.delta_p, "pressure",
                        "boundary driving: flux K0 A dp per boundary bridge (authors: 0.01)",
                        Range::positive());
  p.psi_wet = opts.real("load_psi_wet", d.psi_wet, "pressure", "reservoir suction while wetting",
                        Range::any());
  // The reservoir suctions must lie beyond the window's: at 0.1 (the old default) the sample
  // settles at S_r 0.44, so no window below it could be drained. ψ at S_r 0.1 is about 0.43
  // on the default drainage branch (γ = 0.01, d = 1).
  p.psi_dry = opts.real("load_psi_dry", d.psi_dry, "pressure",
                        "reservoir suction while draining (beyond the suction of -scan_s_min)",
                        Range::any());
  p.rate =
      opts.real("load_rate", d.rate, "1/time", "homogeneous loading: dS_r/dt", Range::positive());
  p.max_time = opts.real("scan_max_time", d.max_time, "time",
                         "stop the cycles after this simulated time", Range::non_negative());
  p.dt_after_turn =
      opts.real("scan_dt_after_turn", d.dt_after_turn, "time",
                "time step cap of the first step after a turning point", Range::positive());
  if (!(p.dt_after_turn > 0.0))
    throw InputError("option -scan_dt_after_turn must be positive");
  auto in01 = [](double x) { return x > 0.0 && x < 1.0; };
  if (!in01(p.S_min) || !in01(p.S_max))
    throw InputError("options -scan_s_min/-scan_s_max: the window must lie inside (0, 1)");
  if (!(p.S_min < p.S_max))
    throw InputError("option -scan_s_min (" + std::to_string(p.S_min) +
                     ") must be below -scan_s_max (" + std::to_string(p.S_max) + ")");
  if (!(p.S_initial >= p.S_min && p.S_initial <= p.S_max))
    throw InputError("option -scan_s_initial (" + std::to_string(p.S_initial) +
                     ") lies outside the window [" + std::to_string(p.S_min) + ", " +
                     std::to_string(p.S_max) + "]");
  if (p.cycles < 0)
    throw InputError("option -scan_cycles must be non-negative");
  if (!(p.delta_p > 0.0))
    throw InputError("option -load_delta_p must be positive");
  if (!(p.rate > 0.0))
    throw InputError("option -load_rate must be positive");
  if (!(p.psi_dry > p.psi_wet))
    throw InputError("option -load_psi_dry must exceed -load_psi_wet");
  if (!(p.loop_tolerance >= 0.0))
    throw InputError("option -scan_loop_tol must be non-negative");
  return p;
}

Loop extract_loop(const std::vector<StepRecord>& records, int cycle) {
  // A branch starts at the turning point where the previous one ended, so each branch gets
  // the last record of the branch before it as its first point.
  Loop loop;
  loop.cycle = cycle;
  for (std::size_t k = 0; k < records.size(); ++k) {
    const auto& r = records[k];
    if (r.cycle != cycle)
      continue;
    const bool drain = r.phase == transport::Phase::Drainage;
    auto& S = drain ? loop.S_drain : loop.S_wet;
    auto& psi = drain ? loop.psi_drain : loop.psi_wet;
    if (S.empty() && k > 0 && records[k - 1].phase != r.phase) {
      S.push_back(records[k - 1].Sr);
      psi.push_back(records[k - 1].psi_bar);
    }
    S.push_back(r.Sr);
    psi.push_back(r.psi_bar);
  }
  return loop;
}

double branch_value(const std::vector<double>& S, const std::vector<double>& psi, double s) {
  // Branches are monotone in S (S_r changes one way along a branch); search both ways.
  for (std::size_t k = 0; k + 1 < S.size(); ++k) {
    const double a = S[k], b = S[k + 1];
    if ((s - a) * (s - b) <= 0.0 && a != b)
      return psi[k] + (psi[k + 1] - psi[k]) * (s - a) / (b - a);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

namespace {
std::pair<double, double> common_range(const Loop& l) {
  if (l.S_drain.size() < 2 || l.S_wet.size() < 2)
    return {0.0, 0.0};
  auto [dl, dh] = std::minmax_element(l.S_drain.begin(), l.S_drain.end());
  auto [wl, wh] = std::minmax_element(l.S_wet.begin(), l.S_wet.end());
  return {std::max(*dl, *wl), std::min(*dh, *wh)};
}
} // namespace

double loop_area(const Loop& loop) {
  auto [lo, hi] = common_range(loop);
  if (!(hi > lo))
    return 0.0;
  const int n = 400;
  double area = 0.0;
  for (int k = 0; k < n; ++k) {
    const double s = lo + (hi - lo) * (k + 0.5) / n;
    const double d =
        branch_value(loop.S_drain, loop.psi_drain, s) - branch_value(loop.S_wet, loop.psi_wet, s);
    if (std::isfinite(d))
      area += d * (hi - lo) / n;
  }
  return area;
}

double loop_change(const Loop& a, const Loop& b) {
  auto [lo, hi] = common_range(a);
  auto [lo2, hi2] = common_range(b);
  lo = std::max(lo, lo2);
  hi = std::min(hi, hi2);
  if (!(hi > lo))
    return std::numeric_limits<double>::infinity();
  double range_lo = 1e300, range_hi = -1e300, diff = 0.0;
  for (double v : a.psi_drain)
    range_lo = std::min(range_lo, v), range_hi = std::max(range_hi, v);
  for (double v : a.psi_wet)
    range_lo = std::min(range_lo, v), range_hi = std::max(range_hi, v);
  const int n = 50;
  for (int k = 0; k <= n; ++k) {
    const double s = lo + (hi - lo) * k / n;
    const double dd =
        branch_value(a.S_drain, a.psi_drain, s) - branch_value(b.S_drain, b.psi_drain, s);
    const double dw = branch_value(a.S_wet, a.psi_wet, s) - branch_value(b.S_wet, b.psi_wet, s);
    if (std::isfinite(dd))
      diff = std::max(diff, std::abs(dd));
    if (std::isfinite(dw))
      diff = std::max(diff, std::abs(dw));
  }
  return diff / std::max(range_hi - range_lo, 1e-300);
}

Loop curve_loop_or(const Loop& rows, const std::vector<StepRecord>* curve, bool& from_curve) {
  from_curve = false;
  if (!curve)
    return rows;
  const auto range = [](const std::vector<double>& S) {
    if (S.empty())
      return std::pair{0.0, -1.0};
    const auto [lo, hi] = std::minmax_element(S.begin(), S.end());
    return std::pair{*lo, *hi};
  };
  Loop c = extract_loop(*curve, rows.cycle);
  if (c.S_drain.size() < 2 || c.S_wet.size() < 2 || range(c.S_drain) != range(rows.S_drain) ||
      range(c.S_wet) != range(rows.S_wet))
    return rows;
  from_curve = true;
  return c;
}

ScanController::ScanController(transport::FlowProblem& flow, transport::TimeStepper& stepper,
                               const ScanParams& params, double d_mean, double gamma)
    : flow_(flow), stepper_(stepper), params_(params), d_mean_(d_mean), gamma_(gamma) {}

void ScanController::apply_loading() {
  transport::Loading L;
  L.phase = state_.phase;
  if (params_.loading == "boundary") {
    L.mode = transport::Loading::Mode::FixedFlux;
    L.delta_p = params_.delta_p;
  } else if (params_.loading == "reservoir") {
    L.mode = transport::Loading::Mode::Reservoir;
    L.psi_reservoir = state_.phase == transport::Phase::Wetting ? params_.psi_wet : params_.psi_dry;
  } else {
    L.mode = transport::Loading::Mode::Homogeneous;
    if (!(state_.rate_volume > 0.0))
      state_.rate_volume = params_.rate * flow_.sample_state().void_volume;
    L.rate = state_.rate_volume;
  }
  flow_.set_loading(L);
  state_now_valid_ = false; // the boundary rate depends on the loading
}

StepRecord ScanController::sample_record(const transport::SampleState& s, double time,
                                         double inflow) const {
  // Nothing non-finite reaches retention.csv, its curve or a snapshot.
  for (double v : {s.water, s.saturation, s.psi, s.boundary_rate, inflow, time})
    if (!std::isfinite(v))
      throw RunError("non-finite sample numbers at t = " + std::to_string(time) +
                     " (water, S_r, suction or inflow)");
  StepRecord r;
  r.time = time;
  r.phase = state_.phase;
  r.cycle = state_.cycle;
  r.Sr = s.saturation;
  r.psi = s.psi;
  r.psi_bar = water::normalised_suction(s.psi, d_mean_, gamma_);
  r.Theta = s.water / s.cell_volume;
  r.water = s.water;
  r.inflow_cumulative = inflow;
  return r;
}

StepRecord ScanController::record(const transport::TimeStepper::Trial* trial) {
  state_now_ = flow_.sample_state();
  state_now_valid_ = true;
  StepRecord r = sample_record(state_now_, stepper_.state().time, flow_.inflow_cumulative());
  if (trial) {
    r.dt = trial->dt;
    r.snes_its = trial->result.snes_iterations;
    r.ksp_its = trial->result.ksp_iterations;
  }
  if (annotate_)
    annotate_(r, state_now_);
  return r;
}

namespace {

/// Why the saturation stopped changing before the turning point `target`, and what to change.
std::string stall_message(const ScanParams& params, transport::Phase phase, const StepRecord& r,
                          double target) {
  char text[512];
  if (params.loading == "reservoir") {
    // The sample is in equilibrium with the reservoir: its suction is the reservoir's, and the
    // saturation that goes with it lies inside the window.
    const bool wetting = phase == transport::Phase::Wetting;
    const double psi_res = wetting ? params.psi_wet : params.psi_dry;
    std::snprintf(
        text, sizeof text,
        "reservoir loading: the sample came to equilibrium with the reservoir at S_r = %.4f "
        "(psi = %.4g, the reservoir's -load_psi_%s %.4g) before the turning point S_r = %.4g; "
        "%s -load_psi_%s beyond the suction of S_r = %.4g",
        r.Sr, r.psi, wetting ? "wet" : "dry", psi_res, target, wetting ? "lower" : "raise",
        wetting ? "wet" : "dry", target);
  } else {
    std::snprintf(
        text, sizeof text,
        "the sample saturation stopped changing at S_r = %.4f under %s loading before the "
        "turning point S_r = %.4g (no bridges at the driven boundary?)",
        r.Sr, params.loading.c_str(), target);
  }
  return text;
}

} // namespace

namespace {

/// The sample's S_r at the end of the solved step `trial` from the committed state `s`.
double saturation_after(const transport::SampleState& s,
                        const transport::TimeStepper::Trial& trial) {
  return (s.water + trial.result.boundary_in) / s.void_volume;
}

} // namespace

void ScanController::curve_points(const transport::SampleState& s,
                                  const transport::TimeStepper::Trial& trial) {
  const double S0 = s.saturation, S1 = saturation_after(s, trial);
  if (!(std::abs(S1 - S0) > 0.0))
    return;
  const double h = curve_dSr_;
  const double up = S1 > S0 ? 1.0 : -1.0;
  // Multiples k h strictly inside (S0, S1), a margin of 1e-9 h from either end (those points
  // are the steps' own records).
  const double margin = 1e-9 * h;
  const double lo = std::min(S0, S1) + margin, hi = std::max(S0, S1) - margin;
  const long k_lo = static_cast<long>(std::ceil(lo / h)),
             k_hi = static_cast<long>(std::floor(hi / h));
  for (long n = 0; n <= k_hi - k_lo; ++n) {
    const long k = up > 0 ? k_lo + n : k_hi - n;
    const double tau = (static_cast<double>(k) * h - S0) / (S1 - S0);
    const StepRecord r = within_record(tau, trial);
    curve_records_.push_back(r);
    on_curve_(r);
  }
}

void ScanController::stage_points(const transport::SampleState& s,
                                  const transport::TimeStepper::Trial& trial) {
  const double S0 = s.saturation, S1 = saturation_after(s, trial);
  if (!(std::abs(S1 - S0) > 0.0))
    return;
  // (τ, stage) of the stages in (S0, S1] (or [S1, S0)), in the order S_r passes them; the
  // run's first step also takes a stage its initial state is on.
  const bool first = stepper_.state().steps == 0;
  std::vector<std::pair<double, double>> passed;
  for (const double st : stages_) {
    const double tau = (st - S0) / (S1 - S0);
    if ((tau > 0.0 || (first && tau == 0.0)) && tau <= 1.0)
      passed.emplace_back(tau, st);
  }
  std::sort(passed.begin(), passed.end());
  for (const auto& [tau, st] : passed)
    on_stage_(within_record(tau, trial), st);
}

StepRecord ScanController::within_record(double tau, const transport::TimeStepper::Trial& trial) {
  return sample_record(flow_.sample_within_step(tau), stepper_.state().time + tau * trial.dt,
                       flow_.inflow_cumulative() + tau * trial.result.boundary_in);
}

void ScanController::run(const StepHook& on_step, const TurnHook& on_turn) {
  apply_loading();
  if (records_.empty()) {
    records_.push_back(record(nullptr));
    if (curve_dSr_ > 0.0)
      curve_records_.push_back(records_.back());
    on_step(records_.back());
  } else if (curve_dSr_ > 0.0 && curve_records_.empty()) {
    curve_records_.push_back(records_.back()); // a restart: the curve starts at its state
  }
  const double tol = params_.land_tolerance;
  for (;;) {
    if (!state_now_valid_) {
      state_now_ = flow_.sample_state();
      state_now_valid_ = true;
    }
    const transport::SampleState s = state_now_;
    const bool wetting = state_.phase == transport::Phase::Wetting;
    const double sense = transport::sign(state_.phase); // +1 S_r rises to S_max, −1 falls to S_min
    const double target = wetting ? params_.S_max : params_.S_min;
    if (sense * (s.saturation - target) >= -tol) {
      // Turning point reached.
      on_turn(records_.back());
      if (wetting && state_.cycle >= 1) {
        // Loop `cycle` (its drainage then this wetting) is complete.
        if (state_.cycle >= params_.cycles) {
          stop_reason_ = "cycles";
          return;
        }
        if (params_.loop_tolerance > 0 && state_.cycle >= 2) {
          // Read off the curve where it holds both loops (the rows' straight lines between
          // long steps differ from loop to loop by more than the loops do).
          const Loop rows_a = extract_loop(records_, state_.cycle),
                     rows_b = extract_loop(records_, state_.cycle - 1);
          const std::vector<StepRecord>* c = curve_dSr_ > 0.0 ? &curve_records_ : nullptr;
          bool curve_a = false, curve_b = false;
          const Loop a = curve_loop_or(rows_a, c, curve_a), b = curve_loop_or(rows_b, c, curve_b);
          const bool curve = curve_a && curve_b;
          const double change = curve ? loop_change(a, b) : loop_change(rows_a, rows_b);
          loop_comparisons_.push_back({state_.cycle, change, curve});
          if (change < params_.loop_tolerance) {
            stop_reason_ = "converged";
            return;
          }
        }
      }
      if (wetting && params_.cycles == 0) {
        stop_reason_ = "cycles";
        return;
      }
      if (wetting)
        ++state_.cycle; // a drainage starts the next loop
      state_.phase = transport::opposite(state_.phase);
      // The reversal changes every angle's sense at once: restart the step control.
      auto st = stepper_.state();
      st.dt = std::min(st.dt, params_.dt_after_turn);
      stepper_.set_state(st);
      state_.rate_volume = 0.0; // the new branch's rate, from the void volume now
      apply_loading();
      continue;
    }
    if (stepper_.state().time > params_.max_time) {
      stop_reason_ = "time";
      return;
    }
    // Time to the turning point at the present rate; land on it (secant) without overshoot.
    const double rate = s.boundary_rate / s.void_volume;
    double dt_limit = std::numeric_limits<double>::infinity();
    if (rate * sense > 0)
      dt_limit = (target - s.saturation) / rate;
    transport::TimeStepper::Trial trial;
    for (int attempt = 0;; ++attempt) {
      trial = stepper_.try_step(dt_limit);
      const double S_trial = saturation_after(s, trial);
      const double over = sense * (S_trial - target);
      if (over <= tol || attempt >= 30)
        break;
      stepper_.reject();
      const double dS = S_trial - s.saturation;
      dt_limit = trial.dt * std::clamp((target - s.saturation) / dS, 0.05, 0.999);
    }
    if (curve_dSr_ > 0.0 && on_curve_)
      curve_points(s, trial);
    if (!stages_.empty() && on_stage_)
      stage_points(s, trial);
    stepper_.accept(trial);
    if (after_accept_)
      after_accept_(trial.dt);
    records_.push_back(record(&trial));
    if (curve_dSr_ > 0.0)
      curve_records_.push_back(records_.back());
    // Counted before on_step, which may stop the run and snapshot this state.
    state_.stalled = std::abs(records_.back().Sr - s.saturation) < 1e-14 ? state_.stalled + 1 : 0;
    on_step(records_.back());
    if (state_.stalled > 200)
      throw RunError(stall_message(params_, state_.phase, records_.back(), target));
  }
}

} // namespace wetpack::scene
