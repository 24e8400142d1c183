// Unit tests of the pure XDMF text functions and path helper: the XML of a hand-made snapshot
// carries the counts, shapes, number types and escaped names it was given.
#include <catch2/catch.hpp>

#include "wetpack/core/error.hpp"
#include "wetpack/io/xdmf.hpp"

using namespace wetpack::io;

TEST_CASE("io: XDMF text of a snapshot carries shapes, types and escaped names", "[io][xdmf]") {
  XdmfSnapshot s;
  s.h5_reference = "out/a&b.h5";
  s.n_points = 12;
  s.attributes = {{"radius", "/grains/radius", 1, 1, false, 8, {}},
                  {"velocity", "/grains/velocity", 3, 2, false, 8, {}},
                  {"phase", "/grains/phase", 1, 1, true, 4, {}},
                  {"fabric", "/grains/fabric", 6, 2, false, 8, {}},
                  {"odd", "/grains/odd", 4, 2, false, 8, {}}};
  const std::string text = xdmf_snapshot_text(s);
  CHECK(text.find("<Xdmf Version=\"2.0\"") != std::string::npos);
  CHECK(text.find("NumberOfElements=\"12\" NodesPerElement=\"1\"") != std::string::npos);
  CHECK(text.find("Dimensions=\"12 3\" NumberType=\"Float\" Precision=\"8\">"
                  "out/a&amp;b.h5:/grains/position<") != std::string::npos);
  CHECK(text.find("Name=\"velocity\" AttributeType=\"Vector\"") != std::string::npos);
  CHECK(text.find("Dimensions=\"12\" NumberType=\"Int\" Precision=\"4\"") != std::string::npos);
  CHECK(text.find("AttributeType=\"Tensor6\"") != std::string::npos);
  CHECK(text.find("AttributeType=\"Matrix\"") != std::string::npos);
  CHECK(text.find("<Time") == std::string::npos); // no time given
  s.time = 1.5;
  CHECK(xdmf_snapshot_text(s).find("<Time Value=\"1.5\"/>") != std::string::npos);
  const std::string series = xdmf_series_text({s, s});
  CHECK(series.find("CollectionType=\"Temporal\"") != std::string::npos);
}

TEST_CASE("io: h5_reference is relative to the .xmf's directory", "[io][xdmf]") {
  CHECK(h5_reference("/r/out/snap.xmf", "/r/out/snap.h5") == "snap.h5");
  CHECK(h5_reference("/r/out/run.xmf", "/r/out/snaps/s1.h5") == "snaps/s1.h5");
  CHECK(h5_reference("/r/viz/run.xmf", "/r/out/s1.h5") == "../out/s1.h5");
  CHECK(h5_reference("run.xmf", "s1.h5") == "s1.h5");
}

TEST_CASE("io: a state snapshot drawn on a separate geometry file references both files",
          "[io][xdmf]") {
  XdmfSnapshot geometry;
  geometry.h5_reference = "geometry_0001.h5";
  geometry.n_points = 5;
  geometry.connectivity_dataset = "/grains/vertex";
  geometry.attributes = {{"radius", "/grains/radius", 1, 1, false, 8, {}},
                         {"volume", "/cells/volume", 1, 1, false, 8, {}}};
  XdmfSnapshot state;
  state.h5_reference = "state_0007.h5";
  state.n_points = 5;
  state.time = 2.0;
  state.attributes = {{"S", "/cells/S", 1, 1, false, 8, {}},
                      {"id", "/grains/id", 1, 1, true, 8, {}}};
  const XdmfSnapshot s = with_geometry(state, geometry, {"radius", "id", "volume", "S"});
  REQUIRE(s.attributes.size() == 4);
  CHECK(s.attributes[0].name == "radius");
  CHECK(s.attributes[1].name == "id");
  const std::string text = xdmf_snapshot_text(s);
  CHECK(text.find(">geometry_0001.h5:/grains/position<") != std::string::npos);
  CHECK(text.find(">geometry_0001.h5:/grains/vertex<") != std::string::npos);
  CHECK(text.find(">geometry_0001.h5:/cells/volume<") != std::string::npos);
  CHECK(text.find(">state_0007.h5:/cells/S<") != std::string::npos);
  CHECK(text.find(">state_0007.h5:/grains/id<") != std::string::npos);
  CHECK(text.find("state_0007.h5:/grains/position") == std::string::npos);
  CHECK(text.find(":/cells/volume<") < text.find(":/cells/S<")); // the order given
  // Moving grains: the positions from the state file (the DEM's current ones), the
  // connectivity still from the geometry file.
  XdmfSnapshot moved = s;
  moved.position_dataset = "/mech/position";
  moved.position_reference = state.h5_reference;
  const std::string moved_text = xdmf_snapshot_text(moved);
  CHECK(moved_text.find(">state_0007.h5:/mech/position<") != std::string::npos);
  CHECK(moved_text.find(">geometry_0001.h5:/grains/vertex<") != std::string::npos);
  CHECK(moved_text.find("/grains/position") == std::string::npos);
  CHECK_THROWS_AS(with_geometry(state, geometry, {"radius", "psi"}), wetpack::InputError);
  geometry.n_points = 6;
  CHECK_THROWS_AS(with_geometry(state, geometry, {"radius"}), wetpack::InputError);
}
