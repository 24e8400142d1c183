// Verification of the named boundary face sets (MODEL.md §5): on a tessellated periodic
// lattice, `top` and `bottom` hold exactly the faces of the graph's top/bottom cells that cross
// the z cut on their side, every other face is interior, and an added set (a porous plate)
// takes its faces out of the interior.
#include <catch2/catch.hpp>

#include <algorithm>

#include "support/test_graphs.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/transport/boundary_faces.hpp"

using namespace wetpack;

TEST_CASE("boundary face sets: top and bottom are the faces across the z cut, the rest interior") {
  geometry::Box box;
  const geometry::CellGraph g = test::lattice_graph(4, 4, 6, 7, box);
  const transport::BoundaryFaces faces(g);
  std::size_t cut_up = 0, cut_down = 0;
  for (std::size_t f = 0; f < g.n_faces(); ++f) {
    cut_up += g.face_cut[f] > 0;
    cut_down += g.face_cut[f] < 0;
  }
  const auto& top = faces.set("top").faces;
  const auto& bottom = faces.set("bottom").faces;
  CHECK(top.size() == cut_up);
  CHECK(bottom.size() == cut_down);
  CHECK(!top.empty());
  for (const auto& b : top) {
    CHECK(b.side == transport::Side::Top);
    CHECK(g.face_cut[b.face] == +1);
    CHECK(b.face >= g.face_begin[b.cell]);
    CHECK(b.face < g.face_begin[b.cell + 1]);
  }
  for (const auto& b : bottom)
    CHECK(g.face_cut[b.face] == -1);
  CHECK(faces.interior().size() + top.size() + bottom.size() == g.n_faces());
  for (const int f : faces.interior())
    CHECK(g.face_cut[f] == 0);
  CHECK_THROWS_AS(faces.set("plate"), RunError);
}

TEST_CASE("boundary face sets: an added set (porous plate) leaves the interior") {
  geometry::Box box;
  const geometry::CellGraph g = test::lattice_graph(4, 4, 6, 7, box);
  transport::BoundaryFaces faces(g);
  const std::size_t before = faces.interior().size();
  transport::BoundaryFaceSet plate{"plate", {}};
  const int f = faces.interior().front(); // the first interior face, and its owned cell
  int cell = 0;
  while (f >= g.face_begin[cell + 1])
    ++cell;
  plate.faces.push_back({cell, f, transport::Side::Bottom});
  faces.add(plate);
  REQUIRE(faces.has("plate"));
  CHECK(faces.interior().size() == before - 1);
  CHECK(std::find(faces.interior().begin(), faces.interior().end(), plate.faces[0].face) ==
        faces.interior().end());
}
