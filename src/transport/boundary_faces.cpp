// Named boundary face sets from the cell graph (MODEL.md §5); see boundary_faces.hpp. This is
// the one place where the z cut's sign (graph.face_cut) is read: the terms see named sets.
#include "wetpack/transport/boundary_faces.hpp"

#include "wetpack/core/error.hpp"

namespace wetpack::transport {

BoundaryFaces::BoundaryFaces(const geometry::CellGraph& graph) : graph_(&graph) {
  // graph.face_cut: +1 the face crosses the cut upwards (leaves through the top), −1 downwards.
  struct Named {
    const char* name;
    Side side;
    int cut;
  };
  for (const Named& n : {Named{"top", Side::Top, +1}, Named{"bottom", Side::Bottom, -1}}) {
    BoundaryFaceSet s{n.name, {}};
    const auto it = graph.boundary.find(n.name);
    if (it != graph.boundary.end())
      for (const int i : it->second)
        for (int f = graph.face_begin[i]; f < graph.face_begin[i + 1]; ++f)
          if (graph.face_cut[f] == n.cut)
            s.faces.push_back({i, f, n.side});
    sets_[n.name] = std::move(s);
  }
  find_interior();
}

void BoundaryFaces::add(BoundaryFaceSet set) {
  std::string name = set.name;
  sets_[name] = std::move(set);
  find_interior();
}

const BoundaryFaceSet& BoundaryFaces::set(const std::string& name) const {
  const auto it = sets_.find(name);
  if (it != sets_.end())
    return it->second;
  std::string known;
  for (const auto& [n, s] : sets_)
    known += (known.empty() ? "" : ", ") + n;
  throw RunError("no boundary face set '" + name + "' (known: " + known + ")");
}

void BoundaryFaces::find_interior() {
  // A face on the z cut joins two cells that are not neighbours in the column, so it is never
  // interior even when no set claims it.
  std::vector<char> boundary(graph_->n_faces(), 0);
  for (std::size_t f = 0; f < graph_->n_faces(); ++f)
    boundary[f] = graph_->face_cut[f] != 0;
  for (const auto& [name, s] : sets_)
    for (const BoundaryFace& b : s.faces)
      boundary[static_cast<std::size_t>(b.face)] = 1;
  interior_.clear();
  for (std::size_t f = 0; f < graph_->n_faces(); ++f)
    if (!boundary[f])
      interior_.push_back(static_cast<int>(f));
}

} // namespace wetpack::transport
