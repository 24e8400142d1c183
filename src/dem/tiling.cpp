// Tiled copies of a periodic packing (see tiling.hpp).
#include "wetpack/dem/tiling.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "wetpack/core/error.hpp"
#include "wetpack/core/hash.hpp"

namespace wetpack::dem {

geometry::Box tiled_box(const geometry::Box& box, const TileCounts& t) {
  return {{box.length.x * t.nx, box.length.y * t.ny, box.length.z * t.nz}};
}

std::int64_t tile_packing(Particles& p, const geometry::Box& box, const TileCounts& t,
                          MPI_Comm comm) {
  if (t.nx < 1 || t.ny < 1 || t.nz < 1)
    throw InputError("tile counts must be at least 1");
  p.clear_ghosts();
  std::int64_t max_id = -1;
  for (std::size_t i = 0; i < p.n_owned; ++i)
    max_id = std::max(max_id, p.id[i]);
  MPI_Allreduce(MPI_IN_PLACE, &max_id, 1, MPI_INT64_T, MPI_MAX, comm);
  const std::int64_t stride = max_id + 1;
  const std::size_t n0 = p.n_owned;
  const Vec3 L = box.length;
  Particles out;
  for (int iz = 0; iz < t.nz; ++iz)
    for (int iy = 0; iy < t.ny; ++iy)
      for (int ix = 0; ix < t.nx; ++ix) {
        const std::int64_t tile = (static_cast<std::int64_t>(iz) * t.ny + iy) * t.nx + ix;
        const Vec3 shift{ix * L.x, iy * L.y, iz * L.z};
        for (std::size_t i = 0; i < n0; ++i) {
          const Vec3 x0 = box.wrap(p.x[i]);
          out.push_back(p.id[i] + tile * stride, x0 + shift, p.v[i], p.omega[i], p.radius[i],
                        p.mass[i]);
        }
      }
  out.n_owned = out.size();
  p = std::move(out);
  return stride;
}

void random_velocities(Particles& p, double speed, std::uint64_t seed) {
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const std::uint64_t h =
        splitmix64(seed ^ splitmix64(0x9e3779b97f4a7c15ULL + static_cast<std::uint64_t>(p.id[i])));
    const double cz = 2.0 * unit_real(h) - 1.0,
                 phi = 2.0 * std::numbers::pi * unit_real(splitmix64(h));
    const double sz = std::sqrt(std::max(0.0, 1.0 - cz * cz));
    p.v[i] = {speed * sz * std::cos(phi), speed * sz * std::sin(phi), speed * cz};
    p.omega[i] = {};
  }
}

} // namespace wetpack::dem
