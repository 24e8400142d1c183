// Redistribution of the water of overfilled cells (overfill.hpp).
#include "wetpack/mech/overfill.hpp"

#include <algorithm>
#include <unordered_map>

#include "wetpack/mech/owner_rows.hpp"

namespace wetpack::mech {
namespace {

/// What is left above a cell's cap after its excess was given away: the shares sum to the
/// excess only to rounding, so a rest below 1e-12 of the cap counts as placed (it stays in the
/// cell, water conserved).
double unplaced(double V, double cap) {
  const double rest = V - cap;
  return rest > 1e-12 * cap ? rest : 0.0;
}

} // namespace

OverfillResult redistribute_overfill(std::span<const int> face_begin,
                                     std::span<const int> face_cell, std::span<double> V,
                                     std::span<const double> void_volume, double margin) {
  const std::size_t n = V.size();
  OverfillResult out;
  const double keep = 1.0 - margin;
  // Ring by ring over the owned cells: ring 1 the face neighbours, ring k + 1 the unvisited
  // neighbours of ring k. The excess goes to the nearest ring with free void, in proportion to
  // it (as if passed on through the full cells between, which keep their water).
  std::vector<int> seen(n, 0);
  std::vector<std::size_t> frontier, ring, visited;
  for (std::size_t i = 0; i < n; ++i) {
    const double cap = keep * void_volume[i];
    if (!(V[i] > cap))
      continue;
    ++out.cells;
    double excess = V[i] - cap;
    frontier.assign(1, i);
    visited.assign(1, i);
    seen[i] = 1;
    for (int k = 1; k <= kOverfillRings && excess > 0.0 && !frontier.empty(); ++k) {
      ring.clear();
      for (const std::size_t c : frontier)
        for (int f = face_begin[c]; f < face_begin[c + 1]; ++f) {
          const auto j = static_cast<std::size_t>(face_cell[f]);
          if (j < n && !seen[j]) {
            seen[j] = 1;
            ring.push_back(j);
            visited.push_back(j);
          }
        }
      double free_total = 0.0;
      for (const std::size_t j : ring)
        free_total += std::max(0.0, keep * void_volume[j] - V[j]);
      const double give = std::min(excess, free_total);
      if (give > 0.0) {
        double given = 0.0;
        for (const std::size_t j : ring) {
          const double free_j = std::max(0.0, keep * void_volume[j] - V[j]);
          const double share = give * (free_j / free_total);
          V[j] += share;
          given += share;
        }
        V[i] -= given; // exactly what the ring received: water is conserved
        out.moved += given;
        excess -= given;
      }
      frontier.swap(ring);
    }
    for (const std::size_t c : visited)
      seen[c] = 0;
    out.left += unplaced(V[i], cap);
  }
  return out;
}

OverfillResult redistribute_overfill_across(MPI_Comm comm, std::span<const int> face_begin,
                                            std::span<const int> face_cell,
                                            std::span<const std::int64_t> gid, std::span<double> V,
                                            std::span<const double> void_volume, double margin) {
  const std::size_t n = V.size();
  const double keep = 1.0 - margin;
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  // The ghost neighbours of the cells still above their cap, one question per (cell, face).
  struct Link {
    std::size_t cell;
    std::int64_t other;
  };
  std::vector<Link> links;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(V[i] > keep * void_volume[i]))
      continue;
    for (int f = face_begin[i]; f < face_begin[i + 1]; ++f)
      if (static_cast<std::size_t>(face_cell[f]) >= n)
        links.push_back({i, gid[static_cast<std::size_t>(face_cell[f])]});
  }
  std::vector<std::int64_t> asked(links.size());
  for (std::size_t k = 0; k < links.size(); ++k)
    asked[k] = links[k].other;
  const std::vector<int> owner =
      owners_of(comm, std::span<const std::int64_t>(gid.data(), n), asked);
  std::unordered_map<std::int64_t, std::size_t> local;
  local.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    local[gid[i]] = i;
  // 1. The free void of each asked neighbour, from its owner.
  struct Query {
    std::int64_t id;
    int from, slot;
    double amount; // requested water (second round)
  };
  struct Reply {
    int slot;
    double value;
  };
  auto ask = [&](const std::vector<Query>& q, auto answer) {
    const std::vector<Query> got = send_rows<Query>(comm, owner, std::span<const Query>(q));
    std::vector<int> back(got.size());
    std::vector<Reply> replies(got.size());
    answer(got, replies);
    for (std::size_t k = 0; k < got.size(); ++k)
      back[k] = got[k].from;
    return send_rows<Reply>(comm, back, std::span<const Reply>(replies));
  };
  std::vector<Query> q(links.size());
  for (std::size_t k = 0; k < links.size(); ++k)
    q[k] = {links[k].other, rank, static_cast<int>(k), 0.0};
  std::vector<double> free_of(links.size(), 0.0);
  for (const Reply& r : ask(q, [&](const std::vector<Query>&got, std::vector<Reply>&out) {
         for (std::size_t k = 0; k < got.size(); ++k) {
           const std::size_t j = local.at(got[k].id);
           out[k] = {got[k].slot, std::max(0.0, keep * void_volume[j] - V[j])};
         }
       }))
    free_of[static_cast<std::size_t>(r.slot)] = r.value;
  // 2. Each cell asks its ghost neighbours for shares of its excess by their free void; each
  // owner accepts the same fraction of all requests to one cell, at most its free void.
  for (std::size_t k = 0; k < links.size();) {
    std::size_t e = k;
    double total = 0.0;
    for (; e < links.size() && links[e].cell == links[k].cell; ++e)
      total += free_of[e];
    const std::size_t i = links[k].cell;
    const double give = std::min(V[i] - keep * void_volume[i], total);
    for (std::size_t m = k; m < e; ++m)
      q[m].amount = give > 0.0 ? give * (free_of[m] / total) : 0.0;
    k = e;
  }
  std::vector<double> accepted(links.size(), 0.0);
  for (const Reply& r : ask(q, [&](const std::vector<Query>&got, std::vector<Reply>&out) {
         std::unordered_map<std::size_t, double> requested;
         for (const Query& g : got)
           requested[local.at(g.id)] += g.amount;
         for (std::size_t k = 0; k < got.size(); ++k) {
           const std::size_t j = local.at(got[k].id);
           const double room = std::max(0.0, keep * void_volume[j] - V[j]);
           const double asked_total = requested.at(j);
           const double fraction = asked_total > room ? room / asked_total : 1.0;
           out[k] = {got[k].slot, got[k].amount * fraction};
         }
         for (std::size_t k = 0; k < got.size(); ++k)
           V[local.at(got[k].id)] += out[k].value;
       }))
    accepted[static_cast<std::size_t>(r.slot)] = r.value;
  OverfillResult out;
  for (std::size_t k = 0; k < links.size();) {
    const std::size_t i = links[k].cell;
    double given = 0.0;
    for (; k < links.size() && links[k].cell == i; ++k)
      given += accepted[k];
    V[i] -= given;
    out.moved += given;
    out.cells += given > 0.0 ? 1 : 0;
  }
  for (std::size_t i = 0; i < n; ++i)
    out.left += unplaced(V[i], keep * void_volume[i]);
  return out;
}

} // namespace wetpack::mech
