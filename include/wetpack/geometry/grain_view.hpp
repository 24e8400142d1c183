// A read-only view of the grains a rank tessellates: ids, centres and radii, owned entries
// first, then ghosts. The tessellation needs nothing else, so geometry/ does not depend on
// the DEM's grain store (dem::Particles::view() makes one).
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>

#include "wetpack/core/vec3.hpp"

namespace wetpack::geometry {

/// Grains as parallel arrays of equal length; entries [0, n_owned) are owned, the rest ghost
/// copies (z possibly shifted by ±Lz across the periodic cut). Does not own the arrays, which
/// must outlive the view.
struct GrainView {
  std::span<const std::int64_t> id; ///< global grain id, unique across ranks
  std::span<const Vec3> x;          ///< centre [length]
  std::span<const double> radius;   ///< [length]
  std::size_t n_owned = 0;
  /// Per ghost (entry n_owned + g at g): its owner's z before the image shift, so that a pair's
  /// face vectors can be formed as exact negations of each other (tessellation.cpp). Empty:
  /// every ghost's z is taken as it is.
  std::span<const double> ghost_home_z;

  std::size_t size() const { return id.size(); }
};

} // namespace wetpack::geometry
