// Linked-cell Verlet neighbour list over owned + ghost grains (newton off).
//
// For every owned grain i the list holds every other entry j (owned or ghost) with
// |x_j − x_i|_xy-min-image < s (R_i + R_j) + skin, where s is the common radius scale. x and y
// are periodic by minimum image; z is not: periodic images in z are ghost entries whose z is
// shifted by ±Lz. The x/y image offset of each pair is stored so that forces use the same
// displacement until the next rebuild. Per grain the list is sorted by the neighbour's
// global id, so force sums run in a rank-independent order. Cells are at least the largest
// interaction range wide, so size ratios of 10 and more miss no pair (cost grows with the
// number of small grains per large cell).
#pragma once
#include <cstdint>
#include <vector>

#include "wetpack/core/vec3.hpp"
#include "wetpack/dem/particles.hpp"
#include "wetpack/geometry/box.hpp"

namespace wetpack::dem {

/// Distinct neighbour-cell indices of cell c along a periodic axis with n cells (c − 1, c,
/// c + 1 modulo n; fewer when n < 3). Returns how many were written to `out`.
inline int periodic_neighbors(int c, int n, int out[3]) {
  if (n == 1) {
    out[0] = 0;
    return 1;
  }
  if (n == 2) {
    out[0] = 0;
    out[1] = 1;
    return 2;
  }
  out[0] = (c + n - 1) % n;
  out[1] = c;
  out[2] = (c + 1) % n;
  return 3;
}

/// CSR neighbour list. Rebuild with build(); check staleness with max_displacement().
class NeighborList {
public:
  /// Builds the list. `skin` [length] ≥ 0, `radius_scale` multiplies every stored radius.
  /// Throws InputError when Lx or Ly is shorter than twice the largest interaction range
  /// (a pair would then interact through two images).
  void build(const Particles& p, const geometry::Box& box, double skin, double radius_scale);

  /// Neighbours of owned grain i: indices into p, sorted by p.id.
  std::size_t begin(std::size_t i) const { return offset_[i]; }
  std::size_t end(std::size_t i) const { return offset_[i + 1]; }
  std::uint32_t neighbor(std::size_t k) const { return neighbor_[k]; }
  /// x/y image offset of entry k: displacement = x_j + image(k) − x_i [length].
  const Vec3& image(std::size_t k) const { return image_[k]; }
  std::size_t n_pairs() const { return neighbor_.size(); }
  /// Raw CSR arrays for the force loop: offsets (n_owned + 1), neighbour indices, images.
  const std::size_t* offsets() const { return offset_.data(); }
  const std::uint32_t* neighbors() const { return neighbor_.data(); }
  const Vec3* images() const { return image_.data(); }
  std::size_t n_owned() const { return offset_.empty() ? 0 : offset_.size() - 1; }

  /// Largest displacement of an owned grain since the last build [length] (local, no MPI).
  double max_displacement(const Particles& p) const;
  /// The same with eight grains at a time where the CPU has AVX-512F (`wide`; the same
  /// number: each |d|² as dot() computes it, and a maximum does not depend on the order).
  double max_displacement(const Particles& p, bool wide) const;
  double skin() const { return skin_; }
  double radius_scale() const { return radius_scale_; }

private:
  std::vector<std::size_t> offset_;
  std::vector<std::uint32_t> neighbor_;
  std::vector<Vec3> image_;
  std::vector<Vec3> x_at_build_;
  double skin_ = 0.0;
  double radius_scale_ = 1.0;
  // Scratch reused between builds.
  std::vector<std::int32_t> cell_head_, cell_next_;
  struct Candidate {
    std::int64_t id;
    std::uint32_t j;
    Vec3 image;
  };
  std::vector<Candidate> scratch_;
};

} // namespace wetpack::dem
