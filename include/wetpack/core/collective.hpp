// Collective pass/fail checks: every rank learns whether any rank failed, and the message
// of the lowest failing rank, so that all ranks throw the same error and rank 0 prints it.
#pragma once
#include <mpi.h>

#include <string>
#include <vector>

#include "wetpack/core/error.hpp"

namespace wetpack {

/// True when every rank passes `local_ok`; collective on `comm`.
bool all_ok(MPI_Comm comm, bool local_ok);

/// Throws InputError(message) on every rank when any rank has `local_ok == false`.
/// The message of the lowest failing rank is used, so the line printed by rank 0 names it.
void require_collective(MPI_Comm comm, bool local_ok, const std::string& message);

/// The message of the lowest rank with `local_ok == false`, on every rank, or "" when every
/// rank passes; collective on `comm`. For failures that are not input errors (RunError).
std::string collective_failure(MPI_Comm comm, bool local_ok, const std::string& message);

/// All-to-all of byte buffers: `out[q]` goes to rank q, and the result's [q] is what rank q
/// sent here. One MPI_Alltoall of the sizes (O(P) integers per rank) and one MPI_Alltoallv of
/// the data; for sparse patterns with a few peers a neighbour exchange would be cheaper.
/// `out` has one buffer per rank. Collective on `comm`.
std::vector<std::vector<char>> exchange_bytes(MPI_Comm comm,
                                              const std::vector<std::vector<char>>& out);

} // namespace wetpack
