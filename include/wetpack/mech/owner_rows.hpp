// Rows of a file table keyed by grain id, read in one contiguous block per rank and sent to the
// ranks that own those grains, so that a restart holds O(N/P) rows per rank instead of the
// whole table (the coupled-mechanics part of a snapshot, /mech, and the positions of its
// geometry file). The owner of an id is found through a directory distributed by id mod P:
// every rank registers its owned ids there, and the reader of a row asks the directory rank
// of the row's id. Three all-to-all exchanges, each of O(N/P) entries per rank.
#pragma once
#include <mpi.h>

#include <cstdint>
#include <cstring>
#include <span>
#include <type_traits>
#include <vector>

namespace wetpack::mech {

/// Rows [begin, end) of a table of `n` rows that rank `rank` of `size` reads: the rank-th of
/// `size` equal contiguous blocks.
struct RowBlock {
  std::int64_t begin = 0, end = 0;
};
RowBlock row_block(std::int64_t n, int rank, int size);

/// For every id of `queried` (the rows this rank read), the rank whose `owned` holds it, or −1
/// when no rank owns it. `owned` ids must be unique across ranks. Collective.
std::vector<int> owners_of(MPI_Comm comm, std::span<const std::int64_t> owned,
                           std::span<const std::int64_t> queried);

/// Sends rows[k] to rank dest[k] (dest −1: dropped) and returns the rows this rank receives, in
/// the order of the sending ranks and, within one sender, of `rows` (so rows read in file order
/// stay in file order). Row must be trivially copyable. Collective.
template <class Row>
std::vector<Row> send_rows(MPI_Comm comm, std::span<const int> dest, std::span<const Row> rows) {
  static_assert(std::is_trivially_copyable_v<Row>);
  int size = 1;
  MPI_Comm_size(comm, &size);
  std::vector<int> send_count(size, 0), send_displ(size, 0), recv_count(size, 0),
      recv_displ(size, 0);
  for (const int d : dest)
    if (d >= 0)
      send_count[d] += static_cast<int>(sizeof(Row));
  for (int q = 1; q < size; ++q)
    send_displ[q] = send_displ[q - 1] + send_count[q - 1];
  std::vector<char> send(static_cast<std::size_t>(send_displ[size - 1] + send_count[size - 1]));
  std::vector<int> fill = send_displ;
  for (std::size_t k = 0; k < rows.size(); ++k)
    if (dest[k] >= 0) {
      std::memcpy(send.data() + fill[dest[k]], &rows[k], sizeof(Row));
      fill[dest[k]] += static_cast<int>(sizeof(Row));
    }
  MPI_Alltoall(send_count.data(), 1, MPI_INT, recv_count.data(), 1, MPI_INT, comm);
  for (int q = 1; q < size; ++q)
    recv_displ[q] = recv_displ[q - 1] + recv_count[q - 1];
  const std::size_t bytes = static_cast<std::size_t>(recv_displ[size - 1] + recv_count[size - 1]);
  std::vector<Row> out(bytes / sizeof(Row));
  MPI_Alltoallv(send.data(), send_count.data(), send_displ.data(), MPI_BYTE, out.data(),
                recv_count.data(), recv_displ.data(), MPI_BYTE, comm);
  return out;
}

} // namespace wetpack::mech
