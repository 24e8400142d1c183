// Remap of the transport state by grain id onto a new cell graph (see state_remap.hpp).
#include "wetpack/transport/state_remap.hpp"

#include <string>
#include <unordered_map>
#include <unordered_set>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/rendezvous.hpp"
#include "wetpack/parallel/reproducible_sum.hpp"

namespace wetpack::transport {
namespace {

struct PairHash {
  std::size_t operator()(const std::pair<std::int64_t, std::int64_t>& k) const {
    return std::hash<std::int64_t>()(k.first * 1000003 ^ k.second);
  }
};

} // namespace

TransportState owned_state(MPI_Comm comm, TransportState state, const geometry::CellGraph& graph) {
  std::unordered_set<std::int64_t> owned(graph.gid.begin(),
                                         graph.gid.begin() + static_cast<long>(graph.n_owned));
  std::unordered_set<std::int64_t> held(state.gid.begin(), state.gid.end());
  std::vector<std::int64_t> wanted; // owned here, held elsewhere
  for (std::size_t i = 0; i < graph.n_owned; ++i)
    if (!held.count(graph.gid[i]))
      wanted.push_back(graph.gid[i]);
  std::vector<char> leaving(state.gid.size(), 0); // held here, owned elsewhere
  std::int64_t moving = static_cast<std::int64_t>(wanted.size());
  for (std::size_t k = 0; k < state.gid.size(); ++k)
    if (!owned.count(state.gid[k])) {
      leaving[k] = 1;
      ++moving;
    }
  MPI_Allreduce(MPI_IN_PLACE, &moving, 1, MPI_INT64_T, MPI_SUM, comm);
  if (moving == 0)
    return state;

  // The leaving grains' water and predictor, and the bridges of their own side, go to the
  // ranks that now own them (a rendezvous by grain id).
  struct GrainValues {
    double water, last_change;
  };
  std::vector<std::int64_t> grain_keys, bridge_keys;
  std::vector<GrainValues> grains;
  std::vector<DirectedBridge> bridges;
  std::unordered_set<std::int64_t> gone;
  for (std::size_t k = 0; k < state.gid.size(); ++k)
    if (leaving[k]) {
      grain_keys.push_back(state.gid[k]);
      grains.push_back({state.water[k], state.last_change[k]});
      gone.insert(state.gid[k]);
    }
  for (const DirectedBridge& b : state.bridges)
    if (gone.count(b.gid_i)) {
      bridge_keys.push_back(b.gid_i);
      bridges.push_back(b);
    }
  RendezvousReport lost;
  const auto got = rendezvous_fetch<GrainValues>(comm, grain_keys, grains, wanted, &lost);
  const auto got_bridges = rendezvous_fetch<DirectedBridge>(comm, bridge_keys, bridges, wanted);
  std::string problem;
  for (std::size_t w = 0; w < wanted.size() && problem.empty(); ++w)
    if (got[w].size() > 1)
      problem =
          "state remap: grain " + std::to_string(wanted[w]) + " has a water state on two ranks";
  if (problem.empty() && lost.unclaimed > 0)
    problem = "state remap: grain " + std::to_string(lost.unclaimed_key) +
              " of the water state is owned by no rank of the new cell graph";
  if (const std::string f = collective_failure(comm, problem.empty(), problem); !f.empty())
    throw RunError(f);

  // The grains that stay keep their order; the arrivals follow (remap_cells names a grain
  // that arrived from nowhere).
  TransportState out;
  out.last_dt = state.last_dt;
  for (std::size_t k = 0; k < state.gid.size(); ++k)
    if (!leaving[k]) {
      out.gid.push_back(state.gid[k]);
      out.water.push_back(state.water[k]);
      out.last_change.push_back(state.last_change[k]);
    }
  for (const DirectedBridge& b : state.bridges)
    if (owned.count(b.gid_i))
      out.bridges.push_back(b);
  for (std::size_t w = 0; w < wanted.size(); ++w) {
    if (got[w].empty())
      continue;
    out.gid.push_back(wanted[w]);
    out.water.push_back(got[w][0].water);
    out.last_change.push_back(got[w][0].last_change);
    out.bridges.insert(out.bridges.end(), got_bridges[w].begin(), got_bridges[w].end());
  }
  return out;
}

CellValues remap_cells(MPI_Comm comm, const TransportState& state,
                       const geometry::CellGraph& graph) {
  std::unordered_map<std::int64_t, std::size_t> by_gid;
  by_gid.reserve(state.gid.size());
  for (std::size_t k = 0; k < state.gid.size(); ++k)
    by_gid.emplace(state.gid[k], k);
  CellValues out;
  out.water.assign(graph.n_owned, 0.0);
  out.last_change.assign(graph.n_owned, 0.0);
  std::string problem;
  for (std::size_t i = 0; i < graph.n_owned; ++i) {
    const auto it = by_gid.find(graph.gid[i]);
    if (it == by_gid.end()) {
      if (problem.empty())
        problem = "state remap: grain " + std::to_string(graph.gid[i]) +
                  " of the new cell graph has no water state (is it the same packing?)";
      continue;
    }
    out.water[i] = state.water[it->second];
    out.last_change[i] = state.last_change[it->second];
  }
  if (problem.empty() && state.gid.size() != graph.n_owned)
    problem = "state remap: the state holds " + std::to_string(state.gid.size()) +
              " grains, the new cell graph owns " + std::to_string(graph.n_owned) + " here";
  if (const std::string f = collective_failure(comm, problem.empty(), problem); !f.empty())
    throw RunError(f);
  return out;
}

std::vector<DirectedBridge> surviving_bridges(const TransportState& state,
                                              const geometry::CellGraph& graph) {
  std::unordered_set<std::pair<std::int64_t, std::int64_t>, PairHash> faces;
  for (std::size_t i = 0; i < graph.n_owned; ++i)
    for (int f = graph.face_begin[i]; f < graph.face_begin[i + 1]; ++f)
      faces.insert({graph.gid[i], graph.gid[graph.face_cell[f]]});
  std::vector<DirectedBridge> out;
  for (const DirectedBridge& b : state.bridges)
    if (faces.count({b.gid_i, b.gid_j}))
      out.push_back(b);
  return out;
}

double total_water(MPI_Comm comm, const TransportState& state) {
  return parallel::reproducible_sum(comm, state.water); // rank-independent bits
}

} // namespace wetpack::transport
