// Private helper of wetpack::io: make a check done on rank 0 (file-system state) collective,
// so that every rank throws the same exception or none does (no rank left in a collective).
#pragma once
#include <mpi.h>

#include <string>

namespace wetpack::io::detail {

/// Broadcasts rank 0's `status` (0 = fine) and `message`; throws E(message) on every rank of
/// `comm` if the status is non-zero. Collective.
template <class E> void throw_if_root_failed(MPI_Comm comm, int status, std::string message) {
  MPI_Bcast(&status, 1, MPI_INT, 0, comm);
  if (status == 0)
    return;
  int len = static_cast<int>(message.size());
  MPI_Bcast(&len, 1, MPI_INT, 0, comm);
  message.resize(static_cast<std::size_t>(len));
  MPI_Bcast(message.data(), len, MPI_CHAR, 0, comm);
  throw E(message);
}

/// True on every rank iff `local_ok` is true on every rank of `comm`. Collective.
inline bool all_ranks_ok(MPI_Comm comm, bool local_ok) {
  int ok = local_ok ? 1 : 0, all = 0;
  MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, comm);
  return all == 1;
}

} // namespace wetpack::io::detail
