// geometry::validate_imported_packing at 1, 2 and 3 ranks (issue 8, item 8): a jittered
// lattice without overlaps passes; one extra grain overlapping a lattice grain is found
// wherever the pair sits (inside a slab, across a slab face, across the periodic cut in z and
// in x), the same worst pair is named at every rank count, and the cell list finds exactly
// the pairs a brute-force search over all grains finds. Each rank passes only its slab.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "wetpack/core/error.hpp"
#include "wetpack/geometry/packing.hpp"

using namespace wetpack;
using Catch::Matchers::Contains;

namespace {

constexpr int N = 8; // lattice points per side
constexpr double SPACING = 1.25, RADIUS = 0.5, JITTER = 0.1;

geometry::Box lattice_box() {
  geometry::Box box;
  box.length = {N * SPACING, N * SPACING, N * SPACING};
  return box;
}

/// All grains of the file: the jittered lattice (rows 0..N³-1), lines counted from 3 as in a
/// CSV with a box line and a header; deterministic, so every rank builds the same list.
std::vector<geometry::ImportedGrain> lattice() {
  std::vector<geometry::ImportedGrain> all;
  for (int k = 0; k < N; ++k)
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i) {
        const auto id = static_cast<std::int64_t>(all.size());
        const auto h = geometry::splitmix64(static_cast<std::uint64_t>(id));
        const double jx = JITTER * (2 * geometry::unit_real(h) - 1);
        const double jy = JITTER * (2 * geometry::unit_real(geometry::splitmix64(h)) - 1);
        const double jz = JITTER * (2 * geometry::unit_real(geometry::splitmix64(h + 1)) - 1);
        all.push_back(
            {id,
             {(i + 0.5) * SPACING + jx, (j + 0.5) * SPACING + jy, (k + 0.5) * SPACING + jz},
             RADIUS,
             id + 3});
      }
  return all;
}

/// The grains of this rank's slab (what an importer keeps), positions wrapped.
std::vector<geometry::ImportedGrain> my_slab(const geometry::Box& box,
                                             std::vector<geometry::ImportedGrain> all) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const double lo = box.length.z * rank / size, hi = box.length.z * (rank + 1) / size;
  std::vector<geometry::ImportedGrain> mine;
  for (auto g : all) {
    g.x = box.wrap(g.x);
    if (g.x.z >= lo && g.x.z < hi)
      mine.push_back(g);
  }
  return mine;
}

/// The message validate_imported_packing throws ("" when it accepts the grains).
std::string verdict(const geometry::Box& box, const std::vector<geometry::ImportedGrain>& all,
                    double tol) {
  try {
    geometry::validate_imported_packing(MPI_COMM_WORLD, box, my_slab(box, all), "p.csv", tol);
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

} // namespace

TEST_CASE("packing check: a lattice without overlaps passes", "[geometry][mpi]") {
  CHECK(verdict(lattice_box(), lattice(), geometry::kDefaultOverlapTolerance).empty());
}

TEST_CASE("packing check: an overlapping grain is found wherever the pair sits",
          "[geometry][mpi]") {
  const auto box = lattice_box();
  // Lattice grains g next to the middle of a slab, the slab faces at 2 and 3 ranks, and the
  // periodic cut in z and in x. The extra grain replaces g's lattice neighbour in the direction
  // of d and sits exactly 0.75 from g (overlap 0.25 = 50 % of R), across the face or cut.
  struct Pair {
    int i, j, k;
    Vec3 d;
  };
  const std::vector<Pair> pairs = {
      {3, 3, 2, {0, 0, 0.75}},     // inside a slab (1 rank), across z = L/3 (3 ranks)
      {2, 5, 4, {0, 0, -0.75}},    // across z = L/2 (2 ranks)
      {4, 1, 5, {0, 0, -0.75}},    // across z = 2L/3 (3 ranks)
      {6, 6, 0, {0, 0, -0.75}},    // across the periodic cut z = 0
      {1, 2, N - 1, {0, 0, 0.75}}, // across the periodic cut z = L, from above
      {0, 4, 3, {-0.75, 0, 0}},    // across the periodic cut x = 0
  };
  for (const Pair& p : pairs) {
    auto all = lattice();
    const int row = (p.k * N + p.j) * N + p.i;
    const Vec3 g = all[static_cast<std::size_t>(row)].x;
    auto step = [](double v) { return v > 0 ? 1 : (v < 0 ? -1 : 0); };
    const int ni = (p.i + step(p.d.x) + N) % N, nj = (p.j + step(p.d.y) + N) % N,
              nk = (p.k + step(p.d.z) + N) % N;
    const auto neighbour = static_cast<std::size_t>((nk * N + nj) * N + ni);
    const std::int64_t line = static_cast<std::int64_t>(all.size()) + 3;
    all.erase(all.begin() + static_cast<std::ptrdiff_t>(neighbour));
    all.push_back({line - 3, box.wrap(g + (0.75 / norm(p.d)) * p.d), RADIUS, line});
    INFO("lattice point " << p.i << "," << p.j << "," << p.k);
    CHECK_THAT(verdict(box, all, geometry::kDefaultOverlapTolerance),
               Contains("p.csv:" + std::to_string(row + 3) + ": grain overlaps the grain of line " +
                        std::to_string(line) + " by 50 % of the smaller radius"));
  }
}

TEST_CASE("packing check: the cell list finds the pairs brute force finds", "[geometry][mpi]") {
  // Lattice with spacing shrunk so that some neighbours overlap: the tolerance that passes is
  // the largest overlap of any pair, found by brute force over all grains (minimum image).
  auto all = lattice();
  geometry::Box box = lattice_box();
  const double squeeze = 0.82;
  box.length = squeeze * box.length;
  for (auto& g : all)
    g.x = box.wrap(squeeze * g.x);
  double worst = 0.0;
  for (std::size_t i = 0; i < all.size(); ++i)
    for (std::size_t j = i + 1; j < all.size(); ++j) {
      const Vec3 d = box.minimum_image(all[j].x - all[i].x);
      worst = std::max(worst, (2 * RADIUS - norm(d)) / RADIUS);
    }
  REQUIRE(worst > 0.01);
  CHECK(verdict(box, all, worst * (1 + 1e-9)).empty());
  CHECK_THAT(verdict(box, all, worst * (1 - 1e-6)), Contains("grain overlaps the grain of line"));
}

TEST_CASE("packing check: duplicated, non-finite, non-positive and too large grains",
          "[geometry][mpi]") {
  const auto box = lattice_box();
  auto dup = lattice();
  dup.push_back({static_cast<std::int64_t>(dup.size()), dup[40].x, RADIUS, 999});
  CHECK_THAT(verdict(box, dup, 0.05),
             Contains("p.csv:43: grain has the same centre as the grain of line 999"));
  auto nan = lattice();
  nan[10].x.y = std::nan("");
  CHECK_THAT(verdict(box, nan, 0.05), Contains("p.csv:13: coordinate y is not a finite number"));
  auto neg = lattice();
  neg[11].radius = -1.0;
  CHECK_THAT(verdict(box, neg, 0.05), Contains("p.csv:14: radius -1 is not positive"));
  auto big = lattice();
  big[12].radius = 3.0;
  CHECK_THAT(verdict(box, big, 0.05),
             Contains("p.csv:15: grain of radius 3 is too large for the box"));
}
