// The volume of a sphere, written once: grain masses, solid volumes, porosities and the
// tessellation's grain volumes all use this expression, so they agree bit for bit.
#pragma once
#include <numbers>

namespace wetpack {

/// 4/3 π r³ [length³], evaluated as (4/3 π)·r·r·r.
constexpr double sphere_volume(double r) {
  return 4.0 / 3.0 * std::numbers::pi * r * r * r;
}

} // namespace wetpack
