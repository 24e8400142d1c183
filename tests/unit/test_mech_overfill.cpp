// The redistribution of an overfilled cell's water (mech/overfill.hpp): conserved, no cell left
// above its cap when the neighbours have room, shares proportional to free void, ghosts and
// full neighbours take nothing, and what cannot be placed is reported.
#include <catch2/catch.hpp>

#include <numeric>
#include <vector>

#include "wetpack/mech/overfill.hpp"

using namespace wetpack;

namespace {

/// The faces (CSR) of a chain of n cells, 0 - 1 - ... - (n - 1).
struct Chain {
  std::vector<int> begin, cell;
};
Chain chain(int n) {
  Chain c;
  c.begin.assign(1, 0);
  for (int i = 0; i < n; ++i) {
    if (i > 0)
      c.cell.push_back(i - 1);
    if (i < n - 1)
      c.cell.push_back(i + 1);
    c.begin.push_back(static_cast<int>(c.cell.size()));
  }
  return c;
}

} // namespace

TEST_CASE("overfill: the excess goes to the owned neighbours by free void, conserved",
          "[mech][overfill]") {
  // Cell 0 (void 1.0, water 1.2) with neighbours 1 (void 2, water 0.5), 2 (void 1, water 0.8),
  // 3 (void 1, water 1.0: full) and a ghost 4.
  const std::vector<int> begin = {0, 4, 5, 6, 7};
  const std::vector<int> cell = {1, 2, 3, 4, 0, 0, 0};
  std::vector<double> V = {1.2, 0.5, 0.8, 1.0};
  const std::vector<double> voids = {1.0, 2.0, 1.0, 1.0};
  const double margin = 0.01;
  const double before = std::accumulate(V.begin(), V.end(), 0.0);
  const mech::OverfillResult r = mech::redistribute_overfill(begin, cell, V, voids, margin);
  const double after = std::accumulate(V.begin(), V.end(), 0.0);
  CHECK(std::abs(after - before) <= 1e-15 * before);
  CHECK(r.cells == 2); // cells 0 and 3 were above 0.99 V_void
  const double excess0 = 1.2 - 0.99;
  const double free1 = 0.99 * 2.0 - 0.5, free2 = 0.99 - 0.8;
  const double s1 = excess0 * free1 / (free1 + free2), s2 = excess0 * free2 / (free1 + free2);
  // Cell 3 (excess 0.01) has only cell 0 as neighbour, which is at its cap now: its excess
  // goes on to the next ring, cells 1 and 2, by the free void they have left.
  const double r1 = free1 - s1, r2 = free2 - s2;
  CHECK(V[1] == Approx(0.5 + s1 + 0.01 * r1 / (r1 + r2)).epsilon(1e-14));
  CHECK(V[2] == Approx(0.8 + s2 + 0.01 * r2 / (r1 + r2)).epsilon(1e-14));
  CHECK(V[0] == Approx(0.99).epsilon(1e-14));
  CHECK(V[3] == Approx(0.99).epsilon(1e-14));
  CHECK(r.left == 0.0);
  CHECK(r.moved == Approx(excess0 + 0.01).epsilon(1e-14));
  for (std::size_t i = 0; i < V.size(); ++i)
    CHECK(V[i] <= 0.99 * voids[i] * (1 + 1e-15));
}

TEST_CASE("overfill: through a saturated region to the nearest cells with room",
          "[mech][overfill]") {
  // A chain 0 - 1 - ... - 11, every void 1: cell 0 holds 1.5, cells 1..k-1 are at the cap
  // 0.99, cell k has room 0.6. The excess 0.51 lands on cell k (ring k), exactly.
  for (const int k : {1, 3, mech::kOverfillRings}) {
    const int n = 12;
    const Chain c = chain(n);
    std::vector<double> V(n, 0.99), voids(n, 1.0);
    V[0] = 1.5;
    V[static_cast<std::size_t>(k)] = 0.39;
    for (int i = k + 1; i < n; ++i)
      V[static_cast<std::size_t>(i)] = 0.2;
    const double before = std::accumulate(V.begin(), V.end(), 0.0);
    const mech::OverfillResult r = mech::redistribute_overfill(c.begin, c.cell, V, voids, 0.01);
    CHECK(std::accumulate(V.begin(), V.end(), 0.0) == Approx(before).epsilon(1e-15));
    CHECK(r.left == 0.0);
    CHECK(V[0] == Approx(0.99).epsilon(1e-15));
    CHECK(V[static_cast<std::size_t>(k)] == Approx(0.39 + 0.51).epsilon(1e-14));
    for (int i = 1; i < n; ++i)
      if (i != k)
        CHECK(V[static_cast<std::size_t>(i)] == (i < k ? 0.99 : 0.2)); // passed through, untouched
  }
  // Beyond kOverfillRings the excess stays and is reported.
  const int n = mech::kOverfillRings + 3;
  const Chain c = chain(n);
  std::vector<double> V(static_cast<std::size_t>(n), 0.99), voids(static_cast<std::size_t>(n), 1.0);
  V[0] = 1.5;
  V[static_cast<std::size_t>(mech::kOverfillRings + 1)] = 0.2; // one ring too far
  const mech::OverfillResult r = mech::redistribute_overfill(c.begin, c.cell, V, voids, 0.01);
  CHECK(r.left == Approx(0.51).epsilon(1e-14));
  CHECK(V[0] == 1.5);
}

TEST_CASE("overfill: nothing moves when every cell is below its cap", "[mech][overfill]") {
  const std::vector<int> begin = {0, 1, 2};
  const std::vector<int> cell = {1, 0};
  std::vector<double> V = {0.5, 0.98};
  const std::vector<double> voids = {1.0, 1.0};
  const mech::OverfillResult r = mech::redistribute_overfill(begin, cell, V, voids, 0.01);
  CHECK(r.cells == 0);
  CHECK(r.moved == 0.0);
  CHECK(V[0] == 0.5);
  CHECK(V[1] == 0.98);
}
