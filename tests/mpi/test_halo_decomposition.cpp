// MPI tests of the slab decomposition (run at 1, 2 and 3 ranks): migration conserves grains,
// ids and spring history; ghosts are exactly the grains within the halo (brute force over an
// all-gathered small set — allowed in a test only); refresh re-sends the new state; a halo
// thicker than a slab is refused with InputError.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <tuple>
#include <vector>

#include "wetpack/core/error.hpp"
#include "wetpack/dem/particles.hpp"
#include "wetpack/parallel/decomposition.hpp"
#include "wetpack/parallel/reproducible_sum.hpp"

using namespace wetpack;
using namespace wetpack::dem;

namespace {

const geometry::Box test_box{{4.0, 3.0, 9.0}};

struct Record {
  std::int64_t id;
  double x, y, z, r;
};

std::vector<Record> all_gather(MPI_Comm comm, const Particles& p) {
  std::vector<Record> mine;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    mine.push_back({p.id[i], p.x[i].x, p.x[i].y, p.x[i].z, p.radius[i]});
  int size = 1;
  MPI_Comm_size(comm, &size);
  int n = static_cast<int>(mine.size() * sizeof(Record));
  std::vector<int> counts(size), displs(size, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int k = 1; k < size; ++k)
    displs[k] = displs[k - 1] + counts[k - 1];
  std::vector<Record> all((displs[size - 1] + counts[size - 1]) / sizeof(Record));
  MPI_Allgatherv(mine.data(), n, MPI_BYTE, all.data(), counts.data(), displs.data(), MPI_BYTE,
                 comm);
  return all;
}

} // namespace

TEST_CASE("Migration across corners and the periodic boundary keeps every grain once",
          "[mpi][halo]") {
  // Each grain starts on the owner of its position moved by one subdomain width along every
  // direction (signs drawn per grain and direction), so it must travel to a corner neighbour,
  // often across the periodic boundary; every rank grid of this rank count that fits.
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const auto grids = parallel::valid_grids(size, test_box, 1.0);
  CHECK(grids.size() >= (size == 1 ? 1u : 2u));
  for (const parallel::RankGrid& grid : grids) {
    parallel::Decomposition decomp(MPI_COMM_WORLD, test_box, 1.0, grid);
    const Vec3 w{4.0 / grid.n[0], 3.0 / grid.n[1], 9.0 / grid.n[2]};
    Particles q;
    std::int64_t moved_local = 0;
    {
      std::mt19937_64 rng(11);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      for (int g = 0; g < 200; ++g) {
        const Vec3 x{u(rng) * 4.0 - 0.2, u(rng) * 3.0 + 0.1, u(rng) * 9.0 - 0.3};
        const double r = 0.2 + 0.3 * u(rng);
        Vec3 from = x;
        for (int d = 0; d < 3; ++d)
          from[d] += (u(rng) < 0.5 ? -1.0 : 1.0) * w[d];
        if (decomp.owner_of(from) != rank)
          continue;
        moved_local += decomp.owner_of(x) != rank;
        q.push_back(g, x, {0.1 * g, 0, 0}, {0, 0, 0.01 * g}, r, 2.0 * r);
        q.springs.back().push_back({g + 1000, {0.001 * g, 0, 0}});
      }
      q.n_owned = q.size();
    }
    decomp.migrate(q);
    std::int64_t counts[2] = {static_cast<std::int64_t>(q.n_owned), moved_local}, totals[2];
    MPI_Allreduce(counts, totals, 2, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
    INFO("grid " << grid.str() << ": " << totals[1] << " grains changed rank");
    CHECK(totals[0] == 200);
    if (size > 1)
      CHECK(totals[1] > 100); // most grains had to travel
    bool ok = true;
    for (std::size_t i = 0; i < q.n_owned; ++i) {
      ok = ok && decomp.owner_of(q.x[i]) == rank;
      for (int d = 0; d < 3; ++d)
        ok = ok && q.x[i][d] >= 0.0 && q.x[i][d] < test_box.length[d]; // wrapped
      ok = ok && q.springs[i].size() == 1 && q.springs[i][0].other_id == q.id[i] + 1000 &&
           q.springs[i][0].spring.x == 0.001 * q.id[i] && q.v[i].x == 0.1 * q.id[i];
      if (i > 0)
        ok = ok && q.id[i - 1] < q.id[i]; // sorted by id
    }
    CHECK(ok);
    std::vector<Record> all = all_gather(MPI_COMM_WORLD, q);
    std::sort(all.begin(), all.end(), [](auto& a, auto& b) { return a.id < b.id; });
    REQUIRE(all.size() == 200);
    for (int g = 0; g < 200; ++g)
      CHECK(all[g].id == g);
  }
}

TEST_CASE("A grain further than one subdomain is refused by migrate, kept by redistribute",
          "[mpi][halo]") {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const geometry::Box box{{4.0, 3.0, 20.0}};
  parallel::Decomposition decomp(MPI_COMM_WORLD, box, 1.0, {{1, 1, size}});
  Particles q;
  if (rank == 0) // two slabs up (at 3 ranks: the neighbour below, through the periodic cut)
    q.push_back(7, {1.0, 1.0, 20.0 * (2.5 / std::max(size, 3))}, {}, {}, 0.3, 1.0);
  q.n_owned = q.size();
  if (size >= 4)
    CHECK_THROWS_AS(decomp.migrate(q), RunError);
  decomp.redistribute(q);
  std::int64_t n = static_cast<std::int64_t>(q.n_owned), total = 0;
  MPI_Allreduce(&n, &total, 1, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
  CHECK(total == 1);
  for (std::size_t i = 0; i < q.n_owned; ++i)
    CHECK(decomp.owner_of(q.x[i]) == rank);
}

TEST_CASE("Ghosts are exactly the grains within the halo, in (id, shift) order", "[mpi][halo]") {
  // Every rank grid of this rank count that fits (z slabs; x or y split, with edges and
  // corners; px = 2, where both x neighbours are one rank).
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  int grids_tried = 0;
  for (double halo : {1.0, 2.9})
    for (const parallel::RankGrid& grid : parallel::valid_grids(size, test_box, halo)) {
      ++grids_tried;
      parallel::Decomposition decomp(MPI_COMM_WORLD, test_box, halo, grid);
      Particles p;
      {
        std::mt19937_64 rng(5);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        for (int g = 0; g < 300; ++g) {
          const Vec3 x{u(rng) * 4.0, u(rng) * 3.0, u(rng) * 9.0};
          if (decomp.owner_of(x) == rank)
            p.push_back(g, x, {g * 1.0, 0, 0}, {}, 0.3, 1.0);
        }
        p.n_owned = p.size();
      }
      decomp.migrate(p);
      decomp.build_ghosts(p);
      const std::vector<Record> all = all_gather(MPI_COMM_WORLD, p);
      // Brute force: every z image within the halo of the subdomain's z range, and along a
      // split x or y a periodic image within the halo of its range (x, y kept wrapped).
      const Vec3 lo = decomp.lo(), hi = decomp.hi(), len = test_box.length;
      auto near = [&](int d, double c) {
        if (grid.n[d] == 1)
          return true;
        for (double k : {-1.0, 0.0, 1.0})
          if (c + k * len[d] >= lo[d] - halo && c + k * len[d] < hi[d] + halo)
            return true;
        return false;
      };
      using Ghost = std::tuple<std::int64_t, double, double, double, double>; // id, shift, x, y, z
      std::vector<Ghost> expected, got;
      for (const Record& g : all)
        for (double shift : {-9.0, 0.0, 9.0}) {
          const double z = g.z + shift;
          const bool mine = shift == 0.0 && decomp.owner_of({g.x, g.y, g.z}) == rank;
          if (!mine && z >= lo.z - halo && z < hi.z + halo && near(0, g.x) && near(1, g.y))
            expected.emplace_back(g.id, shift, g.x, g.y, z);
        }
      std::sort(expected.begin(), expected.end());
      for (std::size_t k = p.n_owned; k < p.size(); ++k)
        got.emplace_back(p.id[k], decomp.ghost_shift()[k - p.n_owned], p.x[k].x, p.x[k].y,
                         p.x[k].z);
      INFO("rank " << rank << " of " << size << ", grid " << grid.str() << ", halo " << halo);
      CHECK(got.size() == expected.size());
      CHECK(got == expected); // same set, same (id, shift) order, exact coordinates
      CHECK(expected.size() > 0);

      // Refresh: owners move and accelerate their grains; ghosts follow exactly.
      for (std::size_t i = 0; i < p.n_owned; ++i) {
        p.x[i].x += 0.01 * p.id[i];
        p.x[i].z += 0.001;
        p.v[i].y = -1.0 * p.id[i];
      }
      decomp.refresh_ghosts(p);
      std::map<std::int64_t, Record> by_id;
      for (const Record& g : all)
        by_id[g.id] = g;
      bool ok = true;
      for (std::size_t k = p.n_owned; k < p.size(); ++k) {
        const auto& e = expected[k - p.n_owned];
        const std::int64_t id = std::get<0>(e);
        ok = ok && p.x[k].x == by_id[id].x + 0.01 * id &&
             p.x[k].z == (by_id[id].z + 0.001) + std::get<1>(e) && p.v[k].y == -1.0 * id &&
             p.v[k].x == 1.0 * id;
      }
      CHECK(ok);
    }
  // 1 rank: one grid per halo; 2 and 3 ranks: z slabs and an x split at least.
  CHECK(grids_tried >= (size == 1 ? 2 : 3));
}

TEST_CASE("A halo thicker than a slab is refused on every rank", "[mpi][halo]") {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const double thickness = 9.0 / size;
  CHECK_THROWS_AS(parallel::Decomposition(MPI_COMM_WORLD, test_box, 1.01 * thickness), InputError);
  try {
    parallel::Decomposition(MPI_COMM_WORLD, test_box, 1.01 * thickness);
  } catch (const InputError& e) {
    if (size == 1) { // not a matter of ranks: the box itself is lower than the halo
      CHECK(std::string(e.what()).find("is below the ghost halo") != std::string::npos);
    } else {
      CHECK(std::string(e.what()).find("at least as wide as the halo") != std::string::npos);
      CHECK(std::string(e.what()).find("use fewer ranks (at most ") != std::string::npos);
    }
  }
  parallel::Decomposition ok(MPI_COMM_WORLD, test_box, 0.5 * thickness);
  Particles p;
  CHECK_THROWS_AS(ok.build_ghosts(p, 1.5 * thickness), InputError);
  CHECK(ok.owner_of({0.0, 0.0, -0.1}) == size - 1);
  CHECK(ok.owner_of({0.0, 0.0, 9.05}) == 0);
}

TEST_CASE("Reproducible sum is the same for any split of the terms over ranks",
          "[mpi][halo][reduction]") {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  std::vector<double> all(1000);
  for (int k = 0; k < 1000; ++k)
    all[k] = std::pow(-1.3, k % 37) * (1.0 + 1e-3 * k) * 1e-4;
  // Rank-dependent split (uneven, interleaved) versus the whole set on one rank.
  std::vector<double> mine;
  for (int k = 0; k < 1000; ++k)
    if ((k * 7 + k / 13) % size == rank)
      mine.push_back(all[k]);
  const double split = parallel::reproducible_sum(MPI_COMM_WORLD, mine);
  const double whole = parallel::reproducible_sum(MPI_COMM_SELF, all);
  double naive = 0.0;
  for (double a : all)
    naive += a;
  CHECK(split == whole); // bit-identical
  CHECK(split == Approx(naive).epsilon(1e-12));
  const std::vector<double> two =
      parallel::reproducible_sums(MPI_COMM_WORLD, std::vector<double>{1.0, 0.0}, 2);
  CHECK(two[0] == static_cast<double>(size));
  CHECK(two[1] == 0.0);
  // Terms on a grid of 2^-40 (exact in the fixed point): the sum is the exact sum rounded once,
  // at any split and any number of terms; a plain double sum of the same terms is not.
  std::vector<double> grid, grid_mine;
  std::int64_t exact = 0;
  for (std::int64_t k = 0; k < 20000; ++k) {
    const std::int64_t m = (k * 2654435761LL) % (std::int64_t{1} << 46) - (std::int64_t{1} << 45);
    exact += m;
    grid.push_back(std::ldexp(static_cast<double>(m), -40));
    if (k % size == rank)
      grid_mine.push_back(grid.back());
  }
  const double want = std::ldexp(static_cast<double>(exact), -40);
  CHECK(parallel::reproducible_sum(MPI_COMM_WORLD, grid_mine) == want);
  CHECK(parallel::reproducible_sum(MPI_COMM_SELF, grid) == want);
  double plain = 0.0;
  for (double g : grid)
    plain += g;
  CHECK(plain != want); // the case is one a plain sum gets wrong
  // A non-finite term gives a non-finite sum (no fixed point for it).
  const std::vector<double> bad{1.0, std::numeric_limits<double>::infinity()};
  CHECK(std::isinf(parallel::reproducible_sum(MPI_COMM_SELF, bad)));
}
