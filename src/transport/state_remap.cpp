// Remap of the transport state by grain id onto a new cell graph (see state_remap.hpp).
#include "wetpack/transport/state_remap.hpp"

#include <string>
#include <unordered_map>
#include <unordered_set>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"

namespace wetpack::transport {
namespace {

struct PairHash {
  std::size_t operator()(const std::pair<std::int64_t, std::int64_t>& k) const {
    return std::hash<std::int64_t>()(k.first * 1000003 ^ k.second);
  }
};

} // namespace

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
                  " of the new cell graph has no water state on this rank (grains that change rank "
                  "must bring their state with them)";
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
  double sum = 0.0;
  for (double v : state.water)
    sum += v;
  MPI_Allreduce(MPI_IN_PLACE, &sum, 1, MPI_DOUBLE, MPI_SUM, comm);
  return sum;
}

} // namespace wetpack::transport
