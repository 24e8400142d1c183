// MPI test (1, 2, 3 ranks): what the quasistatic rest test and the restart of the coupled
// mechanics rely on (README "Coupled mechanics"). The unbalanced-force ratio of
// dem::DemSolver is the resultant before Cundall's damping over the mean contact force (two
// touching grains: exactly 1, with or without damping acting); the zero-momentum option
// removes the rigid drift that Cundall's damping gives a periodic sample (which drifts without
// it); rows read in one block per rank reach the owners of their grain ids
// (mech/owner_rows.hpp), each rank receiving exactly its grains' rows, in file order; the
// excess water of an overfilled cell reaches its neighbour on another rank (mech/overfill.hpp),
// conserved, no cell pushed over its cap, the rest reported.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "wetpack/dem/dem_solver.hpp"
#include "wetpack/dem/insertion.hpp"
#include "wetpack/mech/overfill.hpp"
#include "wetpack/mech/owner_rows.hpp"

using namespace wetpack;
using namespace wetpack::dem;

namespace {

/// Total momentum and Σ m |v| of all grains.
void momentum(const Particles& p, double out[4]) {
  double local[4] = {0, 0, 0, 0};
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    for (int c = 0; c < 3; ++c)
      local[c] += p.mass[i] * p.v[i][c];
    local[3] += p.mass[i] * std::sqrt(dot(p.v[i], p.v[i]));
  }
  MPI_Allreduce(local, out, 4, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
}

} // namespace

TEST_CASE("The unbalanced-force ratio is the undamped resultant over the mean contact force",
          "[mpi][mech]") {
  const geometry::Box box{{4.0, 4.0, 12.0}};
  constexpr double r = 0.5, overlap = 0.01;
  for (const double speed : {0.0, 0.2}) {
    parallel::Decomposition decomp(MPI_COMM_WORLD, box, 1.5);
    int rank = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    Particles p;
    if (rank == 0) {
      const double m = 4.0 / 3.0 * std::numbers::pi * r * r * r;
      // A rigid translation along z: no relative velocity, so no contact damping, while
      // Cundall's damping scales each resultant by 1 ± 0.3.
      p.push_back(0, {2.0, 2.0, 5.5}, {0.0, 0.0, speed}, {}, r, m);
      p.push_back(1, {2.0, 2.0, 5.5 + 2 * r - overlap}, {0.0, 0.0, speed}, {}, r, m);
      p.n_owned = 2;
    }
    DemParams dp;
    dp.global_damping = 0.3;
    DemSolver solver(box, decomp, dp);
    solver.set_track_unbalanced(true);
    solver.setup(p);
    INFO("speed " << speed);
    // Each grain's resultant is the Hertz force of its one contact, which is also the mean.
    CHECK(solver.unbalanced_force_ratio(p) == Approx(1.0).epsilon(1e-14));
    if (speed > 0.0) { // the damping did act on the stored forces
      double damped = 0.0;
      for (std::size_t i = 0; i < p.n_owned; ++i)
        damped = std::max(damped, std::abs(p.force[i].z));
      MPI_Allreduce(MPI_IN_PLACE, &damped, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
      const HertzForce hz =
          hertz_normal(pair_modulus(1000.0, 1000.0), reduced_radius(r, r), overlap);
      CHECK(damped == Approx(1.3 * hz.force).epsilon(1e-12));
    }
  }
}

TEST_CASE("Cundall damping drifts a periodic sample; zero momentum removes the drift",
          "[mpi][mech]") {
  const geometry::Box box{{5.0, 5.0, 12.0}};
  for (const bool zero : {false, true}) {
    parallel::Decomposition decomp(MPI_COMM_WORLD, box, 1.5);
    InsertionParams ip;
    ip.n_grains = 250;
    ip.solid_fraction = 0.35;
    ip.seed = 4;
    Particles p;
    const InsertionResult ins = random_insertion(ip, decomp, p);
    for (std::size_t i = 0; i < p.n_owned; ++i) {
      const double a = std::sin(12.9898 * p.id[i]) * 43758.5453, u = a - std::floor(a);
      p.v[i] = {0.3 * std::cos(6.2832 * u), 0.3 * std::sin(6.2832 * u), 0.6 * (u - 0.5)};
    }
    DemParams dp;
    dp.global_damping = 0.3;
    DemSolver solver(box, decomp, dp);
    solver.set_radius_scale(ins.radius_scale);
    solver.set_zero_momentum(zero);
    solver.setup(p);
    solver.step(p); // with `zero`, the momentum is removed at the end of every step
    double start[4], end[4];
    momentum(p, start);
    for (int k = 0; k < 300; ++k)
      solver.step(p);
    momentum(p, end);
    double drift = 0.0;
    for (int c = 0; c < 3; ++c)
      drift = std::max(drift, std::abs(end[c] - start[c]));
    INFO("zero momentum " << zero << ": drift " << drift << " of " << end[3]);
    if (zero)
      CHECK(drift < 1e-13 * start[3]);
    else
      CHECK(drift > 1e-4 * start[3]); // the drift the option removes is real
  }
}

TEST_CASE("Rows read in blocks reach the owners of their grain ids, in file order", "[mpi][mech]") {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  constexpr std::int64_t n = 37; // ids 0..36, owned round-robin (rank r: r, r + P, ...)
  std::vector<std::int64_t> owned;
  for (std::int64_t id = rank; id < n; id += size)
    owned.push_back(id);
  // The file: row k holds id (7 k) mod n and value 10 id + 0.5, plus an unknown id 1000.
  struct Row {
    std::int64_t id;
    double value;
  };
  const mech::RowBlock b = mech::row_block(n + 1, rank, size);
  std::vector<Row> rows;
  std::vector<std::int64_t> ids;
  for (std::int64_t k = b.begin; k < b.end; ++k) {
    const std::int64_t id = k < n ? (7 * k) % n : 1000;
    rows.push_back({id, 10.0 * static_cast<double>(id) + 0.5});
    ids.push_back(id);
  }
  const std::vector<int> owner = mech::owners_of(MPI_COMM_WORLD, owned, ids);
  for (std::size_t k = 0; k < ids.size(); ++k)
    CHECK(owner[k] == (ids[k] == 1000 ? -1 : static_cast<int>(ids[k] % size)));
  const std::vector<Row> mine = mech::send_rows<Row>(MPI_COMM_WORLD, owner, rows);
  REQUIRE(mine.size() == owned.size());
  // In file order: the file rows of this rank's ids, sorted by row k = id · 7⁻¹ mod n
  // (7 · 16 = 112 = 3 · 37 + 1).
  std::vector<std::int64_t> expected_order;
  for (std::int64_t k = 0; k < n; ++k)
    if ((7 * k) % n % size == rank)
      expected_order.push_back((7 * k) % n);
  for (std::size_t k = 0; k < mine.size(); ++k) {
    CHECK(mine[k].id == expected_order[k]);
    CHECK(mine[k].value == 10.0 * static_cast<double>(mine[k].id) + 0.5);
  }
}

TEST_CASE("Overfilled cells give their excess to neighbours on other ranks", "[mpi][mech]") {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  // A ring over the ranks: rank r owns cells A = 2r (void 1) and B = 2r + 1 (void 2); A's only
  // face is the B of rank r + 1, B's the A of rank r - 1 (one rank: its own B and A).
  const int next = (rank + 1) % size, prev = (rank + size - 1) % size;
  std::vector<std::int64_t> gid = {2 * rank, 2 * rank + 1};
  std::vector<int> begin = {0, 1, 2}, cell;
  if (size == 1) {
    cell = {1, 0};
  } else {
    gid.push_back(2 * next + 1);
    gid.push_back(2 * prev);
    cell = {2, 3};
  }
  const std::vector<double> voids = {1.0, 2.0};
  const double margin = 0.01;
  for (const double b_water : {0.5, 1.78}) { // room 1.48 (takes all), 0.2 (takes part)
    std::vector<double> V = {1.3, b_water};
    double before = V[0] + V[1];
    MPI_Allreduce(MPI_IN_PLACE, &before, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    const mech::OverfillResult local = mech::redistribute_overfill(begin, cell, V, voids, margin);
    const mech::OverfillResult across =
        mech::redistribute_overfill_across(MPI_COMM_WORLD, begin, cell, gid, V, voids, margin);
    double after = V[0] + V[1];
    MPI_Allreduce(MPI_IN_PLACE, &after, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    INFO("ranks " << size << ", B water " << b_water);
    CHECK(std::abs(after - before) <= 1e-15 * before);
    const double room = 0.99 * 2.0 - b_water, moved = std::min(0.31, room);
    CHECK(local.moved + across.moved == Approx(moved).epsilon(1e-14));
    CHECK(V[0] == Approx(1.3 - moved).epsilon(1e-14));
    CHECK(V[1] == Approx(b_water + moved).epsilon(1e-14));
    CHECK(V[1] <= 0.99 * 2.0 * (1.0 + 1e-15));
    CHECK(across.left == Approx(0.31 - moved).margin(1e-14));
    if (size > 1)
      CHECK(local.moved == 0.0); // a neighbour on another rank took nothing in the first pass
  }
}
