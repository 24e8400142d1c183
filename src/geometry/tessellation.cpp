// Radical Voronoi tessellation with voro++ (Rycroft 2009) of the grains a rank owns, and the
// cell graph built from it (MODEL.md §1). Cell i is the set of points whose power distance
// |p − x_i|² − R_i² is smallest; a non-overlapping sphere lies wholly inside its cell, and the
// radical plane of two overlapping spheres passes through their intersection circle, so the
// grain volume of a cell is the sphere minus the caps beyond its radical planes.
#include "wetpack/geometry/tessellation.hpp"

#include <petscao.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <unordered_map>
#include <voro++.hh>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/core/petsc_handle.hpp"
#include "wetpack/core/sphere.hpp"

namespace wetpack::geometry {

double radical_cap_volume(double r_i, double r_j, double ell) {
  if (ell >= r_i + r_j)
    return 0.0;
  // Distance from centre i to the radical plane.
  const double d_i = (ell * ell + r_i * r_i - r_j * r_j) / (2.0 * ell);
  if (d_i >= r_i)
    return 0.0;
  const double h = r_i - std::max(d_i, -r_i);
  return std::numbers::pi * h * h * (3.0 * r_i - h) / 3.0;
}

namespace {

/// Rows [begin, begin + n_owned) per rank; ghost rows through a memory-scalable AO.
void number_rows(MPI_Comm comm, CellGraph& g) {
  PetscInt n_owned = static_cast<PetscInt>(g.n_owned), begin = 0, total = 0;
  MPI_Exscan(&n_owned, &begin, 1, MPIU_INT, MPI_SUM, comm);
  MPI_Allreduce(&n_owned, &total, 1, MPIU_INT, MPI_SUM, comm);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  if (rank == 0)
    begin = 0;
  g.row_begin = begin;
  g.n_global = total;
  g.row.assign(g.n_local(), -1);
  std::vector<PetscInt> app(g.n_owned), petsc(g.n_owned);
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    app[i] = static_cast<PetscInt>(g.gid[i]);
    petsc[i] = begin + static_cast<PetscInt>(i);
    g.row[i] = petsc[i];
  }
  AoHandle ao;
  WP_PETSC(AOCreateMemoryScalable(comm, n_owned, app.data(), petsc.data(), ao.out()));
  std::vector<PetscInt> ghost_rows;
  for (std::size_t k = g.n_owned; k < g.n_local(); ++k)
    ghost_rows.push_back(static_cast<PetscInt>(g.gid[k]));
  WP_PETSC(AOApplicationToPetsc(ao, static_cast<PetscInt>(ghost_rows.size()), ghost_rows.data()));
  for (std::size_t k = g.n_owned; k < g.n_local(); ++k)
    g.row[k] = ghost_rows[k - g.n_owned];
}

/// Every placed grain binned on a uniform grid over the container (periodic where it is),
/// for the search of the grains within a radius of a point.
struct Bins {
  double lo[3] = {0, 0, 0}, width[3] = {1, 1, 1};
  int n[3] = {1, 1, 1};
  bool periodic[3] = {false, false, false};
  std::vector<int> start, items; // CSR: the grains of bin b are items[start[b], start[b + 1])

  int index(int d, double x) const {
    const int i = static_cast<int>(std::floor((x - lo[d]) / width[d]));
    return periodic[d] ? ((i % n[d]) + n[d]) % n[d] : std::clamp(i, 0, n[d] - 1);
  }
  /// Calls f(grain) once for each grain of every bin within `radius` of x (a superset).
  template <class F> void near(const Vec3& x, double radius, F&& f) const {
    int a[3], b[3];
    for (int d = 0; d < 3; ++d) {
      a[d] = static_cast<int>(std::floor((x[d] - radius - lo[d]) / width[d]));
      b[d] = static_cast<int>(std::floor((x[d] + radius - lo[d]) / width[d]));
      if (periodic[d]) {
        if (b[d] - a[d] + 1 >= n[d])
          a[d] = 0, b[d] = n[d] - 1;
      } else {
        a[d] = std::max(a[d], 0);
        b[d] = std::min(b[d], n[d] - 1);
      }
    }
    for (int i = a[0]; i <= b[0]; ++i)
      for (int j = a[1]; j <= b[1]; ++j)
        for (int k = a[2]; k <= b[2]; ++k) {
          const int w[3] = {i, j, k};
          int c[3];
          for (int d = 0; d < 3; ++d)
            c[d] = periodic[d] ? ((w[d] % n[d]) + n[d]) % n[d] : w[d];
          const int bin = (c[2] * n[1] + c[1]) * n[0] + c[0];
          for (int q = start[bin]; q < start[bin + 1]; ++q)
            f(items[q]);
        }
  }
};

/// Every owned and ghost grain of this rank: `pos` the coordinates of the box around the
/// subdomain (periodic along an unsplit x or y, the halo's window along a split direction),
/// `wrapped` the serial ones (for face vectors); binned in `bins`. A voro++ container over the
/// same box is filled only for a cell with two images of one grain within its search radius.
struct Placed {
  std::vector<Vec3> pos, wrapped;
  /// z of entry k's image relative to `wrapped` (a multiple of Lz; 0 for owned grains), so that
  /// a face vector is (wrapped_j − wrapped_k) + image_z_j: the two faces of a pair across the z
  /// cut then are exact negations, as those of every other pair (rank-independent bridges).
  std::vector<double> image_z;
  Bins bins;
  double r_max = 0.0; // over all ranks
  double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
  int n_blocks[3] = {1, 1, 1};
  bool periodic[3] = {false, false, false};
  std::unique_ptr<voro::container_poly> con; // on first need (voro_cell)

  /// voro++'s own cell of grain k (false: empty).
  bool voro_cell(const GrainView& grains, int k, voro::voronoicell_neighbor& cell) {
    if (!con) {
      con = std::make_unique<voro::container_poly>(lo[0], hi[0], lo[1], hi[1], lo[2], hi[2],
                                                   n_blocks[0], n_blocks[1], n_blocks[2],
                                                   periodic[0], periodic[1], false, 8);
      for (std::size_t j = 0; j < pos.size(); ++j)
        con->put(static_cast<int>(j), pos[j].x, pos[j].y, pos[j].z, grains.radius[j]);
    }
    voro::c_loop_all loop(*con);
    if (loop.start())
      do
        if (loop.pid() == k)
          return con->compute_cell(cell, loop);
      while (loop.inc());
    return false;
  }
};

/// The face vector from owned grain k to grain j: minimum image along x and y, j's image
/// offset along z. Exactly the negation of the vector from j to k on j's owner.
Vec3 face_vector(const Placed& placed, const Box& box, int k, int j) {
  Vec3 d = box.minimum_image(placed.wrapped[j] - placed.wrapped[k], true, true, false);
  d.z += placed.image_z[j];
  return d;
}

Placed place_grains(MPI_Comm comm, const GrainView& grains, const Box& box,
                    const Subdomain& extent) {
  const std::size_t n_owned = grains.n_owned, n_all = grains.size();
  Placed out;
  for (std::size_t k = 0; k < n_all; ++k)
    out.r_max = std::max(out.r_max, grains.radius[k]);
  MPI_Allreduce(MPI_IN_PLACE, &out.r_max, 1, MPI_DOUBLE, MPI_MAX, comm);

  // Container: periodic along an unsplit x or y, bounded by the halo around the subdomain along
  // a split direction (always z). A ghost along a split x or y arrives at its owner's wrapped
  // coordinate and is unwrapped into the window here; `wrapped` keeps the serial coordinates
  // so that face vectors are computed exactly as on one rank.
  double* lo = out.lo;
  double* hi = out.hi;
  bool* periodic = out.periodic;
  int* n_blocks = out.n_blocks;
  const double block = std::max(2.0 * out.r_max, 1e-3);
  for (int d = 0; d < 3; ++d) {
    periodic[d] = !extent.split[d];
    const double margin = 1e-9 * box.length[d];
    lo[d] = periodic[d] ? 0.0 : extent.lo[d] - extent.halo - margin;
    hi[d] = periodic[d] ? box.length[d] : extent.hi[d] + extent.halo + margin;
    n_blocks[d] = std::max(1, static_cast<int>((hi[d] - lo[d]) / block));
  }
  out.pos.resize(n_all);
  out.wrapped.resize(n_all);
  out.image_z.assign(n_all, 0.0);
  const bool homes = grains.ghost_home_z.size() == n_all - n_owned;
  const double lz = box.length.z;
  for (std::size_t k = 0; k < n_all; ++k) {
    Vec3 p = grains.x[k];
    p.x -= box.length.x * std::floor(p.x / box.length.x);
    p.y -= box.length.y * std::floor(p.y / box.length.y);
    if (k < n_owned)
      p.z -= lz * std::floor(p.z / lz);
    out.wrapped[k] = p;
    if (k >= n_owned && homes) {
      // The owner's wrapped z, computed as the owner computes it, and the image's offset.
      const double home = grains.ghost_home_z[k - n_owned];
      out.wrapped[k].z = home - lz * std::floor(home / lz);
      out.image_z[k] = lz * std::nearbyint((p.z - out.wrapped[k].z) / lz);
    }
    for (int d = 0; d < 2; ++d)
      if (extent.split[d] && k >= n_owned) {
        const double start = extent.lo[d] - extent.halo;
        p[d] -= box.length[d] * std::floor((p[d] - start) / box.length[d]);
      }
    out.pos[k] = p;
  }
  Bins& bins = out.bins;
  for (int d = 0; d < 3; ++d) {
    bins.lo[d] = lo[d];
    bins.periodic[d] = d < 2 && periodic[d];
    bins.n[d] = std::max(1, static_cast<int>((hi[d] - lo[d]) / (1.5 * out.r_max)));
    bins.width[d] = (hi[d] - lo[d]) / bins.n[d];
  }
  std::vector<int> bin_of(n_all);
  bins.start.assign(static_cast<std::size_t>(bins.n[0]) * bins.n[1] * bins.n[2] + 1, 0);
  for (std::size_t k = 0; k < n_all; ++k) {
    const Vec3& p = out.pos[k];
    bin_of[k] =
        (bins.index(2, p.z) * bins.n[1] + bins.index(1, p.y)) * bins.n[0] + bins.index(0, p.x);
    ++bins.start[bin_of[k] + 1];
  }
  for (std::size_t b = 1; b < bins.start.size(); ++b)
    bins.start[b] += bins.start[b - 1];
  bins.items.resize(n_all);
  std::vector<int> fill(bins.start.begin(), bins.start.end() - 1);
  for (std::size_t k = 0; k < n_all; ++k)
    bins.items[fill[bin_of[k]]++] = static_cast<int>(k);
  return out;
}

/// One face of an owned cell as voro++ gives it: the neighbouring grain's index and the area.
struct Face {
  int particle;
  double area;
};

/// Computes every owned cell (centre and volume into `g`, faces into the result) and checks
/// that the halo made it exact; RunError for a grain without a cell, HaloTooThin (with the halo
/// every cell would have been exact with) for a cell the halo does not cover. Collective.
std::vector<std::vector<Face>> compute_cells(MPI_Comm comm, const GrainView& grains, const Box& box,
                                             const Subdomain& extent, Placed& placed,
                                             CellGraph& g) {
  const std::size_t n_owned = grains.n_owned;
  std::vector<std::vector<Face>> faces(n_owned);
  std::vector<int> neighbours;
  std::vector<double> areas;
  voro::voronoicell_neighbor found, cell;
  struct Plane {
    Vec3 d;     // serial face vector to the other grain
    double rsq; // |d|² + R_k² − R_j²: the radical plane is v·d = rsq / 2
    double key; // 4 × the plane's squared distance from the centre
    std::int64_t gid;
    int particle;
  };
  std::vector<Plane> planes;
  std::vector<std::int64_t> gids;
  // From half the smallest box side on, a neighbour's second periodic image, which the
  // minimum-image face vectors do not give, could cut a cell: such a cell is voro++'s.
  const double half_box = 0.5 * std::min({box.length.x, box.length.y, box.length.z});
  std::string halo_problem, engulfed;
  double needed_halo = 0.0; // the halo every owned cell here would have been exact with
  for (std::size_t owned = 0; owned < n_owned; ++owned) {
    const int k = static_cast<int>(owned);
    // voro++ cuts a cell in the order its block search meets the grains, from a start bounded
    // by the container, and both depend on the decomposition: its cells came out different in
    // their last bits at 1 and 2 ranks (5e-15 of the volume in 418 of 500 cells). So the cell
    // is cut here: from a cube, by every grain within a search radius R, nearest plane first
    // (ties by grain id), along the serial face vectors. R starts from the grain's radius and
    // grows to the cell's reach (below) until it covers it, so the planes, their order and their
    // arithmetic are the same on every rank count. A search radius of half the smallest box
    // side or more (a box side under about 4 diameters), or two images of one grain within it,
    // leave the cell to voro++ (not rank-independent; its two-face check is build_faces').
    const Vec3& x = placed.pos[k];
    const double r_k = grains.radius[k];
    const double r_k2 = r_k * r_k;
    bool canonical = true, empty = false;
    // Start: 1.6 times the reach of a cell whose farthest vertex lies 1.1 R_k out (3.5 R_max
    // for a grain of R_max, less for smaller ones); a cell that reaches farther is cut again.
    const double rho0 = 1.1 * r_k;
    double radius = 1.6 * (rho0 + std::sqrt(rho0 * rho0 - r_k2 + placed.r_max * placed.r_max));
    for (;;) {
      if (radius >= half_box) {
        canonical = false;
        break;
      }
      planes.clear();
      placed.bins.near(x, radius, [&](int j) {
        if (j == k)
          return;
        const Vec3 d = face_vector(placed, box, k, j);
        const double d2 = d.x * d.x + d.y * d.y + d.z * d.z;
        if (d2 > radius * radius)
          return;
        if (d2 == 0.0) // a grain at the same centre: no plane between them
          empty = true;
        const double rsq = d2 + r_k2 - grains.radius[j] * grains.radius[j];
        planes.push_back({d, rsq, rsq * std::abs(rsq) / d2, grains.id[j], j});
      });
      if (empty)
        break;
      std::sort(planes.begin(), planes.end(), [](const Plane& a, const Plane& b) {
        return a.key < b.key || (a.key == b.key && a.gid < b.gid);
      });
      gids.assign(1, grains.id[k]); // (an image of the grain itself counts as a second one)
      for (const Plane& q : planes)
        gids.push_back(q.gid);
      std::sort(gids.begin(), gids.end());
      if (std::adjacent_find(gids.begin(), gids.end()) != gids.end()) {
        canonical = false;
        break;
      }
      cell.init(-radius, radius, -radius, radius, -radius, radius);
      for (const Plane& q : planes)
        if (!cell.nplane(q.d.x, q.d.y, q.d.z, q.rsq, q.particle)) {
          empty = true;
          break;
        }
      if (empty)
        break;
      const double rho = 0.5 * std::sqrt(cell.max_radius_squared());
      const double reach = rho + std::sqrt(rho * rho - r_k2 + placed.r_max * placed.r_max);
      if (reach <= radius)
        break;
      radius = reach;
    }
    if (!canonical && !placed.voro_cell(grains, k, found))
      empty = true;
    if (empty) {
      engulfed = "grain " + std::to_string(grains.id[k]) +
                 " has an empty radical cell: another grain has the same centre or engulfs it "
                 "(a duplicated grain?)";
      continue;
    }
    voro::voronoicell_neighbor& c = canonical ? cell : found;
    g.centre[k] = x;
    g.volume[k] = c.volume();
    c.neighbors(neighbours);
    c.face_areas(areas);
    // Exactness: grain j cuts this cell only if at some vertex v its power is lower,
    // |v − x_j|² − R_j² < |v − x_k|² − R_k² ≤ ρ² − R_k², and |v − x_j| ≥ d − ρ, so only
    // grains within ρ + sqrt(ρ² − R_k² + r_max²) of x_k can.
    // voro++ keeps vertices at twice their offsets (max_radius_squared() of the cube
    // [-1, 1]^3 is 12), so ρ is half the root.
    const double rho = 0.5 * std::sqrt(c.max_radius_squared());
    const double reach = rho + std::sqrt(rho * rho - r_k * r_k + placed.r_max * placed.r_max);
    double inner = std::numeric_limits<double>::infinity(); // to the nearest subdomain face
    for (int d = 0; d < 3; ++d)
      if (extent.split[d])
        inner = std::min({inner, x[d] - extent.lo[d], extent.hi[d] - x[d]});
    const double room = inner + extent.halo;
    // The search radius too: a grain within it but beyond the halo would be missing here and
    // present on another rank count.
    const double searched = canonical ? std::max(reach, radius) : reach;
    needed_halo = std::max(needed_halo, searched - inner);
    if (searched > room && halo_problem.empty())
      halo_problem = "the cell of grain " + std::to_string(grains.id[k]) + " reaches " +
                     std::to_string(searched) + " but the ghost halo covers only " +
                     std::to_string(room);
    for (std::size_t f = 0; f < neighbours.size(); ++f) {
      if (neighbours[f] < 0) {
        if (halo_problem.empty())
          halo_problem = "the cell of grain " + std::to_string(grains.id[k]) +
                         " touches the edge of the ghost halo";
        needed_halo = std::max(needed_halo, 2.0 * extent.halo);
        continue;
      }
      faces[k].push_back({neighbours[f], areas[f]});
    }
  }
  // A grain without a cell is the packing's fault; a cell beyond the halo the halo's.
  if (const std::string e = collective_failure(comm, engulfed.empty(), engulfed); !e.empty())
    throw RunError("tessellation: " + e);
  if (const std::string h = collective_failure(comm, halo_problem.empty(), halo_problem);
      !h.empty()) {
    MPI_Allreduce(MPI_IN_PLACE, &needed_halo, 1, MPI_DOUBLE, MPI_MAX, comm);
    throw HaloTooThin("tessellation: " + h + " (raise -tess_halo)", needed_halo);
  }
  return faces;
}

/// The faces in CSR form, sorted by neighbour grain id, with the ghost cells they reach
/// appended to `g`; the grain and void volume of each owned cell. Collective (the check for a
/// pair meeting through two faces).
void build_faces(MPI_Comm comm, const GrainView& grains, const Box& box, const Placed& placed,
                 std::vector<std::vector<Face>>& faces, CellGraph& g) {
  const std::size_t n_owned = grains.n_owned;
  std::unordered_map<std::int64_t, int> cell_of_gid; // owned and ghost cells by grain id
  for (std::size_t i = 0; i < n_owned; ++i)
    cell_of_gid[grains.id[i]] = static_cast<int>(i);
  g.face_begin.assign(1, 0);
  g.face_begin.reserve(n_owned + 1);
  // The face arrays are sized once (grown by push_back they held up to twice their faces for
  // the whole run: 0.6 kB per grain).
  std::size_t n_faces = 0;
  for (std::size_t i = 0; i < n_owned; ++i)
    n_faces += faces[i].size();
  g.face_cell.reserve(n_faces);
  g.face_area.reserve(n_faces);
  g.face_distance.reserve(n_faces);
  g.face_normal.reserve(n_faces);
  g.face_cut.reserve(n_faces);
  std::string duplicate;
  for (std::size_t i = 0; i < n_owned; ++i) {
    std::sort(faces[i].begin(), faces[i].end(), [&](const Face& a, const Face& b) {
      return grains.id[a.particle] < grains.id[b.particle];
    });
    double caps = 0.0;
    for (std::size_t f = 0; f < faces[i].size(); ++f) {
      const int p = faces[i][f].particle;
      const std::int64_t jg = grains.id[p];
      if (f > 0 && grains.id[faces[i][f - 1].particle] == jg)
        duplicate = "grain " + std::to_string(grains.id[i]) + " meets grain " + std::to_string(jg) +
                    " through two faces (box side under 4 diameters?)";
      auto it = cell_of_gid.find(jg);
      int c = 0;
      if (it == cell_of_gid.end()) {
        c = static_cast<int>(g.gid.size());
        cell_of_gid.emplace(jg, c);
        g.gid.push_back(jg);
        g.radius.push_back(grains.radius[p]);
      } else {
        c = it->second;
      }
      const Vec3 d = face_vector(placed, box, static_cast<int>(i), p);
      const double ell = norm(d);
      g.face_cell.push_back(c);
      g.face_area.push_back(faces[i][f].area);
      g.face_distance.push_back(ell);
      g.face_normal.push_back((1.0 / ell) * d);
      g.face_cut.push_back(placed.pos[p].z >= box.length.z ? 1 : (placed.pos[p].z < 0.0 ? -1 : 0));
      caps += radical_cap_volume(grains.radius[i], grains.radius[p], ell);
    }
    g.face_begin.push_back(static_cast<int>(g.face_cell.size()));
    const double r = grains.radius[i];
    g.grain_volume[i] = sphere_volume(r) - caps;
    g.void_volume[i] = g.volume[i] - g.grain_volume[i];
  }
  if (!all_ok(comm, duplicate.empty()))
    throw RunError("tessellation: " +
                   (duplicate.empty() ? std::string("duplicate face on another rank") : duplicate));
}

/// The named boundary face sets: owned cells with a face across the top or the bottom z cut.
void mark_boundaries(CellGraph& g) {
  for (std::size_t i = 0; i < g.n_owned; ++i) {
    bool top = false, bottom = false;
    for (int f = g.face_begin[i]; f < g.face_begin[i + 1]; ++f) {
      top = top || g.face_cut[f] > 0;
      bottom = bottom || g.face_cut[f] < 0;
    }
    if (top)
      g.boundary["top"].push_back(static_cast<int>(i));
    if (bottom)
      g.boundary["bottom"].push_back(static_cast<int>(i));
  }
  g.boundary["top"];
  g.boundary["bottom"];
}

} // namespace

CellGraph tessellate(MPI_Comm comm, const GrainView& grains, const Box& box,
                     const Subdomain& extent) {
  const std::size_t n_owned = grains.n_owned;
  Placed placed = place_grains(comm, grains, box, extent);
  CellGraph g;
  g.n_owned = n_owned;
  g.gid.assign(grains.id.begin(), grains.id.begin() + static_cast<long>(n_owned));
  g.radius.assign(grains.radius.begin(), grains.radius.begin() + static_cast<long>(n_owned));
  g.centre.resize(n_owned);
  g.volume.resize(n_owned);
  g.grain_volume.resize(n_owned);
  g.void_volume.resize(n_owned);
  std::vector<std::vector<Face>> faces = compute_cells(comm, grains, box, extent, placed, g);
  build_faces(comm, grains, box, placed, faces, g);
  mark_boundaries(g);
  number_rows(comm, g);
  return g;
}

} // namespace wetpack::geometry
