// The flux laws of the water transport (MODEL.md §4 eq. 10, §5), written once and used by the
// residual, the Jacobian and the explicit scheme:
//
//   internal / reservoir:  Q = (K0 A / ℓ) [ (ψ_i − ψ_j) − ρg Δz ],   Δz = z_i − z_j,
//   fixed flux:            Q = s K0 A Δp                             (s = +1 in, −1 out),
//
// Q is the water flux into cell i [volume/time]. Pure functions: no PETSc, MPI or I/O.
#pragma once

namespace wetpack::transport {

/// A face flux and its derivatives in the suctions of the face's two sides and in the
/// conduction area (the area's own dependence on the water is the caller's: dA/dV_w).
struct FaceFlux {
  double Q = 0.0;         ///< flux into cell i [volume/time]
  double dQ_dpsi_i = 0.0; ///< ∂Q/∂ψ_i [volume/(pressure time)]
  double dQ_dpsi_j = 0.0; ///< ∂Q/∂ψ_j
  double dQ_dA = 0.0;     ///< ∂Q/∂A [length/time]
};

/// Darcy-type flux through a wet area A between centres a distance ℓ apart (eq. 10, signs of
/// MODEL.md §4): water flows toward higher suction and downward. K0 per unit wet area and
/// time [1/(pressure time)], ρg [pressure/length], Δz = z_i − z_j [length].
inline FaceFlux water_flux(double K0, double A, double ell, double psi_i, double psi_j,
                           double rho_g, double dz) {
  const double drive = psi_i - psi_j - rho_g * dz;
  const double K = K0 * A / ell;
  return {K * drive, K, -K, K0 / ell * drive};
}

/// The authors' fixed boundary flux K0 A Δp (no 1/ℓ, MODEL.md §5) with sign s (+1 into the
/// cell, −1 out of it); it depends on the state only through A.
inline FaceFlux fixed_flux(double K0, double A, double delta_p, int s) {
  return {s * K0 * A * delta_p, 0.0, 0.0, s * K0 * delta_p};
}

} // namespace wetpack::transport
