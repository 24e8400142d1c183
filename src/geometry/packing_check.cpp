// Checks of an imported packing, shared by every importer (MODEL.md §1: a dense periodic
// packing of non-overlapping or barely overlapping spheres). Per grain: finite centre and
// radius, R > 0, 2R ≤ min(Lx, Ly, Lz)/2. Per pair: overlap δ_ij = R_i + R_j − |x_i − x_j|
// (minimum image) at most tol · min(R_i, R_j). The pair search is a cell list of side ≥ 2 R_max
// over this rank's slab plus a band of 2 R_max received from the neighbouring slabs, so it
// costs O(N/P) per rank; the verdict is agreed across ranks (require_collective).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/format.hpp"
#include "wetpack/core/petsc_error.hpp"
#include "wetpack/geometry/packing.hpp"

namespace wetpack::geometry {
namespace {

/// A grain taking part in the pair search; `local` grains are this rank's own.
struct Probe {
  Vec3 x;
  double r;
  std::int64_t line;
  bool local;
};

std::string at_line(const std::string& path, std::int64_t line) {
  return line > 0 ? path + ":" + std::to_string(line) + ": " : path + ": ";
}

/// The first problem of a single grain ("" when it is fine).
std::string grain_problem(const Box& box, const ImportedGrain& g, const std::string& path) {
  static const char* names[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(g.x[k]))
      return at_line(path, g.line) + "coordinate " + names[k] + " is not a finite number";
  if (!std::isfinite(g.radius))
    return at_line(path, g.line) + "radius is not a finite number";
  if (!(g.radius > 0.0))
    return at_line(path, g.line) + "radius " + format_g(g.radius, 4) + " is not positive";
  const double side = std::min({box.length.x, box.length.y, box.length.z});
  if (2.0 * g.radius > 0.5 * side)
    return at_line(path, g.line) + "grain of radius " + format_g(g.radius, 4) +
           " is too large for the box " + format_g(box.length.x, 4) + " x " +
           format_g(box.length.y, 4) + " x " + format_g(box.length.z, 4) +
           " (a diameter may be at most half the smallest side, " + format_g(0.5 * side, 4) + ")";
  return {};
}

/// Grains of the neighbouring slabs within `band` of this rank's slab faces, z shifted across
/// the periodic cut so that they sit next to the slab. Collective (P > 1 only).
std::vector<Probe> exchange_band(MPI_Comm comm, const Box& box,
                                 const std::vector<ImportedGrain>& grains, double z_lo, double z_hi,
                                 double band) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  const int below = (rank + size - 1) % size, above = (rank + 1) % size;
  std::vector<Probe> out;
  // Pass 0 sends the lower band down and receives the upper neighbour's lower band; pass 1
  // the reverse. Each record: x, y, z, r, line.
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<double> send;
    for (const auto& g : grains)
      if (pass == 0 ? g.x.z < z_lo + band : g.x.z >= z_hi - band)
        send.insert(send.end(), {g.x.x, g.x.y, g.x.z, g.radius, static_cast<double>(g.line)});
    const int to = pass == 0 ? below : above, from = pass == 0 ? above : below;
    int n_send = static_cast<int>(send.size()), n_recv = 0;
    MPI_Sendrecv(&n_send, 1, MPI_INT, to, 71 + pass, &n_recv, 1, MPI_INT, from, 71 + pass, comm,
                 MPI_STATUS_IGNORE);
    std::vector<double> recv(static_cast<std::size_t>(n_recv));
    MPI_Sendrecv(send.data(), n_send, MPI_DOUBLE, to, 73 + pass, recv.data(), n_recv, MPI_DOUBLE,
                 from, 73 + pass, comm, MPI_STATUS_IGNORE);
    double shift = 0.0;
    if (pass == 0 && rank == size - 1)
      shift = box.length.z; // from rank 0, above the cut
    if (pass == 1 && rank == 0)
      shift = -box.length.z; // from rank P-1, below the cut
    for (std::size_t k = 0; k + 5 <= recv.size(); k += 5)
      out.push_back({{recv[k], recv[k + 1], recv[k + 2] + shift},
                     recv[k + 3],
                     static_cast<std::int64_t>(recv[k + 4]),
                     false});
  }
  return out;
}

/// Cell list over [origin, origin + extent) (periodic in x, y; in z when `periodic_z`).
class CellList {
public:
  CellList(const Vec3& origin, const Vec3& extent, double cell, std::size_t n_probes,
           bool periodic_z)
      : origin_(origin), periodic_z_(periodic_z) {
    // Cells no smaller than `cell`, and not many more cells than grains (sparse inputs).
    double side = cell;
    for (;;) {
      for (int k = 0; k < 3; ++k)
        n_[k] = std::max(1, static_cast<int>(std::floor(extent[k] / side)));
      if (static_cast<double>(n_[0]) * n_[1] * n_[2] <= 8.0 * static_cast<double>(n_probes) + 27.0)
        break;
      side *= 1.5;
    }
    for (int k = 0; k < 3; ++k)
      width_[k] = extent[k] / n_[k];
    head_.assign(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2], -1);
  }
  void insert(const std::vector<Probe>& probes) {
    next_.assign(probes.size(), -1);
    for (std::size_t i = 0; i < probes.size(); ++i) {
      const std::size_t c = index(coords(probes[i].x));
      next_[i] = head_[c];
      head_[c] = static_cast<int>(i);
    }
  }
  /// Calls f(j) for every probe j in the cells around x (each cell once).
  template <class F> void around(const Vec3& x, F&& f) const {
    const auto c = coords(x);
    std::array<std::size_t, 27> seen{};
    std::size_t n_seen = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          std::array<int, 3> n{c[0] + dx, c[1] + dy, c[2] + dz};
          if (!periodic_z_ && (n[2] < 0 || n[2] >= n_[2]))
            continue;
          for (int k = 0; k < 3; ++k)
            n[k] = (n[k] % n_[k] + n_[k]) % n_[k];
          const std::size_t cell = index(n);
          if (std::find(seen.begin(), seen.begin() + n_seen, cell) != seen.begin() + n_seen)
            continue;
          seen[n_seen++] = cell;
          for (int j = head_[cell]; j >= 0; j = next_[static_cast<std::size_t>(j)])
            f(static_cast<std::size_t>(j));
        }
  }

private:
  std::array<int, 3> coords(const Vec3& x) const {
    std::array<int, 3> c{};
    for (int k = 0; k < 3; ++k)
      c[k] =
          std::clamp(static_cast<int>(std::floor((x[k] - origin_[k]) / width_[k])), 0, n_[k] - 1);
    return c;
  }
  std::size_t index(const std::array<int, 3>& c) const {
    return (static_cast<std::size_t>(c[2]) * n_[1] + c[1]) * n_[0] + c[0];
  }
  Vec3 origin_;
  bool periodic_z_;
  int n_[3] = {1, 1, 1};
  double width_[3] = {1, 1, 1};
  std::vector<int> head_, next_;
};

/// The worst pair overlapping beyond the tolerance among pairs with a local grain ("" if none);
/// `worst` returns its overlap fraction (or `tol`).
std::string overlap_problem(const Box& box, const std::vector<Probe>& probes, const CellList& cells,
                            bool periodic_z, double tol, const std::string& path, double& worst) {
  worst = tol;
  std::size_t wi = 0, wj = 0;
  for (std::size_t i = 0; i < probes.size(); ++i) {
    if (!probes[i].local)
      continue;
    cells.around(probes[i].x, [&](std::size_t j) {
      if (j == i || (probes[j].local && j < i))
        return;
      const Vec3 d = box.minimum_image(probes[j].x - probes[i].x, true, true, periodic_z);
      const double overlap = probes[i].r + probes[j].r - std::sqrt(dot(d, d));
      const double fraction = overlap / std::min(probes[i].r, probes[j].r);
      if (fraction > worst) {
        worst = fraction;
        wi = i;
        wj = j;
      }
    });
  }
  if (worst <= tol)
    return {};
  const Probe& a = probes[wi].line <= probes[wj].line ? probes[wi] : probes[wj];
  const Probe& b = &a == &probes[wi] ? probes[wj] : probes[wi];
  const Vec3 d = box.minimum_image(b.x - a.x, true, true, periodic_z);
  const std::string other =
      b.line > 0 ? "the grain of line " + std::to_string(b.line) : "another grain";
  if (std::sqrt(dot(d, d)) < 1e-9 * std::min(a.r, b.r))
    return at_line(path, a.line) + "grain has the same centre as " + other + " (a duplicated row?)";
  return at_line(path, a.line) + "grain overlaps " + other + " by " + format_g(100.0 * worst, 4) +
         " % of the smaller radius (at most " + format_g(100.0 * tol, 4) +
         " % allowed, -packing_overlap_tol)";
}

} // namespace

void validate_imported_packing(MPI_Comm comm, const Box& box,
                               const std::vector<ImportedGrain>& grains, const std::string& path,
                               double overlap_tolerance) {
  std::string problem;
  double r_max = 0.0;
  for (const auto& g : grains) {
    if (problem.empty())
      problem = grain_problem(box, g, path);
    if (std::isfinite(g.radius))
      r_max = std::max(r_max, g.radius);
  }
  require_collective(comm, problem.empty(), problem);
  MPI_Allreduce(MPI_IN_PLACE, &r_max, 1, MPI_DOUBLE, MPI_MAX, comm);
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  const double z_lo = box.length.z * rank / size, z_hi = box.length.z * (rank + 1) / size;
  // Overlap means a centre distance below R_i + R_j ≤ 2 R_max: that is the band and the cell.
  const double band = std::min(2.0 * r_max, z_hi - z_lo);
  std::vector<Probe> probes;
  probes.reserve(grains.size());
  for (const auto& g : grains)
    probes.push_back({g.x, g.radius, g.line, true});
  const bool periodic_z = size == 1;
  if (!periodic_z) {
    auto ghosts = exchange_band(comm, box, grains, z_lo, z_hi, band);
    probes.insert(probes.end(), ghosts.begin(), ghosts.end());
  }
  const Vec3 origin{0.0, 0.0, periodic_z ? 0.0 : z_lo - band};
  const Vec3 extent{box.length.x, box.length.y,
                    periodic_z ? box.length.z : z_hi - z_lo + 2.0 * band};
  CellList cells(origin, extent, 2.0 * r_max, probes.size(), periodic_z);
  cells.insert(probes);
  double worst = overlap_tolerance;
  problem = overlap_problem(box, probes, cells, periodic_z, overlap_tolerance, path, worst);
  // The worst pair of all ranks is reported, so the message does not depend on the rank count.
  struct {
    double value;
    int rank;
  } mine{worst, rank}, top{0.0, 0};
  MPI_Allreduce(&mine, &top, 1, MPI_DOUBLE_INT, MPI_MAXLOC, comm);
  require_collective(comm, rank != top.rank || problem.empty(), problem);
}

} // namespace wetpack::geometry
