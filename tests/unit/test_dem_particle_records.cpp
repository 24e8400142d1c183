// Unit tests of the grain store's own records (dem/particles.cpp, parallel::GrainRecords):
// a migration record carries every field and the spring history, removal keeps the order,
// ghost and motion records apply the z shift, and the owned grains sort by id. The slab
// decomposition moves these records unchanged, so its bit-identity across ranks rests on them.
#include <catch2/catch.hpp>

#include <vector>

#include "wetpack/dem/particles.hpp"

using wetpack::Vec3;
using wetpack::dem::Particles;

namespace {

/// Three owned grains with distinct fields and one spring on grain 1.
Particles three_grains() {
  Particles p;
  for (int k = 0; k < 3; ++k)
    p.push_back(30 - 10 * k, {1.0 + k, 2.0, 3.0 * k}, {0.1 * k, 0.2, 0.3}, {k * 1.0, 0.0, -1.0},
                0.5 + 0.1 * k, 2.0 + k);
  p.n_owned = 3;
  p.force[1] = {4.0, 5.0, 6.0};
  p.torque[1] = {-1.0, -2.0, -3.0};
  p.springs[1] = {{7, {1e-3, 2e-3, 3e-3}}, {9, {4e-3, 0.0, 0.0}}};
  return p;
}

} // namespace

TEST_CASE("a migration record carries every field and the spring history", "[unit][dem]") {
  const Particles src = three_grains();
  std::vector<char> bytes;
  src.pack_owned(1, bytes);
  Particles dst;
  dst.unpack_owned(bytes);
  REQUIRE(dst.size() == 1);
  CHECK(dst.n_owned == 1);
  CHECK(dst.id[0] == src.id[1]);
  CHECK(dst.x[0].x == src.x[1].x);
  CHECK(dst.v[0].x == src.v[1].x);
  CHECK(dst.omega[0].x == src.omega[1].x);
  CHECK(dst.force[0].z == 6.0);
  CHECK(dst.torque[0].y == -2.0);
  CHECK(dst.radius[0] == src.radius[1]);
  CHECK(dst.mass[0] == src.mass[1]);
  REQUIRE(dst.springs[0].size() == 2);
  CHECK(dst.springs[0][1].other_id == 9);
  CHECK(dst.springs[0][0].spring.z == 3e-3);
}

TEST_CASE("removing leaving grains keeps the order; sorting puts ids in order", "[unit][dem]") {
  Particles p = three_grains(); // ids 30, 20, 10
  const std::vector<char> leaving = {0, 1, 0};
  p.remove_owned(leaving);
  REQUIRE(p.n_owned == 2);
  CHECK(p.id == std::vector<std::int64_t>{30, 10});
  p.sort_owned_by_id();
  CHECK(p.id == std::vector<std::int64_t>{10, 30});
  CHECK(p.x[0].z == 6.0);  // grain 10 kept its centre
  CHECK(p.mass[1] == 2.0); // and grain 30 its mass
}

TEST_CASE("ghost and motion records shift z only", "[unit][dem]") {
  Particles p = three_grains();
  std::vector<double> ghost;
  p.pack_ghost(2, ghost);
  REQUIRE(ghost.size() == p.ghost_record_size());
  p.append_ghost(p.id[2], ghost.data(), 10.0);
  REQUIRE(p.n_ghost() == 1);
  CHECK(p.id[3] == 10);
  CHECK(p.x[3].x == p.x[2].x);
  CHECK(p.x[3].z == p.x[2].z + 10.0);
  CHECK(p.radius[3] == p.radius[2]);
  CHECK(p.mass[3] == p.mass[2]);
  CHECK(p.springs[3].empty());

  p.v[2] = {9.0, 8.0, 7.0};
  std::vector<double> motion;
  p.pack_motion(2, motion);
  REQUIRE(motion.size() == p.motion_record_size());
  p.unpack_motion(3, motion.data(), -10.0);
  CHECK(p.x[3].z == p.x[2].z - 10.0);
  CHECK(p.v[3].y == 8.0);

  const wetpack::geometry::GrainView view = p.view();
  CHECK(view.size() == 4);
  CHECK(view.n_owned == 3);
  CHECK(view.radius[3] == p.radius[2]);
}
