// The periodic simulation box [0,Lx) x [0,Ly) x [0,Lz), z vertical (MODEL.md §1).
#pragma once
#include <cmath>

#include "wetpack/core/vec3.hpp"

namespace wetpack::geometry {

/// Orthorhombic periodic box with its lower corner at the origin. Lengths in grain-diameter units.
struct Box {
  Vec3 length{1.0, 1.0, 1.0};

  double volume() const { return length.x * length.y * length.z; }

  /// Minimum-image displacement in the periodic directions flagged (x, y, z).
  Vec3 minimum_image(Vec3 d, bool px = true, bool py = true, bool pz = true) const {
    if (px)
      d.x -= length.x * std::nearbyint(d.x / length.x);
    if (py)
      d.y -= length.y * std::nearbyint(d.y / length.y);
    if (pz)
      d.z -= length.z * std::nearbyint(d.z / length.z);
    return d;
  }

  /// Wraps a coordinate into [0, L) in every direction.
  Vec3 wrap(Vec3 p) const {
    for (int k = 0; k < 3; ++k) {
      p[k] -= length[k] * std::floor(p[k] / length[k]);
      if (p[k] >= length[k])
        p[k] -= length[k]; // guards -0.0 / rounding at the top edge
    }
    return p;
  }
};

} // namespace wetpack::geometry
