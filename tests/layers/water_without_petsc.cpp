// Proof that the water laws and the PETSc-free core need neither PETSc, MPI nor HDF5: this
// program is compiled together with src/core/ (minus core_petsc's files) and src/water/ by
// the plain system compiler, with no include path but include/ (tests/layers/CMakeLists.txt).
// It checks one Soulié et al. (2006) bridge force against its closed form (paper eq. 2,
// header of water/capillary_force.hpp) and that the default water parameters validate.
#include <cmath>
#include <cstdio>
#include <numbers>

#include "wetpack/core/error.hpp"
#include "wetpack/water/capillary_force.hpp"
#include "wetpack/water/water_params.hpp"

int main() {
  const double R_i = 1.0, R_j = 0.8, gap = 0.05, V = 0.01, gamma = 0.01, theta = 0.3;
  const double v = V / (R_i * R_i * R_i); // R2 = max(R_i, R_j) = 1
  const double a = -1.1 * std::pow(v, -0.53);
  const double b = (-0.148 * std::log(v) - 0.96) * theta * theta - 0.0082 * std::log(v) + 0.48;
  const double c = 0.0018 * std::log(v) + 0.078;
  const double expected =
      std::numbers::pi * gamma * std::sqrt(R_i * R_j) * (c + std::exp(a * gap / R_i + b));
  const double F = wetpack::water::soulie_force(R_i, R_j, gap, V, gamma, theta).F;
  if (!(std::abs(F - expected) <= 1e-12 * expected)) {
    std::printf("soulie_force %.17g, closed form %.17g\n", F, expected);
    return 1;
  }
  try {
    wetpack::water::validate(wetpack::water::WaterParams{});
  } catch (const wetpack::InputError& e) {
    std::printf("default water parameters refused: %s\n", e.what());
    return 1;
  }
  std::printf("Soulie force %.6g without PETSc, MPI or HDF5\n", F);
  return 0;
}
