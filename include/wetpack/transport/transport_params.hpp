// Parameters of the water transport (MODEL.md §4) and of its time stepping.
#pragma once
#include <string>

#include "wetpack/core/options.hpp"
#include "wetpack/transport/flux_limits.hpp"

namespace wetpack::transport {

/// How the implicit solve keeps every cell saturation strictly inside (0, 1).
enum class BoundStrategy {
  PreCheck, ///< line-search pre-check truncating the Newton update (PFLOTRAN style; default)
  VI        ///< SNESVI bounds (vinewtonrsls) strictly inside (0, 1)
};

/// Flux law and time-stepping controls. Units: the paper's dimensionless units.
struct TransportParams {
  double K0 = 5.0;                 ///< conductivity per unit wet area
  double rho_g = 0.0;              ///< ρ g (0: no gravity, Table 1)
  std::string scheme = "implicit"; ///< implicit (backward Euler + SNES) | explicit (forward Euler)
  BoundStrategy bounds = BoundStrategy::PreCheck;
  double bound_margin = 1e-6; ///< S kept in [margin, 1 − margin] by the VI bounds
  double fraction_to_boundary =
      0.9; ///< pre-check: the update covers at most this share of the way to a bound
  /// pre-check: an update carrying a cell across S_rc goes at most this share of the air
  /// region's width (in the unknown) past it (0: no such chop)
  double chop_air = 0.1;
  double dt_initial = 0.1;
  double dt_min = 1e-8;
  /// The step control since the seventeenth session (README "The retention curve between
  /// steps"): the curve inside the steps (-output_curve_dSr) carries the accuracy, so the
  /// sample limit went and the steps grew; 0.1, 500 and 0.035 before.
  double dt_max = 2000.0;
  double target_dS = 0.3; ///< aim at this max |ΔS_i| per step (README "Speed against accuracy")
  /// and at most this |ΔS_r| of the sample per step (0: no such limit)
  double target_dSr = 0.0;
  int hard_iterations = 8; ///< a step needing more Newton iterations shrinks the next one
  int max_retries = 16;    ///< halvings of Δt after a diverged solve before giving up
  bool predictor = true;   ///< initial Newton guess by extrapolating the last step
  /// Time discretisation of the implicit step: "be" (backward Euler) or "bdf2" (variable-step
  /// BDF2 from the last step's change; backward Euler where that memory is dropped). The
  /// option's default "auto" is resolved by the application: bdf2 with frozen grains, be with
  /// moving ones.
  std::string time_scheme = "bdf2";
  bool adapt =
      true; ///< false: every step is dt_initial (shortened only to land on a turning point)
  FluxLimits limits; ///< the authors' limiters as smooth flux limiters (capdem scene)
  /// Assembly of J = I − Δt (G·D + H): "product" (matrices G, D, H and MatMatMult), "direct"
  /// (into J's values, any rank count; on one rank bit for bit the product's, on several equal
  /// to rounding), "auto" (direct).
  std::string jacobian = "auto";
  /// J's pattern (either assembly): "formable" (the faces whose gap allows a bridge,
  /// fixed while the grains are frozen: the other faces' entries are zero whatever the water)
  /// or "all" (every face: what moving grains need, as their gaps change and bridges are
  /// carried onto new faces). The option's default "auto" is resolved by the application:
  /// formable with frozen grains, all with moving ones.
  std::string jacobian_pattern = "all";
  /// Preconditioner reuse across the Newton iterations of a step (built at its first): rebuilt
  /// when the last linear solve needed more than this many times the Krylov iterations of the
  /// first one after the last rebuild (or failed); 0: rebuilt as PETSc's lag options say.
  double pc_reuse = 2.0;
  /// The matrix the preconditioner is built on: "full" (J itself) or "faces" (J's entries on
  /// the face graph, 15 instead of 71 per row: its neighbours-of-neighbours left out).
  std::string pc_matrix = "full";
  /// The implicit solve's unknown per cell: "volume" (V) or "air" (above S_rc a variable
  /// linear in the entrapped-air pressure; primary_variable.hpp).
  std::string primary = "air";
  /// Results the same bit for bit on any rank count: each Newton step's linear system solved
  /// whole on every rank (PCREDUNDANT, LU in grain-id order; grain_ordering.hpp). PETSc
  /// options given for the solver still override it. For checks across rank counts.
  bool reproducible = false;
};

/// Reads the transport options (-transport_*, -dt_*), validated.
TransportParams read_transport_params(OptionReader& opts);

} // namespace wetpack::transport
