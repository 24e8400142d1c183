// MPI test (1, 2, 3 ranks; 4 in the grid case): random insertion with its radius queue
// distributed over the ranks — each draws and holds about N/P of the sorted radii, released
// grains go back to the queue's front held by their ranks — places the same grains, bit for
// bit, as a serial insertion on MPI_COMM_SELF: continuous radii, radii with atoms (equal values
// across block ends), one radius for all (each sends grains back to the queue), and fewer
// grains than ranks; a failed insertion and a bad radius end with the serial message. No rank holds
// more of the queue than ceil(N/P) plus the longest front of released grains.
#include <catch2/catch.hpp>
#include <mpi.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "support/grain_gather.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/hash.hpp"
#include "wetpack/dem/insertion.hpp"

using namespace wetpack;
using namespace wetpack::dem;

namespace {

struct Placed {
  std::int64_t id;
  Vec3 x;
  double radius;
};

std::vector<Placed> gather(MPI_Comm comm, const Particles& p) {
  std::vector<Placed> mine;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    mine.push_back({p.id[i], p.x[i], p.radius[i]});
  std::vector<Placed> all = test::allgather_records(comm, mine);
  std::sort(all.begin(), all.end(), [](const Placed& a, const Placed& b) { return a.id < b.id; });
  return all;
}

bool same(const std::vector<Placed>& a, const std::vector<Placed>& b) {
  if (a.size() != b.size())
    return false;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (a[k].id != b[k].id || a[k].radius != b[k].radius || a[k].x.x != b[k].x.x ||
        a[k].x.y != b[k].x.y || a[k].x.z != b[k].x.z)
      return false;
  return true;
}

struct Case {
  std::string name;
  geometry::Box box;
  InsertionParams ip;
};

std::vector<Case> cases() {
  std::vector<Case> out;
  InsertionParams ip;
  ip.n_grains = 400;
  ip.solid_fraction = 0.3;
  ip.seed = 4;
  out.push_back({"uniform radii", geometry::Box{{6.0, 6.0, 10.0}}, ip});
  // Three atoms (r_min, the middle, r_max) and a continuous part: long runs of equal radii
  // that cross the ranks' block ends.
  InsertionParams atoms = ip;
  atoms.radius_sampler = [](std::uint64_t h) {
    const int k = static_cast<int>(h % 5);
    return k == 0 ? 0.475 : k == 1 ? 0.5 : k == 2 ? 0.525 : 0.475 + 0.05 * unit_real(h >> 3);
  };
  atoms.mean_radius_cubed = 0.0; // estimated from the sampler
  out.push_back({"radii with atoms", geometry::Box{{6.0, 6.0, 10.0}}, atoms});
  InsertionParams mono = ip;
  mono.radius_min = mono.radius_max = 0.5;
  out.push_back({"one radius", geometry::Box{{6.0, 6.0, 10.0}}, mono});
  InsertionParams few = ip;
  few.n_grains = 2;
  few.solid_fraction = 0.001;
  out.push_back({"fewer grains than ranks", geometry::Box{{6.0, 6.0, 6.0}}, few});
  return out;
}

} // namespace

TEST_CASE("Random insertion with a distributed radius queue equals the serial one",
          "[mpi][insertion]") {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  for (const Case& c : cases()) {
    SECTION(c.name) {
      parallel::Decomposition decomp(MPI_COMM_WORLD, c.box, 1.2);
      Particles p;
      const InsertionResult par = random_insertion(c.ip, decomp, p);
      const std::vector<Placed> all = gather(MPI_COMM_WORLD, p);
      REQUIRE(static_cast<std::int64_t>(all.size()) == c.ip.n_grains);
      const std::int64_t share = (c.ip.n_grains + size - 1) / size;
      INFO(c.name << " at " << size << " ranks: queue items held " << par.queue_items_max
                  << ", released " << par.released << " (front at most " << par.front_max
                  << "), rounds " << par.rounds);
      CHECK(par.queue_items_max <= share + par.front_max);
      if (c.ip.n_grains > 100)
        CHECK(par.released > 0); // the front of the queue is exercised
      if (rank == 0) {
        parallel::Decomposition serial(MPI_COMM_SELF, c.box, 1.2);
        Particles q;
        const InsertionResult ser = random_insertion(c.ip, serial, q);
        CHECK(same(all, gather(MPI_COMM_SELF, q)));
        CHECK(par.rounds == ser.rounds);
        CHECK(par.released == ser.released);
        CHECK(par.front_max == ser.front_max);
        CHECK(par.radius_scale == ser.radius_scale);
      }
    }
  }
}

TEST_CASE("A bad radius from the sampler is reported alike on every rank count",
          "[mpi][insertion]") {
  // Draws j = 123 and j = 250 are out of range (on different ranks at 2 and 3 ranks): every
  // rank throws the serial draw's message, which names the first.
  InsertionParams ip;
  ip.n_grains = 300;
  ip.seed = 2;
  ip.mean_radius_cubed = 0.125;
  std::uint64_t bad_hash = 0, later_bad_hash = 0;
  {
    // The hash of draw 123, found by a sampler that records what it is asked (serial draw
    // order is j = 0, 1, ...).
    std::vector<std::uint64_t> seen;
    InsertionParams probe = ip;
    probe.radius_sampler = [&seen](std::uint64_t h) {
      seen.push_back(h);
      return 0.5;
    };
    parallel::Decomposition serial(MPI_COMM_SELF, geometry::Box{{6.0, 6.0, 10.0}}, 1.2);
    Particles q;
    random_insertion(probe, serial, q);
    REQUIRE(seen.size() >= 300);
    bad_hash = seen[123];
    later_bad_hash = seen[250];
  }
  ip.radius_sampler = [bad_hash, later_bad_hash](std::uint64_t h) {
    return h == bad_hash ? 0.7 : h == later_bad_hash ? 0.9 : 0.5;
  };
  parallel::Decomposition decomp(MPI_COMM_WORLD, geometry::Box{{6.0, 6.0, 10.0}}, 1.2);
  Particles p;
  CHECK_THROWS_WITH(random_insertion(ip, decomp, p),
                    "random insertion: the radius sampler returned 0.7 outside [0.475, 0.525]");
}

TEST_CASE("An insertion that cannot place every grain fails alike on every rank count",
          "[mpi][insertion]") {
  InsertionParams ip;
  ip.n_grains = 400;
  ip.solid_fraction = 0.36;
  ip.seed = 11;
  ip.max_rounds = 20;
  const geometry::Box box{{6.0, 6.0, 10.0}};
  std::string serial_message = "(none)", message = "(none)";
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank == 0) {
    parallel::Decomposition serial(MPI_COMM_SELF, box, 1.2);
    Particles q;
    try {
      random_insertion(ip, serial, q);
    } catch (const RunError& e) {
      serial_message = e.what();
    }
  }
  parallel::Decomposition decomp(MPI_COMM_WORLD, box, 1.2);
  Particles p;
  try {
    random_insertion(ip, decomp, p);
  } catch (const RunError& e) {
    message = e.what();
  }
  CHECK(message.rfind("random insertion placed only ", 0) == 0);
  if (rank == 0)
    CHECK(message == serial_message);
}
