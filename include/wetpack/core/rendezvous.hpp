// Records found by key without a global map: every record offered for key k and every request
// for k go to the rendezvous rank k mod P, which hands the records to the rank that asked. No
// rank holds more than its own records and requests (plus O(P) counts), so a distributed
// read or a redistribution by owner costs O(N/P) per rank. Used by the transport state's move
// to new owners and by the snapshot reader.
#pragma once
#include <mpi.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "wetpack/core/collective.hpp"

namespace wetpack {

/// What a rendezvous could not place: records whose key nobody asked for (their number and one
/// such key, the same on every rank).
struct RendezvousReport {
  std::int64_t unclaimed = 0;
  std::int64_t unclaimed_key = -1;
};

/// For each key of `wanted`, every record offered for it by any rank, in the order of the
/// offering ranks and then of their offers. A key may be asked for by several ranks (or twice
/// by one): each ask gets all its records. `keys[k]` is the key of `offers[k]`. T is trivially
/// copyable. Collective.
template <class T>
std::vector<std::vector<T>>
rendezvous_fetch(MPI_Comm comm, std::span<const std::int64_t> keys, std::span<const T> offers,
                 std::span<const std::int64_t> wanted, RendezvousReport* report = nullptr) {
  static_assert(std::is_trivially_copyable_v<T>);
  int size = 1;
  MPI_Comm_size(comm, &size);
  auto home = [size](std::int64_t key) {
    return static_cast<std::size_t>((key % size + size) % size);
  };
  auto put = [](std::vector<char>& out, const void* data, std::size_t n) {
    const char* b = static_cast<const char*>(data);
    out.insert(out.end(), b, b + n);
  };
  constexpr std::size_t rec = sizeof(std::int64_t) + sizeof(T);
  std::vector<std::vector<char>> to_home(static_cast<std::size_t>(size)),
      asks(static_cast<std::size_t>(size));
  for (std::size_t k = 0; k < offers.size(); ++k) {
    put(to_home[home(keys[k])], &keys[k], sizeof keys[k]);
    put(to_home[home(keys[k])], &offers[k], sizeof(T));
  }
  for (std::int64_t key : wanted)
    put(asks[home(key)], &key, sizeof key);
  const auto at_home = exchange_bytes(comm, to_home);
  const auto asked = exchange_bytes(comm, asks);

  // At home: the records by key (offering rank order, then offer order), handed to the askers.
  std::unordered_map<std::int64_t, std::vector<std::size_t>> where; // key -> (rank << 40) | at
  for (std::size_t q = 0; q < at_home.size(); ++q)
    for (std::size_t at = 0; at < at_home[q].size(); at += rec) {
      std::int64_t key;
      std::memcpy(&key, at_home[q].data() + at, sizeof key);
      where[key].push_back((q << 40) | at);
    }
  std::vector<std::vector<char>> answers(static_cast<std::size_t>(size));
  std::unordered_set<std::int64_t> claimed;
  for (std::size_t q = 0; q < asked.size(); ++q)
    for (std::size_t at = 0; at < asked[q].size(); at += sizeof(std::int64_t)) {
      std::int64_t key;
      std::memcpy(&key, asked[q].data() + at, sizeof key);
      const auto it = where.find(key);
      const std::int64_t n = it == where.end() ? 0 : static_cast<std::int64_t>(it->second.size());
      put(answers[q], &n, sizeof n);
      if (it == where.end())
        continue;
      for (std::size_t w : it->second)
        put(answers[q], at_home[w >> 40].data() + (w & ((std::size_t{1} << 40) - 1)) + sizeof key,
            sizeof(T));
      claimed.insert(key);
    }
  if (report) {
    std::int64_t mine = 0, key_max = -1;
    for (const auto& [key, list] : where)
      if (!claimed.count(key)) {
        mine += static_cast<std::int64_t>(list.size());
        key_max = std::max(key_max, key);
      }
    MPI_Allreduce(&mine, &report->unclaimed, 1, MPI_INT64_T, MPI_SUM, comm);
    MPI_Allreduce(&key_max, &report->unclaimed_key, 1, MPI_INT64_T, MPI_MAX, comm);
  }

  // Back at the askers: the answers come per home rank in the order of the asks sent there.
  const auto answered = exchange_bytes(comm, answers);
  std::vector<std::size_t> read(static_cast<std::size_t>(size), 0);
  std::vector<std::vector<T>> out(wanted.size());
  for (std::size_t w = 0; w < wanted.size(); ++w) {
    const std::size_t q = home(wanted[w]);
    std::int64_t n = 0;
    std::memcpy(&n, answered[q].data() + read[q], sizeof n);
    read[q] += sizeof n;
    out[w].resize(static_cast<std::size_t>(n));
    if (n > 0)
      std::memcpy(out[w].data(), answered[q].data() + read[q],
                  static_cast<std::size_t>(n) * sizeof(T));
    read[q] += static_cast<std::size_t>(n) * sizeof(T);
  }
  return out;
}

} // namespace wetpack
