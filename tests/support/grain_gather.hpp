// Test helper (MPI cases): every rank's owned grains gathered on every rank, sorted by id, so
// that a distributed run can be compared with a serial one, bit for bit.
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

/// Every rank's records (trivially copyable), concatenated in rank order, on every rank.
template <class T> std::vector<T> allgather_records(MPI_Comm comm, const std::vector<T>& mine) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  int n = static_cast<int>(mine.size() * sizeof(T));
  std::vector<int> counts(size), displs(size, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int k = 1; k < size; ++k)
    displs[k] = displs[k - 1] + counts[k - 1];
  std::vector<T> all((displs[size - 1] + counts[size - 1]) / sizeof(T));
  MPI_Allgatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), displs.data(), MPI_BYTE,
                 comm);
  return all;
}

inline std::vector<GrainState> gather_grains(MPI_Comm comm, const dem::Particles& p) {
  std::vector<GrainState> mine;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    mine.push_back({p.id[i], p.x[i], p.v[i], p.omega[i]});
  std::vector<GrainState> all = allgather_records(comm, mine);
  std::sort(all.begin(), all.end(),
            [](const GrainState& a, const GrainState& b) { return a.id < b.id; });
  return all;
}

/// True when both lists hold the same grains with bit-identical positions, velocities, spins.
inline bool bit_identical(const std::vector<GrainState>& a, const std::vector<GrainState>& b) {
  if (a.size() != b.size())
    return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k].id != b[k].id)
      return false;
    for (int c = 0; c < 3; ++c)
      if (a[k].x[c] != b[k].x[c] || a[k].v[c] != b[k].v[c] || a[k].omega[c] != b[k].omega[c])
        return false;
  }
  return true;
}

} // namespace wetpack::test
