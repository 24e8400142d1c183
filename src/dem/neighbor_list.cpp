// Linked-cell construction of the per-grain, id-sorted Verlet list.
#include "wetpack/dem/neighbor_list.hpp"

#include "wetpack/core/avx512_section.hpp"
#include <algorithm>
#include <cmath>
#include <sstream>
#include <type_traits>

#include "wetpack/core/error.hpp"

namespace wetpack::dem {

void NeighborList::build(const Particles& p, const geometry::Box& box, double skin,
                         double radius_scale) {
  skin_ = skin;
  radius_scale_ = radius_scale;
  const std::size_t n_all = p.size(), n_own = p.n_owned;
  offset_.assign(n_own + 1, 0);
  neighbor_.clear();
  image_.clear();
  x_at_build_.assign(p.x.begin(), p.x.begin() + static_cast<std::ptrdiff_t>(n_own));
  if (n_all == 0)
    return;

  double r_max = 0.0, z_min = p.x[0].z, z_max = p.x[0].z;
  for (std::size_t i = 0; i < n_all; ++i) {
    // A non-finite position would index no bin (and a diverged force has no grain-scale
    // meaning): one line naming the grain instead of a crash.
    if (!std::isfinite(p.x[i].x) || !std::isfinite(p.x[i].y) || !std::isfinite(p.x[i].z)) {
      std::ostringstream msg;
      msg << "DEM: grain " << p.id[i] << " has a non-finite position (" << p.x[i].x << ", "
          << p.x[i].y << ", " << p.x[i].z << "): a force on it diverged";
      throw RunError(msg.str());
    }
    r_max = std::max(r_max, p.radius[i]);
    z_min = std::min(z_min, p.x[i].z);
    z_max = std::max(z_max, p.x[i].z);
  }
  const double range = 2.0 * r_max * radius_scale + skin; // largest pair cut-off
  const Vec3 L = box.length;
  if (L.x < 2.0 * range || L.y < 2.0 * range) {
    std::ostringstream msg;
    msg << "box " << L.x << " x " << L.y << " is narrower than twice the interaction range "
        << range << ": grains would touch through two periodic images";
    throw InputError(msg.str());
  }
  const int nx = std::max(1, static_cast<int>(std::floor(L.x / range)));
  const int ny = std::max(1, static_cast<int>(std::floor(L.y / range)));
  const double hz_span = z_max - z_min;
  const int nz = std::max(1, static_cast<int>(std::floor(hz_span / range)));
  const double wx = L.x / nx, wy = L.y / ny, wz = hz_span > 0.0 ? hz_span / nz : 1.0;
  auto cell_of = [&](const Vec3& x, int& ix, int& iy, int& iz) {
    const double xx = x.x - L.x * std::floor(x.x / L.x), yy = x.y - L.y * std::floor(x.y / L.y);
    ix = std::min(nx - 1, static_cast<int>(xx / wx));
    iy = std::min(ny - 1, static_cast<int>(yy / wy));
    iz = std::clamp(static_cast<int>((x.z - z_min) / wz), 0, nz - 1);
  };
  const std::size_t n_cells = static_cast<std::size_t>(nx) * ny * nz;
  cell_head_.assign(n_cells, -1);
  cell_next_.assign(n_all, -1);
  // Insert in reverse so each cell's chain runs in increasing index order.
  for (std::size_t k = n_all; k-- > 0;) {
    int ix, iy, iz;
    cell_of(p.x[k], ix, iy, iz);
    const std::size_t c = (static_cast<std::size_t>(iz) * ny + iy) * nx + ix;
    cell_next_[k] = cell_head_[c];
    cell_head_[c] = static_cast<std::int32_t>(k);
  }

  for (std::size_t i = 0; i < n_own; ++i) {
    int ix, iy, iz;
    cell_of(p.x[i], ix, iy, iz);
    int cx[3], cy[3];
    const int mx = periodic_neighbors(ix, nx, cx), my = periodic_neighbors(iy, ny, cy);
    const Vec3 xi = p.x[i];
    const double ri = p.radius[i] * radius_scale;
    scratch_.clear();
    for (int kz = std::max(0, iz - 1); kz <= std::min(nz - 1, iz + 1); ++kz)
      for (int a = 0; a < my; ++a)
        for (int b = 0; b < mx; ++b) {
          const std::size_t c = (static_cast<std::size_t>(kz) * ny + cy[a]) * nx + cx[b];
          for (std::int32_t j = cell_head_[c]; j >= 0; j = cell_next_[j]) {
            if (p.id[j] == p.id[i])
              continue; // itself, or its own periodic image
            Vec3 d = p.x[j] - xi;
            const Vec3 img{-L.x * std::nearbyint(d.x / L.x), -L.y * std::nearbyint(d.y / L.y), 0.0};
            d += img;
            const double cut = ri + p.radius[j] * radius_scale + skin;
            if (dot(d, d) < cut * cut)
              scratch_.push_back({p.id[j], static_cast<std::uint32_t>(j), img});
          }
        }
    std::sort(scratch_.begin(), scratch_.end(), [&](const Candidate& a, const Candidate& b) {
      return a.id != b.id ? a.id < b.id : p.x[a.j].z < p.x[b.j].z;
    });
    for (const Candidate& c : scratch_) {
      neighbor_.push_back(c.j);
      image_.push_back(c.image);
    }
    offset_[i + 1] = neighbor_.size();
  }
}

double NeighborList::max_displacement(const Particles& p) const {
  return max_displacement(p, false);
}

#if defined(WETPACK_AVX512_SECTIONS)
WETPACK_AVX512_BEGIN
namespace {
static_assert(sizeof(Vec3) == 3 * sizeof(double) && std::is_standard_layout_v<Vec3>);

/// The largest |x_i − x0_i|² of grains [0, n) eight at a time (the components of eight grains
/// are three registers; two-source permutes gather each component), and the first grain not
/// done. maxpd(v, m) keeps m where v is NaN, as std::max(m, v) does.
std::size_t max_displacement2_x8(const double* x, const double* x0, std::size_t n, double& m2) {
  const __m512i ix = _mm512_set_epi64(21, 18, 15, 12, 9, 6, 3, 0);
  const __m512i one = _mm512_set1_epi64(1), two = _mm512_set1_epi64(2);
  __m512d m = _mm512_set1_pd(m2);
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const double* a = x + 3 * i;
    const double* b = x0 + 3 * i;
    __m512d d[3];
    for (int part = 0; part < 3; ++part)
      d[part] = _mm512_sub_pd(_mm512_loadu_pd(a + 8 * part), _mm512_loadu_pd(b + 8 * part));
    // Component c of grain l sits at 3l + c of the 24: in d[0..2] by index / 8.
    const auto component = [&](__m512i idx) {
      // indices 0–15 from d[0], d[1]; 16–23 from d[2] (mask the lanes whose index ≥ 16)
      const __m512d lo = _mm512_permutex2var_pd(d[0], idx, d[1]);
      const __m512d hi =
          _mm512_permutex2var_pd(d[2], _mm512_sub_epi64(idx, _mm512_set1_epi64(16)), d[2]);
      const __mmask8 upper = _mm512_cmpge_epi64_mask(idx, _mm512_set1_epi64(16));
      return _mm512_mask_blend_pd(upper, lo, hi);
    };
    const __m512d dx = component(ix), dy = component(_mm512_add_epi64(ix, one)),
                  dz = component(_mm512_add_epi64(ix, two));
    const __m512d v = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                                    _mm512_mul_pd(dz, dz));
    m = _mm512_max_pd(v, m);
  }
  alignas(64) double lanes[8];
  _mm512_store_pd(lanes, m);
  for (const double l : lanes)
    m2 = std::max(m2, l);
  return i;
}
} // namespace
WETPACK_AVX512_END
#endif

double NeighborList::max_displacement(const Particles& p, bool wide) const {
  double m2 = 0.0;
  const std::size_t n = std::min(p.n_owned, x_at_build_.size());
  std::size_t first = 0;
#if defined(WETPACK_AVX512_SECTIONS)
  if (wide)
    first = max_displacement2_x8(reinterpret_cast<const double*>(p.x.data()),
                                 reinterpret_cast<const double*>(x_at_build_.data()), n, m2);
#else
  (void)wide;
#endif
  for (std::size_t i = first; i < n; ++i) {
    const Vec3 d = p.x[i] - x_at_build_[i];
    m2 = std::max(m2, dot(d, d));
  }
  return std::sqrt(m2);
}

} // namespace wetpack::dem
