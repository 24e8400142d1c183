// Rows of a file table keyed by grain id, read in one contiguous block per rank and sent to the
// ranks that own those grains, so that a restart holds O(N/P) rows per rank instead of the
// whole table (the coupled-mechanics part of a snapshot, /mech, and the positions of its
// geometry file). The owner of an id is found through the rendezvous by id mod P
// (core/rendezvous.hpp): every rank registers its owned ids there, and the reader of a row
// asks for the row's id. All-to-all exchanges of O(N/P) entries per rank.
#pragma once
#include <mpi.h>

#include <cstdint>
#include <cstring>
#include <span>
#include <type_traits>
#include <vector>

#include "wetpack/core/collective.hpp"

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
  std::vector<std::vector<char>> out(static_cast<std::size_t>(size));
  for (std::size_t k = 0; k < rows.size(); ++k)
    if (dest[k] >= 0) {
      const char* b = reinterpret_cast<const char*>(&rows[k]);
      out[static_cast<std::size_t>(dest[k])].insert(out[static_cast<std::size_t>(dest[k])].end(), b,
                                                    b + sizeof(Row));
    }
  std::vector<Row> got;
  for (const std::vector<char>& in : exchange_bytes(comm, out)) { // in the senders' rank order
    const std::size_t at = got.size(), n = in.size() / sizeof(Row);
    if (n == 0)
      continue; // no memcpy with null pointers (an empty exchange)
    got.resize(at + n);
    std::memcpy(static_cast<void*>(got.data() + at), in.data(), n * sizeof(Row));
  }
  return got;
}

} // namespace wetpack::mech
