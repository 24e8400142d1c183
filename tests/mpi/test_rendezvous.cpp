// The rendezvous by key (1, 2 and 3 ranks): every record reaches the one rank that asks for
// its key, in the order of the offering ranks and then of their offers; keys nobody asks for
// are counted; a rank holds only its own records and requests.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <cstdint>
#include <vector>

#include "wetpack/core/rendezvous.hpp"

using namespace wetpack;

namespace {

struct Record {
  std::int64_t from_rank, index;
  double value;
};

} // namespace

TEST_CASE("rendezvous: each asker gets every record of its keys, in offering order",
          "[mpi][rendezvous]") {
  const MPI_Comm comm = MPI_COMM_WORLD;
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  constexpr std::int64_t n_keys = 200;
  // Key k is offered (k % 3) times by each rank whose number divides k + 1 (so some keys come
  // from several ranks, some from none), and asked for by rank (k * 7) % size; keys at or above
  // n_keys - 5 are offered but asked by nobody.
  std::vector<std::int64_t> keys;
  std::vector<Record> offers;
  for (std::int64_t k = 0; k < n_keys; ++k)
    if ((k + 1) % (rank + 1) == 0)
      for (std::int64_t c = 0; c < k % 3; ++c) {
        keys.push_back(k);
        offers.push_back({rank, static_cast<std::int64_t>(offers.size()), 0.5 * k + c});
      }
  std::vector<std::int64_t> wanted;
  for (std::int64_t k = n_keys - 6; k >= 0; --k) // asked in reverse order
    if ((k * 7) % size == rank)
      wanted.push_back(k);
  RendezvousReport report;
  const auto got = rendezvous_fetch<Record>(comm, keys, offers, wanted, &report);
  REQUIRE(got.size() == wanted.size());
  int wrong = 0;
  for (std::size_t w = 0; w < wanted.size(); ++w) {
    const std::int64_t k = wanted[w];
    std::size_t expected = 0;
    std::int64_t last_rank = -1;
    for (int q = 0; q < size; ++q)
      if ((k + 1) % (q + 1) == 0)
        expected += static_cast<std::size_t>(k % 3);
    wrong += got[w].size() != expected;
    for (std::size_t c = 0; c < got[w].size(); ++c) {
      const Record& r = got[w][c];
      wrong += r.from_rank < last_rank; // offering ranks in order
      const std::int64_t copy = static_cast<std::int64_t>(c) % (k % 3 == 0 ? 1 : k % 3);
      wrong += r.value != 0.5 * k + copy; // offers of one rank in their order
      last_rank = r.from_rank;
    }
  }
  MPI_Allreduce(MPI_IN_PLACE, &wrong, 1, MPI_INT, MPI_SUM, comm);
  CHECK(wrong == 0);
  // The unclaimed keys n_keys - 5 .. n_keys - 1: (k % 3) offers from each rank dividing k + 1.
  std::int64_t unclaimed = 0, largest = -1;
  for (std::int64_t k = n_keys - 5; k < n_keys; ++k)
    for (int q = 0; q < size; ++q)
      if ((k + 1) % (q + 1) == 0 && k % 3 > 0) {
        unclaimed += k % 3;
        largest = k;
      }
  CHECK(report.unclaimed == unclaimed);
  CHECK(report.unclaimed_key == largest);
}
