// Capillary and air stress tensors, paper eq. (6); see stress.hpp.
#include "wetpack/water/stress.hpp"

namespace wetpack::water {

StressTensor capillary_stress(double V, std::span<const StressBridge> bridges) {
  StressTensor s = StressTensor::Zero();
  for (const StressBridge& b : bridges) {
    const Eigen::Vector3d n(b.n.x, b.n.y, b.n.z);
    s.noalias() += (-b.share * b.F * b.ell / V * n) * n.transpose();
  }
  return s;
}

StressTensor air_stress(double sum_du_V_cell, double V) {
  return StressTensor::Identity() * (sum_du_V_cell / V);
}

} // namespace wetpack::water
