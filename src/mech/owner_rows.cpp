// Rows keyed by grain id sent to the owners of the grains (owner_rows.hpp).
#include "wetpack/mech/owner_rows.hpp"

#include "wetpack/core/rendezvous.hpp"

namespace wetpack::mech {

RowBlock row_block(std::int64_t n, int rank, int size) {
  return {n * rank / size, n * (rank + 1) / size};
}

std::vector<int> owners_of(MPI_Comm comm, std::span<const std::int64_t> owned,
                           std::span<const std::int64_t> queried) {
  // The owned ids registered with the rendezvous ranks (id mod P), each with its rank.
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  const std::vector<int> mine(owned.size(), rank);
  const auto found = rendezvous_fetch<int>(comm, owned, std::span<const int>(mine), queried);
  std::vector<int> owner(queried.size(), -1);
  for (std::size_t k = 0; k < queried.size(); ++k)
    if (!found[k].empty())
      owner[k] = found[k].front();
  return owner;
}

} // namespace wetpack::mech
