// Entrapped-air pressure of a cell, paper eq. (4) (MODEL.md §3):
//
//   Δu = u_a (S − S_rc) / (1 − S)   for S > S_rc,   Δu = 0 otherwise,
//
// from the ideal gas law with the trapped air volume V_0 = (1 − S_rc) V_void. Dimensionless
// pressure units (u_a = 0.01 in Table 1).
#pragma once

namespace wetpack::water {

/// Relative air pressure Δu = u_p^a − u^a and its derivative with respect to S.
struct AirPressure {
  double du = 0.0;     ///< Δu [pressure]
  double ddu_dS = 0.0; ///< ∂Δu/∂S = u_a (1 − S_rc) / (1 − S)² above S_rc, 0 below
};

/// Eq. (4). Defined for S < 1. Behaviour at S ≥ 1 (when S > S_rc): returns du = ddu_dS =
/// +infinity (the air pressure diverges; no exception, so a Newton line search sees an
/// infinite residual and cuts the step). The transport keeps every S_i < 1.
/// At S = S_rc exactly the left branch (0, derivative 0) is returned.
/// Precondition: 0 < S_rc < 1, u_a ≥ 0.
AirPressure entrapped_air_pressure(double S, double S_rc, double u_a);

} // namespace wetpack::water
