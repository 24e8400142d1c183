// Remap of the transport state by grain id onto a new cell graph (see state_remap.hpp).
#include "wetpack/transport/state_remap.hpp"

#include <cstring>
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

/// One grain's record on the wire: gid, water, predictor, bridge count, then its bridges.
struct GrainHeader {
  std::int64_t gid;
  double water, last_change;
  std::int64_t n_bridges;
};

template <class T> void put(std::vector<char>& out, const T& v) {
  const char* b = reinterpret_cast<const char*>(&v);
  out.insert(out.end(), b, b + sizeof v);
}

template <class T> T take(const std::vector<char>& in, std::size_t& at) {
  T v;
  std::memcpy(&v, in.data() + at, sizeof v);
  at += sizeof v;
  return v;
}

int rendezvous(std::int64_t gid, int size) {
  return static_cast<int>(((gid % size) + size) % size);
}

using Buffers = std::vector<std::vector<char>>;

/// The records of the grains that leave (header, then the bridges of their own side), each in
/// the buffer of its id's rendezvous rank.
Buffers pack_leaving(const TransportState& state, const std::vector<char>& leaving, int size) {
  std::unordered_map<std::int64_t, std::vector<const DirectedBridge*>> bridges_of;
  for (const DirectedBridge& b : state.bridges)
    bridges_of[b.gid_i].push_back(&b);
  Buffers records(static_cast<std::size_t>(size));
  for (std::size_t k = 0; k < state.gid.size(); ++k) {
    if (!leaving[k])
      continue;
    const auto it = bridges_of.find(state.gid[k]);
    const std::size_t nb = it == bridges_of.end() ? 0 : it->second.size();
    std::vector<char>& out = records[static_cast<std::size_t>(rendezvous(state.gid[k], size))];
    put(out, GrainHeader{state.gid[k], state.water[k], state.last_change[k],
                         static_cast<std::int64_t>(nb)});
    for (std::size_t b = 0; b < nb; ++b)
      put(out, *it->second[b]);
  }
  return records;
}

/// At the rendezvous: each request (an id, from the rank that now owns the grain) is answered
/// by the one record of its grain, copied into that rank's buffer. A record held twice, or
/// asked for by nobody, is a RunError agreed on every rank. Collective.
Buffers answer_requests(MPI_Comm comm, const Buffers& records_in, const Buffers& requests_in) {
  const std::size_t size = records_in.size();
  std::string problem;
  std::unordered_map<std::int64_t, std::pair<std::size_t, std::size_t>> record_at; // (from, at)
  for (std::size_t q = 0; q < size; ++q)
    for (std::size_t at = 0; at < records_in[q].size();) {
      const std::size_t start = at;
      const auto h = take<GrainHeader>(records_in[q], at);
      at += static_cast<std::size_t>(h.n_bridges) * sizeof(DirectedBridge);
      if (!record_at.emplace(h.gid, std::make_pair(q, start)).second && problem.empty())
        problem = "state remap: grain " + std::to_string(h.gid) + " has a water state on two ranks";
    }
  Buffers answers(size);
  for (std::size_t q = 0; q < size; ++q)
    for (std::size_t at = 0; at < requests_in[q].size();) {
      const auto gid = take<std::int64_t>(requests_in[q], at);
      const auto it = record_at.find(gid);
      if (it == record_at.end())
        continue; // remap_cells names the grain that has no state
      const std::vector<char>& from = records_in[it->second.first];
      const std::size_t start = it->second.second;
      std::size_t end = start;
      const auto h = take<GrainHeader>(from, end);
      end += static_cast<std::size_t>(h.n_bridges) * sizeof(DirectedBridge);
      answers[q].insert(answers[q].end(), from.begin() + static_cast<long>(start),
                        from.begin() + static_cast<long>(end));
      record_at.erase(it);
    }
  if (!record_at.empty() && problem.empty())
    problem = "state remap: grain " + std::to_string(record_at.begin()->first) +
              " of the water state is owned by no rank of the new cell graph";
  if (const std::string f = collective_failure(comm, problem.empty(), problem); !f.empty())
    throw RunError(f);
  return answers;
}

} // namespace

TransportState owned_state(MPI_Comm comm, TransportState state, const geometry::CellGraph& graph) {
  int size = 1;
  MPI_Comm_size(comm, &size);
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

  // Round 1: the records that leave, and the requests for the grains that arrive, to the
  // rendezvous ranks of their ids; round 2: the answers to the ranks that asked.
  Buffers requests(static_cast<std::size_t>(size));
  for (std::int64_t gid : wanted)
    put(requests[static_cast<std::size_t>(rendezvous(gid, size))], gid);
  const Buffers records_in = exchange_bytes(comm, pack_leaving(state, leaving, size));
  const Buffers requests_in = exchange_bytes(comm, requests);
  const Buffers answers_in = exchange_bytes(comm, answer_requests(comm, records_in, requests_in));

  // The grains that stay keep their order; the arrivals follow.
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
  for (const std::vector<char>& in : answers_in)
    for (std::size_t at = 0; at < in.size();) {
      const auto h = take<GrainHeader>(in, at);
      out.gid.push_back(h.gid);
      out.water.push_back(h.water);
      out.last_change.push_back(h.last_change);
      for (std::int64_t b = 0; b < h.n_bridges; ++b)
        out.bridges.push_back(take<DirectedBridge>(in, at));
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
  double sum = 0.0;
  for (double v : state.water)
    sum += v;
  MPI_Allreduce(MPI_IN_PLACE, &sum, 1, MPI_DOUBLE, MPI_SUM, comm);
  return sum;
}

} // namespace wetpack::transport
