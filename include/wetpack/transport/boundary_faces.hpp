// Named boundary face sets of the cell graph (MODEL.md §5): the hydraulic column is cut at the
// periodic z plane, and a bridge across the cut carries no water between its cells but the
// boundary flux of its owned cell instead. A set holds (owned cell, face, outer side) triples;
// `top` and `bottom` come from the graph's named boundary cell sets, and a porous plate or a
// wall is one more named set. Every other face of an owned cell is an interior face.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "wetpack/geometry/cell_graph.hpp"

namespace wetpack::transport {

/// The side of the column a boundary face leaves it through (along z).
enum class Side { Top, Bottom };

/// One boundary face: face `face` (graph CSR index) of owned cell `cell`, leaving the sample
/// through `side`.
struct BoundaryFace {
  int cell = 0;
  int face = 0;
  Side side = Side::Top;
};

/// The boundary faces of a named set, in the order of the owned cells and their faces.
struct BoundaryFaceSet {
  std::string name;
  std::vector<BoundaryFace> faces;
};

/// All named boundary face sets of a graph and the interior faces (faces in no set).
class BoundaryFaces {
public:
  BoundaryFaces() = default;
  /// Builds `top` and `bottom` from graph.boundary (cells) and the faces that cross the cut
  /// on that side. Not owned: graph.
  explicit BoundaryFaces(const geometry::CellGraph& graph);

  /// Adds (or replaces) a named set, e.g. a porous plate; interior faces are recomputed.
  void add(BoundaryFaceSet set);
  /// The set called `name`; throws RunError naming the known sets if there is none.
  const BoundaryFaceSet& set(const std::string& name) const;
  bool has(const std::string& name) const { return sets_.count(name) != 0; }
  /// Faces of owned cells that belong to no boundary set, ascending.
  const std::vector<int>& interior() const { return interior_; }

private:
  void find_interior();
  const geometry::CellGraph* graph_ = nullptr; // not owned
  std::map<std::string, BoundaryFaceSet> sets_;
  std::vector<int> interior_;
};

} // namespace wetpack::transport
