// Test helper (MPI cases): every rank's owned grains gathered on every rank, sorted by id, so
// that a distributed run can be compared with a serial one.
#pragma once
#include <mpi.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "wetpack/dem/particles.hpp"

namespace wetpack::test {

struct GrainState {
  std::int64_t id;
  Vec3 x, v, omega;
};

inline std::vector<GrainState> gather_grains(MPI_Comm comm, const dem::Particles& p) {
  std::vector<GrainState> mine;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    mine.push_back({p.id[i], p.x[i], p.v[i], p.omega[i]});
  int size = 1;
  MPI_Comm_size(comm, &size);
  int n = static_cast<int>(mine.size() * sizeof(GrainState));
  std::vector<int> counts(size), displs(size, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int k = 1; k < size; ++k)
    displs[k] = displs[k - 1] + counts[k - 1];
  std::vector<GrainState> all((displs[size - 1] + counts[size - 1]) / sizeof(GrainState));
  MPI_Allgatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), displs.data(), MPI_BYTE,
                 comm);
  std::sort(all.begin(), all.end(),
            [](const GrainState& a, const GrainState& b) { return a.id < b.id; });
  return all;
}

} // namespace wetpack::test
