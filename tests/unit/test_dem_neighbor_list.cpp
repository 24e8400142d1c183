// Unit test: the linked-cell Verlet list (with slab ghosts for z periodicity) finds exactly
// the pairs of a brute-force O(N²) search over all 27 periodic images, for size ratio 10.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <tuple>

#include "wetpack/core/error.hpp"
#include "wetpack/dem/neighbor_list.hpp"
#include "wetpack/parallel/decomposition.hpp"

using namespace wetpack;
using namespace wetpack::dem;

TEST_CASE("Neighbour list equals brute force with size ratio 10 and periodic images",
          "[dem][neighbor]") {
  const geometry::Box box{{4.5, 5.0, 5.5}};
  const double skin = 0.07, r_min = 0.05, r_max = 0.5;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Particles p;
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    // Big grains are rare; overlaps are allowed (only the geometry is tested).
    const double r = u(rng) < 0.05 ? r_max : r_min + (0.15 - r_min) * u(rng);
    p.push_back(1000 - 2 * i, {u(rng) * 4.5, u(rng) * 5.0, u(rng) * 5.5}, {}, {}, r, 1.0);
  }
  p.x[0] = {0.01, 0.02, 0.01}; // a big grain in a corner touches images across all faces
  p.radius[0] = r_max;
  p.x[1] = {4.49, 4.99, 5.49};
  p.radius[1] = r_max;
  p.n_owned = n;
  for (double scale : {1.0, 0.8}) {
    const double halo = 2.0 * r_max * scale + skin;
    parallel::Decomposition decomp(MPI_COMM_SELF, box, halo);
    Particles q = p;
    decomp.migrate(q);
    decomp.build_ghosts(q);
    NeighborList list;
    list.build(q, box, skin, scale);

    // Owned index of each id, to turn ghost entries back into integer images.
    std::map<std::int64_t, std::size_t> owned;
    for (std::size_t i = 0; i < q.n_owned; ++i)
      owned[q.id[i]] = i;
    using Pair = std::tuple<std::int64_t, std::int64_t, int, int, int>;
    std::set<Pair> found;
    for (std::size_t i = 0; i < q.n_owned; ++i) {
      std::int64_t last = -1;
      for (std::size_t k = list.begin(i); k < list.end(i); ++k) {
        const std::uint32_t j = list.neighbor(k);
        CHECK(q.id[j] > last); // sorted by global id, no duplicates
        last = q.id[j];
        const Vec3 shifted = q.x[j] + list.image(k) - q.x[owned[q.id[j]]];
        const Pair pr{q.id[i], q.id[j], static_cast<int>(std::lround(shifted.x / box.length.x)),
                      static_cast<int>(std::lround(shifted.y / box.length.y)),
                      static_cast<int>(std::lround(shifted.z / box.length.z))};
        CHECK(found.insert(pr).second);
      }
    }
    std::set<Pair> brute;
    for (std::size_t i = 0; i < q.n_owned; ++i)
      for (std::size_t j = 0; j < q.n_owned; ++j)
        for (int a = -1; a <= 1; ++a)
          for (int b = -1; b <= 1; ++b)
            for (int c = -1; c <= 1; ++c) {
              if (i == j)
                continue;
              const Vec3 img{a * box.length.x, b * box.length.y, c * box.length.z};
              const Vec3 d = q.x[j] + img - q.x[i];
              const double cut = scale * (q.radius[i] + q.radius[j]) + skin;
              if (dot(d, d) < cut * cut)
                brute.insert({q.id[i], q.id[j], a, b, c});
            }
    INFO("scale " << scale << ": list " << found.size() << " pairs, brute force " << brute.size());
    CHECK(brute.size() > 150);
    CHECK(found == brute);
  }
}

TEST_CASE("Neighbour list refuses a box narrower than twice the interaction range",
          "[dem][neighbor]") {
  const geometry::Box box{{1.5, 5.0, 5.0}};
  Particles p;
  p.push_back(0, {0.5, 0.5, 0.5}, {}, {}, 0.5, 1.0);
  p.n_owned = 1;
  NeighborList list;
  CHECK_THROWS_AS(list.build(p, box, 0.1, 1.0), InputError);
}

TEST_CASE("Neighbour list refuses a non-finite position, naming the grain", "[dem][neighbor]") {
  const geometry::Box box{{5.0, 5.0, 5.0}};
  Particles p;
  p.push_back(0, {0.5, 0.5, 0.5}, {}, {}, 0.5, 1.0);
  p.push_back(7, {2.5, std::numeric_limits<double>::quiet_NaN(), 0.5}, {}, {}, 0.5, 1.0);
  p.n_owned = 2;
  NeighborList list;
  CHECK_THROWS_WITH(list.build(p, box, 0.1, 1.0),
                    Catch::Contains("grain 7 has a non-finite position"));
}
