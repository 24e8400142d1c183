// Small helpers shared by the transport verification tests.
#pragma once
#include <petscvec.h>

#include <numeric>
#include <random>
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

/// Water of every owned cell at a saturation drawn uniformly in [lo, hi) (seeded).
inline std::vector<double> random_saturation_water(const geometry::CellGraph& g, double lo,
                                                   double hi, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<double> V(g.n_owned);
  for (std::size_t i = 0; i < g.n_owned; ++i)
    V[i] = u(rng) * g.void_volume[i];
  return V;
}

} // namespace wetpack::test
