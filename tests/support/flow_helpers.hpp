// Small helpers shared by the transport verification tests.
#pragma once
#include <petscvec.h>

#include <numeric>
#include <vector>

#include "wetpack/transport/flow_problem.hpp"

namespace wetpack::test {

/// The committed water of the owned cells.
inline std::vector<double> owned_water(const transport::FlowProblem& flow) {
  const PetscScalar* a = nullptr;
  PetscInt n = 0;
  VecGetLocalSize(flow.water(), &n);
  VecGetArrayRead(flow.water(), &a);
  std::vector<double> v(a, a + n);
  VecRestoreArrayRead(flow.water(), &a);
  return v;
}

/// Σ of a vector, in order.
inline double total(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0);
}

} // namespace wetpack::test
