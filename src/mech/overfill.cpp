// Redistribution of the water of overfilled cells (overfill.hpp).
#include "wetpack/mech/overfill.hpp"

#include <algorithm>

namespace wetpack::mech {

OverfillResult redistribute_overfill(std::span<const int> face_begin,
                                     std::span<const int> face_cell, std::span<double> V,
                                     std::span<const double> void_volume, double margin) {
  const std::size_t n = V.size();
  OverfillResult out;
  const double keep = 1.0 - margin;
  for (std::size_t i = 0; i < n; ++i) {
    const double cap = keep * void_volume[i];
    if (!(V[i] > cap))
      continue;
    ++out.cells;
    double excess = V[i] - cap;
    double free_total = 0.0;
    for (int f = face_begin[i]; f < face_begin[i + 1]; ++f) {
      const auto j = static_cast<std::size_t>(face_cell[f]);
      if (j < n && j != i)
        free_total += std::max(0.0, keep * void_volume[j] - V[j]);
    }
    const double give = std::min(excess, free_total);
    if (give > 0.0) {
      double given = 0.0;
      for (int f = face_begin[i]; f < face_begin[i + 1]; ++f) {
        const auto j = static_cast<std::size_t>(face_cell[f]);
        if (j >= n || j == i)
          continue;
        const double free_j = std::max(0.0, keep * void_volume[j] - V[j]);
        const double share = give * (free_j / free_total);
        V[j] += share;
        given += share;
      }
      V[i] -= given; // exactly what the neighbours received: water is conserved
      out.moved += given;
      excess -= given;
    }
    out.left += std::max(0.0, V[i] - cap);
  }
  return out;
}

} // namespace wetpack::mech
