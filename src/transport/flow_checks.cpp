// FlowProblem: the record of non-finite values (NaN, Inf) met in residuals, Jacobians and
// solved states, gathered into one diagnostic line naming cells (grain ids) and bridges
// (grain-id pairs); the test-only fault injection; and the predictor memory of restarts.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/transport/flow_problem.hpp"

namespace wetpack::transport {
namespace {

constexpr std::size_t kListed = 8; // cells and bridges named per rank (and in the line)

bool finite_bridge(const BridgeEval& be, std::size_t f) {
  for (const auto* v : {&be.V, &be.theta, &be.F, &be.A, &be.dV_i, &be.dV_j, &be.dF_i, &be.dF_j,
                        &be.dA_i, &be.dA_j, &be.dtheta_i, &be.dtheta_j})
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

void FlowProblem::note_nonfinite(const char* where, std::size_t i, const BridgeEval& be) {
  if (nonfinite_where_.find(where) == std::string::npos) {
    nonfinite_where_.append(" ");
    nonfinite_where_.append(where);
  }
  const std::int64_t gi = graph_->gid[i];
  if (nonfinite_cells_.size() < kListed &&
      std::find(nonfinite_cells_.begin(), nonfinite_cells_.end(), gi) == nonfinite_cells_.end())
    nonfinite_cells_.push_back(gi);
  for (int f = graph_->face_begin[i]; f < graph_->face_begin[i + 1]; ++f) {
    if (!bridges_.active(f) || finite_bridge(be, static_cast<std::size_t>(f)))
      continue;
    const std::int64_t gj = graph_->gid[graph_->face_cell[f]];
    const std::pair<std::int64_t, std::int64_t> p{std::min(gi, gj), std::max(gi, gj)};
    if (nonfinite_bridges_.size() < kListed &&
        std::find(nonfinite_bridges_.begin(), nonfinite_bridges_.end(), p) ==
            nonfinite_bridges_.end())
      nonfinite_bridges_.push_back(p);
  }
}

void FlowProblem::poison_bridges(BridgeEval& be) const {
  for (std::size_t i = 0; i < graph_->n_owned; ++i)
    if (graph_->gid[i] == 0)
      for (int f = graph_->face_begin[i]; f < graph_->face_begin[i + 1]; ++f)
        if (bridges_.active(f))
          be.F[f] = std::numeric_limits<double>::quiet_NaN();
}

std::string FlowProblem::take_nonfinite_report() {
  int flags = 0; // bit 0 residual, 1 Jacobian, 2 state
  const char* names[3] = {"residual", "Jacobian", "state"};
  for (int b = 0; b < 3; ++b)
    if (nonfinite_where_.find(names[b]) != std::string::npos)
      flags |= 1 << b;
  MPI_Allreduce(MPI_IN_PLACE, &flags, 1, MPI_INT, MPI_BOR, comm_);
  if (flags == 0)
    return "";
  std::vector<std::int64_t> pairs;
  for (const auto& [a, b] : nonfinite_bridges_)
    pairs.insert(pairs.end(), {a, b});
  auto cells = gather_all(comm_, nonfinite_cells_);
  const auto pair_list = gather_all(comm_, pairs);
  nonfinite_where_.clear();
  nonfinite_cells_.clear();
  nonfinite_bridges_.clear();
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

std::vector<double> FlowProblem::predictor_change() const {
  const PetscScalar* d = nullptr;
  WP_PETSC(VecGetArrayRead(last_change_, &d));
  std::vector<double> out(d, d + graph_->n_owned);
  WP_PETSC(VecRestoreArrayRead(last_change_, &d));
  return out;
}

void FlowProblem::set_predictor(std::span<const double> change_owned, double last_dt) {
  PetscScalar* d = nullptr;
  WP_PETSC(VecGetArray(last_change_, &d));
  std::copy(change_owned.begin(), change_owned.begin() + static_cast<long>(graph_->n_owned), d);
  WP_PETSC(VecRestoreArray(last_change_, &d));
  last_dt_ = last_dt;
}

} // namespace wetpack::transport
