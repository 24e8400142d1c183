// Partition-independent random sequential insertion by colour rounds (see insertion.hpp).
#include "wetpack/dem/insertion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <sstream>
#include <vector>

#include "wetpack/core/error.hpp"
#include "wetpack/core/hash.hpp"
#include "wetpack/dem/neighbor_list.hpp"

namespace wetpack::dem {

namespace {

using wetpack::splitmix64; // core/hash.hpp
constexpr double unit(std::uint64_t h) {
  return unit_real(h);
}

struct Grain {
  std::int64_t cell; // global cell index (layer-major)
  int round;
  Vec3 x;
  double radius; // unscaled
};

/// Hash of the j-th drawn radius.
inline std::uint64_t radius_hash(std::uint64_t seed, std::int64_t j) {
  return splitmix64(splitmix64(seed ^ 0x6a09e667f3bcc909ULL) ^
                    splitmix64(static_cast<std::uint64_t>(j)));
}

} // namespace

double mean_radius_power(const InsertionParams& prm, int power) {
  const double a = prm.radius_min, b = prm.radius_max;
  if (!prm.radius_sampler) {
    if (!(b > a))
      return std::pow(a, power);
    return (std::pow(b, power + 1) - std::pow(a, power + 1)) / ((power + 1) * (b - a));
  }
  constexpr int n = 1 << 16;
  std::vector<double> terms(n);
  for (int k = 0; k < n; ++k)
    terms[k] = std::pow(
        prm.radius_sampler(splitmix64(0x243f6a8885a308d3ULL + static_cast<std::uint64_t>(k))),
        power);
  // Pairwise sum: the estimate does not depend on anything but the sampler.
  for (int w = 1; w < n; w *= 2)
    for (int k = 0; k + w < n; k += 2 * w)
      terms[k] += terms[k + w];
  return terms[0] / n;
}

InsertionResult random_insertion(const InsertionParams& prm, const parallel::Decomposition& decomp,
                                 Particles& out) {
  const geometry::Box& box = decomp.box();
  const MPI_Comm comm = decomp.comm();
  const int rank = decomp.rank(), P = decomp.size();
  if (prm.n_grains <= 0 || !(prm.radius_min > 0.0) || prm.radius_max < prm.radius_min ||
      !(prm.solid_fraction > 0.0 && prm.solid_fraction < 0.5))
    throw InputError("insertion needs N > 0, 0 < r_min <= r_max and a solid fraction in (0, 0.5)");
  const double a = prm.radius_min, b = prm.radius_max;
  const double mean_r3 =
      prm.mean_radius_cubed > 0.0 ? prm.mean_radius_cubed : mean_radius_power(prm, 3);
  auto draw_radius = [&](std::uint64_t h) {
    if (!prm.radius_sampler)
      return a + (b - a) * unit(h);
    const double r = prm.radius_sampler(h);
    if (!(r >= a && r <= b)) {
      std::ostringstream msg;
      msg << "random insertion: the radius sampler returned " << r << " outside [" << a << ", " << b
          << "]";
      throw RunError(msg.str());
    }
    return r;
  };
  const double s0 = std::cbrt(prm.solid_fraction * box.volume() /
                              (prm.n_grains * 4.0 / 3.0 * std::numbers::pi * mean_r3));
  const double d_ins = 2.0 * s0 * b;
  int n[3];
  for (int k = 0; k < 3; ++k) {
    n[k] = 2 * static_cast<int>(std::floor(box.length[k] / (2.0 * d_ins)));
    if (n[k] < 2) {
      std::ostringstream msg;
      msg << "box side " << box.length[k] << " is shorter than two inserted diameters " << d_ins;
      throw InputError(msg.str());
    }
  }
  const int nx = n[0], ny = n[1], nz = n[2];
  if (nz < P) {
    std::ostringstream msg;
    msg << "random insertion needs at least one cell layer per rank: " << nz << " layers for " << P
        << " ranks";
    throw InputError(msg.str());
  }
  const Vec3 w{box.length.x / nx, box.length.y / ny, box.length.z / nz};
  auto layer_owner = [&](int l) {
    return static_cast<int>((static_cast<std::int64_t>(l) * P) / nz);
  };
  int l_lo = nz, l_hi = -1;
  for (int l = 0; l < nz; ++l)
    if (layer_owner(l) == rank) {
      l_lo = std::min(l_lo, l);
      l_hi = std::max(l_hi, l);
    }
  // Local storage: owned layers plus one halo layer each side (periodic, deduplicated).
  std::vector<int> slot(nz, -1);
  int n_slots = 0;
  for (int l = l_lo - 1; l <= l_hi + 1; ++l) {
    const int g = (l % nz + nz) % nz;
    if (slot[g] < 0)
      slot[g] = n_slots++;
  }
  const std::size_t cells_per_layer = static_cast<std::size_t>(nx) * ny;
  std::vector<std::vector<Grain>> cells(static_cast<std::size_t>(n_slots) * cells_per_layer);
  auto cell_at = [&](int l, int iy, int ix) -> std::vector<Grain>& {
    return cells[static_cast<std::size_t>(slot[l]) * cells_per_layer +
                 static_cast<std::size_t>(iy) * nx + ix];
  };
  // Peers (the owners of the layers next to mine) and the layers of mine each needs as halo.
  // The insertion's z layers are its own partition, whatever the decomposition's rank grid.
  std::vector<int> peers;
  for (int q : {layer_owner((l_lo - 1 + nz) % nz), layer_owner((l_hi + 1) % nz)})
    if (q != rank && std::find(peers.begin(), peers.end(), q) == peers.end())
      peers.push_back(q);
  std::vector<std::vector<int>> peer_layers(peers.size());
  for (std::size_t k = 0; k < peers.size(); ++k) {
    int q_lo = nz, q_hi = -1;
    for (int l = 0; l < nz; ++l)
      if (layer_owner(l) == peers[k]) {
        q_lo = std::min(q_lo, l);
        q_hi = std::max(q_hi, l);
      }
    for (int l : {(q_lo - 1 + nz) % nz, (q_hi + 1) % nz})
      if (layer_owner(l) == rank &&
          std::find(peer_layers[k].begin(), peer_layers[k].end(), l) == peer_layers[k].end())
        peer_layers[k].push_back(l);
  }

  // The N radii, drawn once from hashes of (seed, j) and sorted largest first (ties by j):
  // every rank holds the same queue (N doubles). Cells without a pending grain take the next
  // items of the queue; a rejected grain stays pending in its cell and retries a new position
  // in the next round. All N drawn radii are placed, so the packing holds exactly the drawn
  // sample (no thinning of the large grains by rejections), and large grains go first, while
  // there is room for them.
  std::vector<double> queue(static_cast<std::size_t>(prm.n_grains));
  {
    std::vector<std::pair<double, std::int64_t>> drawn(queue.size());
    for (std::int64_t j = 0; j < prm.n_grains; ++j)
      drawn[static_cast<std::size_t>(j)] = {draw_radius(radius_hash(prm.seed, j)), j};
    std::sort(drawn.begin(), drawn.end(), [](const auto& x, const auto& y) {
      return x.first > y.first || (x.first == y.first && x.second < y.second);
    });
    for (std::size_t j = 0; j < queue.size(); ++j)
      queue[j] = drawn[j].first;
  }
  std::int64_t head = 0;                  // next queue item
  constexpr int positions_per_phase = 16; // positions a pending grain tries per phase
  constexpr int max_tries = 4; // phases a grain fails in one cell before it goes back to the queue
  const std::size_t n_own_cells = static_cast<std::size_t>(l_hi - l_lo + 1) * cells_per_layer;
  std::vector<double> pending(n_own_cells, 0.0);
  std::vector<int> tries(n_own_cells, 0);
  auto own_cell = [&](int l, int iy, int ix) {
    return static_cast<std::size_t>(l - l_lo) * cells_per_layer +
           static_cast<std::size_t>(iy) * nx + ix;
  };
  auto pending_at = [&](int l, int iy, int ix) -> double& { return pending[own_cell(l, iy, ix)]; };
  std::vector<double> released;
  std::vector<int> n_released_by_rank(P), displ(P);

  std::vector<Grain> fresh; // accepted in the current phase (owned layers)
  std::int64_t total = 0;
  int rounds = 0;
  bool done = false;
  for (int round = 0; round < prm.max_rounds && !done; ++round) {
    rounds = round + 1;
    for (int colour = 0; colour < 8 && !done; ++colour) {
      fresh.clear();
      released.clear();
      const int cx = colour & 1, cy = (colour >> 1) & 1, cz = (colour >> 2) & 1;
      // Cells of this colour that take a new grain: a global slot by an exclusive scan in
      // cell order, scrambled by s -> (m_a s + m_b) mod m so that the queue's size order
      // does not map onto position.
      std::int64_t n_take = 0;
      if (head < prm.n_grains)
        for (int l = l_lo; l <= l_hi; ++l) {
          if (l % 2 != cz)
            continue;
          for (int iy = cy; iy < ny; iy += 2)
            for (int ix = cx; ix < nx; ix += 2)
              n_take += pending_at(l, iy, ix) == 0.0;
        }
      std::int64_t slot = 0, m = 0;
      MPI_Exscan(&n_take, &slot, 1, MPI_INT64_T, MPI_SUM, comm);
      if (rank == 0)
        slot = 0;
      MPI_Allreduce(&n_take, &m, 1, MPI_INT64_T, MPI_SUM, comm);
      const std::int64_t n_new = std::min<std::int64_t>(m, prm.n_grains - head);
      std::int64_t m_a = 1, m_b = 0;
      if (m > 1) {
        m_a = static_cast<std::int64_t>(0.6180339887498949 * static_cast<double>(m)) | 1;
        while (std::gcd(m_a, m) != 1)
          ++m_a;
        m_b = static_cast<std::int64_t>(
            splitmix64(prm.seed ^ splitmix64(static_cast<std::uint64_t>(round * 8 + colour))) %
            static_cast<std::uint64_t>(m));
      }
      for (int l = l_lo; l <= l_hi; ++l) {
        if (l % 2 != cz)
          continue;
        for (int iy = cy; iy < ny; iy += 2)
          for (int ix = cx; ix < nx; ix += 2) {
            double& r_pending = pending_at(l, iy, ix);
            if (r_pending == 0.0 && head < prm.n_grains) {
              const std::int64_t k = static_cast<std::int64_t>(
                  (static_cast<unsigned __int128>(m_a) * static_cast<std::uint64_t>(slot) +
                   static_cast<std::uint64_t>(m_b)) %
                  static_cast<std::uint64_t>(m));
              ++slot;
              if (k < n_new)
                r_pending = queue[static_cast<std::size_t>(head + k)];
            }
            if (r_pending == 0.0)
              continue;
            const std::int64_t cell = (static_cast<std::int64_t>(l) * ny + iy) * nx + ix;
            const double r = r_pending;
            int dz[3], dy[3], dx[3];
            const int mz = periodic_neighbors(l, nz, dz), my = periodic_neighbors(iy, ny, dy),
                      mx = periodic_neighbors(ix, nx, dx);
            bool free = false;
            Vec3 x;
            for (int t = 0; t < positions_per_phase && !free; ++t) {
              const std::uint64_t base = splitmix64(
                  prm.seed ^ splitmix64(static_cast<std::uint64_t>(round) ^
                                        splitmix64(static_cast<std::uint64_t>(cell) +
                                                   (static_cast<std::uint64_t>(t) << 48))));
              x = {(ix + unit(splitmix64(base + 1))) * w.x, (iy + unit(splitmix64(base + 2))) * w.y,
                   (l + unit(splitmix64(base + 3))) * w.z};
              free = true;
              for (int p = 0; p < mz && free; ++p)
                for (int q = 0; q < my && free; ++q)
                  for (int t2 = 0; t2 < mx && free; ++t2)
                    for (const Grain& g : cell_at(dz[p], dy[q], dx[t2])) {
                      const Vec3 d = box.minimum_image(g.x - x);
                      const double c = s0 * (r + g.radius);
                      if (dot(d, d) < c * c) {
                        free = false;
                        break;
                      }
                    }
            }
            if (!free) {
              if (++tries[own_cell(l, iy, ix)] >= max_tries) {
                released.push_back(r);
                r_pending = 0.0;
                tries[own_cell(l, iy, ix)] = 0;
              }
              continue;
            }
            tries[own_cell(l, iy, ix)] = 0;
            const Grain g{cell, round, x, r};
            cell_at(l, iy, ix).push_back(g);
            fresh.push_back(g);
            r_pending = 0.0;
          }
      }
      head += n_new;
      // Share this phase's acceptances in the layers the neighbours hold as halo.
      std::vector<std::vector<Grain>> send(peers.size()), recv(peers.size());
      std::vector<std::uint64_t> n_send(peers.size()), n_recv(peers.size(), 0);
      for (std::size_t k = 0; k < peers.size(); ++k) {
        for (const Grain& g : fresh) {
          const int l = static_cast<int>(g.cell / static_cast<std::int64_t>(cells_per_layer));
          if (std::find(peer_layers[k].begin(), peer_layers[k].end(), l) != peer_layers[k].end())
            send[k].push_back(g);
        }
        n_send[k] = send[k].size();
      }
      std::vector<MPI_Request> req;
      for (std::size_t k = 0; k < peers.size(); ++k) {
        req.emplace_back();
        MPI_Irecv(&n_recv[k], 1, MPI_UINT64_T, peers[k], 7201, comm, &req.back());
        req.emplace_back();
        MPI_Isend(&n_send[k], 1, MPI_UINT64_T, peers[k], 7201, comm, &req.back());
      }
      MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
      req.clear();
      for (std::size_t k = 0; k < peers.size(); ++k) {
        recv[k].resize(n_recv[k]);
        req.emplace_back();
        MPI_Irecv(recv[k].data(), static_cast<int>(n_recv[k] * sizeof(Grain)), MPI_BYTE, peers[k],
                  7202, comm, &req.back());
        req.emplace_back();
        MPI_Isend(send[k].data(), static_cast<int>(n_send[k] * sizeof(Grain)), MPI_BYTE, peers[k],
                  7202, comm, &req.back());
      }
      MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
      for (const auto& list : recv)
        for (const Grain& g : list) {
          const std::int64_t in_layer = g.cell % static_cast<std::int64_t>(cells_per_layer);
          const int l = static_cast<int>(g.cell / static_cast<std::int64_t>(cells_per_layer));
          cell_at(l, static_cast<int>(in_layer / nx), static_cast<int>(in_layer % nx)).push_back(g);
        }
      // Global count (exact integer sum): done when every queued grain is placed.
      // Grains released from cells where they did not fit go back to the front of the queue,
      // in global cell order (the same on every rank).
      std::int64_t counts[2] = {static_cast<std::int64_t>(fresh.size()),
                                static_cast<std::int64_t>(released.size())};
      std::int64_t sums[2] = {0, 0};
      MPI_Allreduce(counts, sums, 2, MPI_INT64_T, MPI_SUM, comm);
      if (sums[1] > 0) {
        const int n_rel = static_cast<int>(released.size());
        MPI_Allgather(&n_rel, 1, MPI_INT, n_released_by_rank.data(), 1, MPI_INT, comm);
        for (int q = 0; q < P; ++q)
          displ[q] = q == 0 ? 0 : displ[q - 1] + n_released_by_rank[q - 1];
        head -= sums[1]; // those grains were taken from the queue before: room at its front
        MPI_Allgatherv(released.data(), n_rel, MPI_DOUBLE, queue.data() + head,
                       n_released_by_rank.data(), displ.data(), MPI_DOUBLE, comm);
      }
      total += sums[0];
      done = total == prm.n_grains;
    }
  }
  if (!done) {
    std::ostringstream msg;
    msg << "random insertion placed only " << total << " of " << prm.n_grains << " grains in "
        << prm.max_rounds << " rounds: lower the insertion solid fraction";
    throw RunError(msg.str());
  }

  // Owned grains in global (cell, round) order; ids by an exclusive scan over ranks.
  std::vector<Grain> mine;
  for (int l = l_lo; l <= l_hi; ++l)
    for (int iy = 0; iy < ny; ++iy)
      for (int ix = 0; ix < nx; ++ix)
        for (const Grain& g : cell_at(l, iy, ix))
          mine.push_back(g);
  std::int64_t n_mine = static_cast<std::int64_t>(mine.size()), first_id = 0;
  MPI_Exscan(&n_mine, &first_id, 1, MPI_INT64_T, MPI_SUM, comm);
  if (rank == 0)
    first_id = 0;
  out = Particles{};
  for (std::size_t k = 0; k < mine.size(); ++k) {
    const double r = mine[k].radius;
    out.push_back(first_id + static_cast<std::int64_t>(k), box.wrap(mine[k].x), {}, {}, r,
                  prm.density * 4.0 / 3.0 * std::numbers::pi * r * r * r);
  }
  out.n_owned = out.size();
  decomp.redistribute(out); // layers to the decomposition's subdomains
  return {s0, rounds};
}

} // namespace wetpack::dem
