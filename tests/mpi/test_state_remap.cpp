// State that survives a new tessellation (issue 9 item 4; run at 1, 2 and 3 ranks):
// - re-tessellating an unchanged packing mid-run and rebinding the transport to the new graph
//   gives a bit-identical next step (water, committed angles and V_br^n, Newton iterations);
// - remapping onto a changed graph (grains moved sideways) conserves the water (1e-13
//   relative, also over the next closed step) and keeps the angle of every bridge whose pair is
//   still a Voronoi face (MODEL.md §2); pairs that are no longer faces lose their bridge.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <vector>

#include "support/slab_lattice.hpp"
#include "wetpack/transport/flow_problem.hpp"

using namespace wetpack;

namespace {

using test::A;
using test::lattice_box;
using test::NX;
using test::NY;
using test::NZ;
using test::start;
using test::tessellate_lattice;

void steps(transport::FlowProblem& flow, int n, double dt) {
  for (int k = 0; k < n; ++k) {
    const auto r = flow.try_step(dt);
    REQUIRE(r.converged);
    flow.accept();
  }
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

/// The number of ranks on which `local` is false (0: true everywhere).
int failing_ranks(MPI_Comm comm, bool local) {
  int bad = local ? 0 : 1;
  MPI_Allreduce(MPI_IN_PLACE, &bad, 1, MPI_INT, MPI_SUM, comm);
  return bad;
}

} // namespace

TEST_CASE("remap: re-tessellating an unchanged packing gives a bit-identical next step",
          "[mpi][remap]") {
  const MPI_Comm comm = PETSC_COMM_WORLD;
  const geometry::Box box = lattice_box();
  water::WaterParams wp;
  transport::TransportParams tp;
  tp.rho_g = 1e-3;
  const auto g = tessellate_lattice(comm, box, 0.0);
  transport::FlowProblem plain(comm, g, wp, tp), rebound(comm, g, wp, tp);
  start(plain, *g);
  start(rebound, *g);
  steps(plain, 3, 2.0);
  steps(rebound, 3, 2.0);
  rebound.rebind(tessellate_lattice(comm, box, 0.0)); // a new graph object, same packing
  REQUIRE(&rebound.graph() != g.get());
  for (int k = 0; k < 2; ++k) {
    const auto a = plain.try_step(2.0), b = rebound.try_step(2.0);
    REQUIRE(a.converged);
    REQUIRE(b.converged);
    CHECK(a.snes_iterations == b.snes_iterations);
    CHECK(a.ksp_iterations == b.ksp_iterations);
    CHECK(same_bits(a.boundary_in, b.boundary_in));
    plain.accept();
    rebound.accept();
  }
  const auto sa = plain.state(), sb = rebound.state();
  bool same = sa.gid == sb.gid && sa.bridges.size() == sb.bridges.size() &&
              same_bits(sa.last_dt, sb.last_dt);
  for (std::size_t i = 0; same && i < sa.water.size(); ++i)
    same = same_bits(sa.water[i], sb.water[i]) && same_bits(sa.last_change[i], sb.last_change[i]);
  for (std::size_t k = 0; same && k < sa.bridges.size(); ++k)
    same = sa.bridges[k].gid_i == sb.bridges[k].gid_i &&
           sa.bridges[k].gid_j == sb.bridges[k].gid_j &&
           same_bits(sa.bridges[k].theta, sb.bridges[k].theta) &&
           same_bits(sa.bridges[k].V_ref, sb.bridges[k].V_ref);
  CHECK(failing_ranks(comm, same) == 0);
  CHECK(same_bits(plain.sample_state().psi, rebound.sample_state().psi));
}

TEST_CASE("remap: a changed graph conserves water and keeps every surviving bridge's angle",
          "[mpi][remap]") {
  const MPI_Comm comm = PETSC_COMM_WORLD;
  const geometry::Box box = lattice_box();
  water::WaterParams wp;
  transport::TransportParams tp;
  const auto g = tessellate_lattice(comm, box, 0.0);
  transport::FlowProblem flow(comm, g, wp, tp);
  start(flow, *g);
  steps(flow, 3, 2.0);
  const transport::TransportState before = flow.state();
  const double water_before = transport::total_water(comm, before);
  const auto moved = tessellate_lattice(comm, box, 0.04);
  flow.rebind(moved);

  // The new graph really differs: some pairs are no longer faces, or new ones appeared.
  std::map<std::pair<std::int64_t, std::int64_t>, double> old_faces, new_faces;
  for (const auto* gr : {g.get(), moved.get()})
    for (std::size_t i = 0; i < gr->n_owned; ++i)
      for (int f = gr->face_begin[i]; f < gr->face_begin[i + 1]; ++f)
        (gr == g.get() ? old_faces : new_faces)[{gr->gid[i], gr->gid[gr->face_cell[f]]}] =
            gr->face_area[f];
  int changed = 0;
  for (const auto& [pair, area] : old_faces)
    changed += new_faces.count(pair) ? 0 : 1;
  for (const auto& [pair, area] : new_faces)
    changed += old_faces.count(pair) ? 0 : 1;
  MPI_Allreduce(MPI_IN_PLACE, &changed, 1, MPI_INT, MPI_SUM, comm);
  REQUIRE(changed > 0);

  const transport::TransportState after = flow.state();
  CHECK(std::abs(transport::total_water(comm, after) - water_before) <= 1e-13 * water_before);
  std::map<std::pair<std::int64_t, std::int64_t>, double> theta_after;
  for (const auto& b : after.bridges)
    theta_after[{b.gid_i, b.gid_j}] = b.theta;
  int lost_kept = 0, kept = 0, wrong = 0, dropped = 0;
  for (const auto& b : before.bridges) {
    const auto it = theta_after.find({b.gid_i, b.gid_j});
    if (new_faces.count({b.gid_i, b.gid_j})) {
      ++kept;
      if (it == theta_after.end())
        ++lost_kept;
      else if (!same_bits(it->second, b.theta))
        ++wrong;
    } else {
      ++dropped;
      if (it != theta_after.end())
        ++wrong;
    }
  }
  int counts[4] = {lost_kept, wrong, kept, static_cast<int>(after.bridges.size())};
  MPI_Allreduce(MPI_IN_PLACE, counts, 4, MPI_INT, MPI_SUM, comm);
  CHECK(counts[0] == 0);
  CHECK(counts[1] == 0);
  CHECK(counts[2] > 0);
  CHECK(counts[3] == counts[2]); // no bridge appears before the next accepted state
  MPI_Allreduce(MPI_IN_PLACE, &dropped, 1, MPI_INT, MPI_SUM, comm);
  INFO("surviving bridges " << counts[2] << ", dropped " << dropped << ", changed faces "
                            << changed);

  // A closed step on the new graph moves water between cells but keeps the total.
  flow.set_loading(transport::Loading{});
  steps(flow, 1, 2.0);
  const double water_next = transport::total_water(comm, flow.state());
  CHECK(std::abs(water_next - water_before) <= 1e-13 * water_before);
}

TEST_CASE("remap: grains that change rank bring their water and bridges with them",
          "[mpi][remap]") {
  const MPI_Comm comm = PETSC_COMM_WORLD;
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  const geometry::Box box = lattice_box();
  water::WaterParams wp;
  transport::TransportParams tp;
  const auto g = tessellate_lattice(comm, box, 0.0);
  transport::FlowProblem flow(comm, g, wp, tp);
  start(flow, *g);
  steps(flow, 3, 2.0);
  const transport::TransportState before = flow.state();

  // Every rank's view of the whole state before (a test may hold it; wetpack does not).
  auto gather = [&](const std::vector<double>& local, const std::vector<std::int64_t>& gid) {
    const int n = static_cast<int>(gid.size());
    std::vector<int> counts(size), displ(size, 0);
    MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
    for (int q = 1; q < size; ++q)
      displ[q] = displ[q - 1] + counts[q - 1];
    const int total = displ[size - 1] + counts[size - 1];
    std::vector<std::int64_t> all_gid(total);
    std::vector<double> all(total);
    MPI_Allgatherv(gid.data(), n, MPI_INT64_T, all_gid.data(), counts.data(), displ.data(),
                   MPI_INT64_T, comm);
    MPI_Allgatherv(local.data(), n, MPI_DOUBLE, all.data(), counts.data(), displ.data(), MPI_DOUBLE,
                   comm);
    std::map<std::int64_t, double> by_gid;
    for (int k = 0; k < total; ++k)
      by_gid[all_gid[k]] = all[k];
    return by_gid;
  };
  const auto water_before = gather(before.water, before.gid);
  const auto change_before = gather(before.last_change, before.gid);
  std::vector<double> owner_as_double(before.gid.size(), static_cast<double>(rank));
  const auto owner_of = gather(owner_as_double, before.gid);
  std::vector<double> theta_local;
  std::vector<std::int64_t> pair_key;
  const std::int64_t n_grains = NX * NY * NZ;
  for (const auto& b : before.bridges) {
    theta_local.push_back(b.theta);
    pair_key.push_back(b.gid_i * n_grains + b.gid_j);
  }
  const auto theta_before = gather(theta_local, pair_key);

  // The same packing lifted by 0.6 of a layer: the tessellation is the same up to rounding,
  // but every grain near a rank cut now belongs to the next rank.
  const auto lifted = tessellate_lattice(comm, box, 0.0, 0.6 * A);
  flow.rebind(lifted);
  const transport::TransportState after = flow.state();
  int moved = 0, wrong = 0, seen = static_cast<int>(after.gid.size());
  for (std::size_t k = 0; k < after.gid.size(); ++k) {
    moved += owner_of.at(after.gid[k]) != rank;
    wrong += !same_bits(after.water[k], water_before.at(after.gid[k]));
  }
  int bridges_kept = 0, bridges_wrong = 0;
  for (const auto& b : after.bridges) {
    const auto it = theta_before.find(b.gid_i * n_grains + b.gid_j);
    if (it == theta_before.end())
      ++bridges_wrong; // no bridge appears before the next accepted state
    else {
      ++bridges_kept;
      bridges_wrong += !same_bits(it->second, b.theta);
    }
  }
  int counts[5] = {moved, wrong, seen, bridges_kept, bridges_wrong};
  MPI_Allreduce(MPI_IN_PLACE, counts, 5, MPI_INT, MPI_SUM, comm);
  INFO("grains that changed rank " << counts[0] << ", bridges kept " << counts[3] << " of "
                                   << theta_before.size());
  if (size > 1)
    CHECK(counts[0] > 0);
  CHECK(counts[1] == 0);
  CHECK(counts[2] == n_grains);
  CHECK(counts[4] == 0);
  CHECK(counts[3] == static_cast<int>(theta_before.size())); // same faces: every bridge kept
  // The predictor moved with its grain too (the next step's initial guess).
  int change_wrong = 0;
  for (std::size_t k = 0; k < after.gid.size(); ++k)
    change_wrong += !same_bits(after.last_change[k], change_before.at(after.gid[k]));
  MPI_Allreduce(MPI_IN_PLACE, &change_wrong, 1, MPI_INT, MPI_SUM, comm);
  CHECK(change_wrong == 0);
  // And the run goes on: a closed step on the new ranks keeps the water to the per-step balance
  // of a solve at Newton tolerance (1.1e-13 measured at 2 ranks; the water it starts from is
  // the old state bit for bit, checked above).
  const double total = transport::total_water(comm, after);
  flow.set_loading(transport::Loading{});
  steps(flow, 1, 2.0);
  const double next = transport::total_water(comm, flow.state());
  INFO("closed step: relative change of the water " << (next - total) / total);
  CHECK(std::abs(next - total) <= 1e-12 * total);
}
