// Capillary and air stress tensors, paper eq. (6); see stress.hpp.
#include "wetpack/water/stress.hpp"

namespace wetpack::water {

Tensor3 capillary_stress(double V, std::span<const StressBridge> bridges) {
  Tensor3 s{};
  for (const StressBridge& b : bridges) {
    const double f = -b.share * b.F * b.ell / V;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        s[3 * r + c] += f * b.n[r] * b.n[c];
  }
  return s;
}

Tensor3 air_stress(double sum_du_V_cell, double V) {
  const double p = sum_du_V_cell / V;
  return {p, 0.0, 0.0, 0.0, p, 0.0, 0.0, 0.0, p};
}

double trace(const Tensor3& s) {
  return s[0] + s[4] + s[8];
}

double mean_stress(const Tensor3& s) {
  return -trace(s) / 3.0;
}

} // namespace wetpack::water
