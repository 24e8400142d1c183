// The record of non-finite values (NaN, Inf) met in residuals, Jacobians and solved states,
// gathered into one diagnostic line naming cells (grain ids) and bridges (grain-id pairs).
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/transport/nonfinite_record.hpp"

namespace wetpack::transport {
namespace {

constexpr std::size_t kListed = 8; // cells and bridges named per rank (and in the line)

bool finite_bridge(const BridgeEval& be, std::size_t f) {
  for (const auto* v : {&be.V, &be.theta, &be.F, &be.A, &be.dF_i, &be.dF_j, &be.dA_i, &be.dA_j})
    if (f < v->size() && !std::isfinite((*v)[f]))
      return false;
  return true;
}

/// All ranks' values of `local` (each rank's list concatenated, rank order).
std::vector<std::int64_t> gather_all(MPI_Comm comm, const std::vector<std::int64_t>& local) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  int n = static_cast<int>(local.size());
  std::vector<int> counts(static_cast<std::size_t>(size)),
      displs(static_cast<std::size_t>(size), 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < size; ++r)
    displs[r] = displs[r - 1] + counts[r - 1];
  std::vector<std::int64_t> all(static_cast<std::size_t>(displs.back() + counts.back()));
  MPI_Allgatherv(local.data(), n, MPI_INT64_T, all.data(), counts.data(), displs.data(),
                 MPI_INT64_T, comm);
  return all;
}

} // namespace

void NonfiniteRecord::note(const char* where, std::size_t i, const geometry::CellGraph& graph,
                           const BridgeNetwork& network, const BridgeEval& be) {
  if (where_.find(where) == std::string::npos) {
    where_.append(" ");
    where_.append(where);
  }
  const std::int64_t gi = graph.gid[i];
  if (cells_.size() < kListed && std::find(cells_.begin(), cells_.end(), gi) == cells_.end())
    cells_.push_back(gi);
  for (int f = graph.face_begin[i]; f < graph.face_begin[i + 1]; ++f) {
    if (!network.active(f) || finite_bridge(be, static_cast<std::size_t>(f)))
      continue;
    const std::int64_t gj = graph.gid[graph.face_cell[f]];
    const std::pair<std::int64_t, std::int64_t> p{std::min(gi, gj), std::max(gi, gj)};
    if (bridges_.size() < kListed &&
        std::find(bridges_.begin(), bridges_.end(), p) == bridges_.end())
      bridges_.push_back(p);
  }
}

std::string NonfiniteRecord::take_report(MPI_Comm comm) {
  int flags = 0; // bit 0 residual, 1 Jacobian, 2 state
  const char* names[3] = {"residual", "Jacobian", "state"};
  for (int b = 0; b < 3; ++b)
    if (where_.find(names[b]) != std::string::npos)
      flags |= 1 << b;
  MPI_Allreduce(MPI_IN_PLACE, &flags, 1, MPI_INT, MPI_BOR, comm);
  if (flags == 0)
    return "";
  std::vector<std::int64_t> pairs;
  for (const auto& [a, b] : bridges_)
    pairs.insert(pairs.end(), {a, b});
  auto cells = gather_all(comm, cells_);
  const auto pair_list = gather_all(comm, pairs);
  where_.clear();
  cells_.clear();
  bridges_.clear();
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  std::vector<std::pair<std::int64_t, std::int64_t>> bridges;
  for (std::size_t k = 0; k + 1 < pair_list.size(); k += 2)
    bridges.emplace_back(pair_list[k], pair_list[k + 1]);
  std::sort(bridges.begin(), bridges.end());
  bridges.erase(std::unique(bridges.begin(), bridges.end()), bridges.end());
  std::string line = "non-finite ";
  for (int b = 0, first = 1; b < 3; ++b)
    if (flags & (1 << b)) {
      if (!first)
        line.append(" and ");
      line.append(names[b]);
      first = 0;
    }
  line += " in cells (grain ids)";
  auto more = [&line](std::size_t n) {
    if (n <= kListed)
      return;
    line.append(" (and ").append(std::to_string(n - kListed)).append(" more)");
  };
  for (std::size_t k = 0; k < cells.size() && k < kListed; ++k)
    line.append(" ").append(std::to_string(cells[k]));
  more(cells.size());
  if (!bridges.empty()) {
    line.append("; bridges (grain-id pairs)");
    for (std::size_t k = 0; k < bridges.size() && k < kListed; ++k)
      line.append(" ")
          .append(std::to_string(bridges[k].first))
          .append("-")
          .append(std::to_string(bridges[k].second));
    more(bridges.size());
  }
  return line;
}

} // namespace wetpack::transport
