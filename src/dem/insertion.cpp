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
#include "wetpack/core/sphere.hpp"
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

namespace {

/// The insertion of random_insertion in its named steps: the cell grid and this rank's layers
/// (constructor), the radius queue (draw_queue), and per colour phase the queue items taken by
/// empty cells (take_from_queue), the position trials (try_positions), the exchange of the
/// grains just accepted with the neighbouring ranks (share_accepted) and the grains that go
/// back to the queue (return_released); then the owned grains with their ids (collect).
class Inserter {
public:
  Inserter(const InsertionParams& prm, const parallel::Decomposition& decomp);
  /// Places all N grains (RunError after max_rounds); returns the rounds used.
  int run();
  /// This rank's grains in global (cell, round) order, ids by a scan over ranks.
  void collect(Particles& out) const;
  double radius_scale() const { return s0_; }

private:
  double draw_radius(std::uint64_t h) const;
  void draw_queue();
  /// visit(l, iy, ix) for each of this rank's cells of the colour, in global cell order.
  template <class Visit> void for_each_cell_of_colour(int colour, Visit&& visit);
  /// Empty cells of the colour take the next queue items (slots scrambled).
  void take_from_queue(int round, int colour);
  /// Each pending grain of the colour tries positions in its cell; accepted, kept pending, or
  /// released to the queue after max_tries phases.
  void try_positions(int round, int colour);
  void share_accepted();
  /// Sums the accepted and released grains of all ranks; released ones go back to the front
  /// of the queue in global cell order. Returns the number accepted in this phase.
  std::int64_t return_released();

  std::size_t cell_index(int l, int iy, int ix) const {
    return static_cast<std::size_t>(slot_[l]) * cells_per_layer_ +
           static_cast<std::size_t>(iy) * n_[0] + ix;
  }
  std::vector<Grain>& cell_at(int l, int iy, int ix) { return cells_[cell_index(l, iy, ix)]; }
  const std::vector<Grain>& cell_at(int l, int iy, int ix) const {
    return cells_[cell_index(l, iy, ix)];
  }
  std::size_t own_cell(int l, int iy, int ix) const {
    return static_cast<std::size_t>(l - l_lo_) * cells_per_layer_ +
           static_cast<std::size_t>(iy) * n_[0] + ix;
  }
  int layer_owner(int l) const {
    return static_cast<int>((static_cast<std::int64_t>(l) * size_) / n_[2]);
  }

  static constexpr int positions_per_phase = 16; // positions a pending grain tries per phase
  static constexpr int max_tries = 4; // phases a grain fails in one cell before it goes back

  const InsertionParams& prm_;
  const parallel::Decomposition& decomp_;
  const geometry::Box& box_;
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  double s0_ = 1.0;
  int n_[3] = {0, 0, 0};
  Vec3 w_;
  int l_lo_ = 0, l_hi_ = -1; // this rank's cell layers
  std::vector<int> slot_;    // storage slot of a layer (owned plus one halo layer each side)
  std::size_t cells_per_layer_ = 0;
  std::vector<std::vector<Grain>> cells_;
  std::vector<int> peers_;                    // owners of the layers next to mine
  std::vector<std::vector<int>> peer_layers_; // layers of mine each peer holds as halo
  std::vector<double> queue_;                 // the N radii, largest first
  std::int64_t head_ = 0;                     // next queue item
  std::vector<double> pending_;               // per owned cell: radius waiting (0: none)
  std::vector<int> tries_;
  std::vector<Grain> fresh_; // accepted in the current phase
  std::vector<double> released_;
};

Inserter::Inserter(const InsertionParams& prm, const parallel::Decomposition& decomp)
    : prm_(prm), decomp_(decomp), box_(decomp.box()), comm_(decomp.comm()), rank_(decomp.rank()),
      size_(decomp.size()) {
  if (prm.n_grains <= 0 || !(prm.radius_min > 0.0) || prm.radius_max < prm.radius_min ||
      !(prm.solid_fraction > 0.0 && prm.solid_fraction < 0.5))
    throw InputError("insertion needs N > 0, 0 < r_min <= r_max and a solid fraction in (0, 0.5)");
  const double mean_r3 =
      prm.mean_radius_cubed > 0.0 ? prm.mean_radius_cubed : mean_radius_power(prm, 3);
  s0_ = std::cbrt(prm.solid_fraction * box_.volume() /
                  (prm.n_grains * 4.0 / 3.0 * std::numbers::pi * mean_r3));
  const double d_ins = 2.0 * s0_ * prm.radius_max;
  for (int k = 0; k < 3; ++k) {
    n_[k] = 2 * static_cast<int>(std::floor(box_.length[k] / (2.0 * d_ins)));
    if (n_[k] < 2) {
      std::ostringstream msg;
      msg << "box side " << box_.length[k] << " is shorter than two inserted diameters " << d_ins;
      throw InputError(msg.str());
    }
  }
  const int nz = n_[2];
  if (nz < size_) {
    std::ostringstream msg;
    msg << "random insertion needs at least one cell layer per rank: " << nz << " layers for "
        << size_ << " ranks";
    throw InputError(msg.str());
  }
  w_ = {box_.length.x / n_[0], box_.length.y / n_[1], box_.length.z / nz};
  l_lo_ = nz;
  for (int l = 0; l < nz; ++l)
    if (layer_owner(l) == rank_) {
      l_lo_ = std::min(l_lo_, l);
      l_hi_ = std::max(l_hi_, l);
    }
  // Local storage: owned layers plus one halo layer each side (periodic, deduplicated).
  slot_.assign(nz, -1);
  int n_slots = 0;
  for (int l = l_lo_ - 1; l <= l_hi_ + 1; ++l) {
    const int g = (l % nz + nz) % nz;
    if (slot_[g] < 0)
      slot_[g] = n_slots++;
  }
  cells_per_layer_ = static_cast<std::size_t>(n_[0]) * n_[1];
  cells_.resize(static_cast<std::size_t>(n_slots) * cells_per_layer_);
  // Peers (the owners of the layers next to mine) and the layers of mine each needs as halo.
  // The insertion's z layers are its own partition, whatever the decomposition's rank grid.
  for (int q : {layer_owner((l_lo_ - 1 + nz) % nz), layer_owner((l_hi_ + 1) % nz)})
    if (q != rank_ && std::find(peers_.begin(), peers_.end(), q) == peers_.end())
      peers_.push_back(q);
  peer_layers_.resize(peers_.size());
  for (std::size_t k = 0; k < peers_.size(); ++k) {
    int q_lo = nz, q_hi = -1;
    for (int l = 0; l < nz; ++l)
      if (layer_owner(l) == peers_[k]) {
        q_lo = std::min(q_lo, l);
        q_hi = std::max(q_hi, l);
      }
    for (int l : {(q_lo - 1 + nz) % nz, (q_hi + 1) % nz})
      if (layer_owner(l) == rank_ &&
          std::find(peer_layers_[k].begin(), peer_layers_[k].end(), l) == peer_layers_[k].end())
        peer_layers_[k].push_back(l);
  }
  const std::size_t n_own_cells = static_cast<std::size_t>(l_hi_ - l_lo_ + 1) * cells_per_layer_;
  pending_.assign(n_own_cells, 0.0);
  tries_.assign(n_own_cells, 0);
  draw_queue();
}

double Inserter::draw_radius(std::uint64_t h) const {
  const double a = prm_.radius_min, b = prm_.radius_max;
  if (!prm_.radius_sampler)
    return a + (b - a) * unit(h);
  const double r = prm_.radius_sampler(h);
  if (!(r >= a && r <= b)) {
    std::ostringstream msg;
    msg << "random insertion: the radius sampler returned " << r << " outside [" << a << ", " << b
        << "]";
    throw RunError(msg.str());
  }
  return r;
}

void Inserter::draw_queue() {
  // The N radii, drawn once from hashes of (seed, j) and sorted largest first (ties by j):
  // every rank holds the same queue (N doubles). Cells without a pending grain take the next
  // items of the queue; a rejected grain stays pending in its cell and retries a new position
  // in the next round. All N drawn radii are placed, so the packing holds exactly the drawn
  // sample (no thinning of the large grains by rejections), and large grains go first, while
  // there is room for them.
  queue_.resize(static_cast<std::size_t>(prm_.n_grains));
  std::vector<std::pair<double, std::int64_t>> drawn(queue_.size());
  for (std::int64_t j = 0; j < prm_.n_grains; ++j)
    drawn[static_cast<std::size_t>(j)] = {draw_radius(radius_hash(prm_.seed, j)), j};
  std::sort(drawn.begin(), drawn.end(), [](const auto& x, const auto& y) {
    return x.first > y.first || (x.first == y.first && x.second < y.second);
  });
  for (std::size_t j = 0; j < queue_.size(); ++j)
    queue_[j] = drawn[j].first;
}

template <class Visit> void Inserter::for_each_cell_of_colour(int colour, Visit&& visit) {
  const int cx = colour & 1, cy = (colour >> 1) & 1, cz = (colour >> 2) & 1;
  for (int l = l_lo_; l <= l_hi_; ++l) {
    if (l % 2 != cz)
      continue;
    for (int iy = cy; iy < n_[1]; iy += 2)
      for (int ix = cx; ix < n_[0]; ix += 2)
        visit(l, iy, ix);
  }
}

void Inserter::take_from_queue(int round, int colour) {
  // Cells of this colour that take a new grain: a global slot by an exclusive scan in cell
  // order, scrambled by s -> (m_a s + m_b) mod m so that the queue's size order does not map
  // onto position.
  std::int64_t n_take = 0;
  if (head_ < prm_.n_grains)
    for_each_cell_of_colour(
        colour, [&](int l, int iy, int ix) { n_take += pending_[own_cell(l, iy, ix)] == 0.0; });
  std::int64_t slot = 0, m = 0;
  MPI_Exscan(&n_take, &slot, 1, MPI_INT64_T, MPI_SUM, comm_);
  if (rank_ == 0)
    slot = 0;
  MPI_Allreduce(&n_take, &m, 1, MPI_INT64_T, MPI_SUM, comm_);
  const std::int64_t n_new = std::min<std::int64_t>(m, prm_.n_grains - head_);
  std::int64_t m_a = 1, m_b = 0;
  if (m > 1) {
    m_a = static_cast<std::int64_t>(0.6180339887498949 * static_cast<double>(m)) | 1;
    while (std::gcd(m_a, m) != 1)
      ++m_a;
    m_b = static_cast<std::int64_t>(
        splitmix64(prm_.seed ^ splitmix64(static_cast<std::uint64_t>(round * 8 + colour))) %
        static_cast<std::uint64_t>(m));
  }
  if (head_ < prm_.n_grains)
    for_each_cell_of_colour(colour, [&](int l, int iy, int ix) {
      double& r_pending = pending_[own_cell(l, iy, ix)];
      if (r_pending != 0.0)
        return;
      const std::int64_t k = static_cast<std::int64_t>(
          (static_cast<unsigned __int128>(m_a) * static_cast<std::uint64_t>(slot) +
           static_cast<std::uint64_t>(m_b)) %
          static_cast<std::uint64_t>(m));
      ++slot;
      if (k < n_new)
        r_pending = queue_[static_cast<std::size_t>(head_ + k)];
    });
  head_ += n_new;
}

void Inserter::try_positions(int round, int colour) {
  const int nx = n_[0], ny = n_[1], nz = n_[2];
  for_each_cell_of_colour(colour, [&](int l, int iy, int ix) {
    double& r_pending = pending_[own_cell(l, iy, ix)];
    if (r_pending == 0.0)
      return;
    const std::int64_t cell = (static_cast<std::int64_t>(l) * ny + iy) * nx + ix;
    const double r = r_pending;
    int dz[3], dy[3], dx[3];
    const int mz = periodic_neighbors(l, nz, dz), my = periodic_neighbors(iy, ny, dy),
              mx = periodic_neighbors(ix, nx, dx);
    bool free = false;
    Vec3 x;
    for (int t = 0; t < positions_per_phase && !free; ++t) {
      const std::uint64_t base =
          splitmix64(prm_.seed ^ splitmix64(static_cast<std::uint64_t>(round) ^
                                            splitmix64(static_cast<std::uint64_t>(cell) +
                                                       (static_cast<std::uint64_t>(t) << 48))));
      x = {(ix + unit(splitmix64(base + 1))) * w_.x, (iy + unit(splitmix64(base + 2))) * w_.y,
           (l + unit(splitmix64(base + 3))) * w_.z};
      free = true;
      for (int p = 0; p < mz && free; ++p)
        for (int q = 0; q < my && free; ++q)
          for (int t2 = 0; t2 < mx && free; ++t2)
            for (const Grain& g : cell_at(dz[p], dy[q], dx[t2])) {
              const Vec3 d = box_.minimum_image(g.x - x);
              const double c = s0_ * (r + g.radius);
              if (dot(d, d) < c * c) {
                free = false;
                break;
              }
            }
    }
    int& tries = tries_[own_cell(l, iy, ix)];
    if (!free) {
      if (++tries >= max_tries) {
        released_.push_back(r);
        r_pending = 0.0;
        tries = 0;
      }
      return;
    }
    tries = 0;
    const Grain g{cell, round, x, r};
    cell_at(l, iy, ix).push_back(g);
    fresh_.push_back(g);
    r_pending = 0.0;
  });
}

void Inserter::share_accepted() {
  // This phase's acceptances in the layers the neighbours hold as halo.
  const std::size_t n_peers = peers_.size();
  std::vector<std::vector<Grain>> send(n_peers), recv(n_peers);
  std::vector<std::uint64_t> n_send(n_peers), n_recv(n_peers, 0);
  for (std::size_t k = 0; k < n_peers; ++k) {
    for (const Grain& g : fresh_) {
      const int l = static_cast<int>(g.cell / static_cast<std::int64_t>(cells_per_layer_));
      if (std::find(peer_layers_[k].begin(), peer_layers_[k].end(), l) != peer_layers_[k].end())
        send[k].push_back(g);
    }
    n_send[k] = send[k].size();
  }
  std::vector<MPI_Request> req;
  for (std::size_t k = 0; k < n_peers; ++k) {
    req.emplace_back();
    MPI_Irecv(&n_recv[k], 1, MPI_UINT64_T, peers_[k], 7201, comm_, &req.back());
    req.emplace_back();
    MPI_Isend(&n_send[k], 1, MPI_UINT64_T, peers_[k], 7201, comm_, &req.back());
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
  req.clear();
  for (std::size_t k = 0; k < n_peers; ++k) {
    recv[k].resize(n_recv[k]);
    req.emplace_back();
    MPI_Irecv(recv[k].data(), static_cast<int>(n_recv[k] * sizeof(Grain)), MPI_BYTE, peers_[k],
              7202, comm_, &req.back());
    req.emplace_back();
    MPI_Isend(send[k].data(), static_cast<int>(n_send[k] * sizeof(Grain)), MPI_BYTE, peers_[k],
              7202, comm_, &req.back());
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
  const int nx = n_[0];
  for (const auto& list : recv)
    for (const Grain& g : list) {
      const std::int64_t in_layer = g.cell % static_cast<std::int64_t>(cells_per_layer_);
      const int l = static_cast<int>(g.cell / static_cast<std::int64_t>(cells_per_layer_));
      cell_at(l, static_cast<int>(in_layer / nx), static_cast<int>(in_layer % nx)).push_back(g);
    }
}

std::int64_t Inserter::return_released() {
  // Global count (exact integer sum). Grains released from cells where they did not fit go
  // back to the front of the queue, in global cell order (the same on every rank).
  std::int64_t counts[2] = {static_cast<std::int64_t>(fresh_.size()),
                            static_cast<std::int64_t>(released_.size())};
  std::int64_t sums[2] = {0, 0};
  MPI_Allreduce(counts, sums, 2, MPI_INT64_T, MPI_SUM, comm_);
  if (sums[1] > 0) {
    std::vector<int> n_released_by_rank(size_), displ(size_);
    const int n_rel = static_cast<int>(released_.size());
    MPI_Allgather(&n_rel, 1, MPI_INT, n_released_by_rank.data(), 1, MPI_INT, comm_);
    for (int q = 0; q < size_; ++q)
      displ[q] = q == 0 ? 0 : displ[q - 1] + n_released_by_rank[q - 1];
    head_ -= sums[1]; // those grains were taken from the queue before: room at its front
    MPI_Allgatherv(released_.data(), n_rel, MPI_DOUBLE, queue_.data() + head_,
                   n_released_by_rank.data(), displ.data(), MPI_DOUBLE, comm_);
  }
  return sums[0];
}

int Inserter::run() {
  std::int64_t total = 0;
  for (int round = 0; round < prm_.max_rounds; ++round)
    for (int colour = 0; colour < 8; ++colour) {
      fresh_.clear();
      released_.clear();
      take_from_queue(round, colour);
      try_positions(round, colour);
      share_accepted();
      total += return_released();
      if (total == prm_.n_grains) // done when every queued grain is placed
        return round + 1;
    }
  std::ostringstream msg;
  msg << "random insertion placed only " << total << " of " << prm_.n_grains << " grains in "
      << prm_.max_rounds << " rounds: lower the insertion solid fraction";
  throw RunError(msg.str());
}

void Inserter::collect(Particles& out) const {
  // Owned grains in global (cell, round) order; ids by an exclusive scan over ranks.
  std::vector<Grain> mine;
  for (int l = l_lo_; l <= l_hi_; ++l)
    for (int iy = 0; iy < n_[1]; ++iy)
      for (int ix = 0; ix < n_[0]; ++ix)
        for (const Grain& g : cell_at(l, iy, ix))
          mine.push_back(g);
  std::int64_t n_mine = static_cast<std::int64_t>(mine.size()), first_id = 0;
  MPI_Exscan(&n_mine, &first_id, 1, MPI_INT64_T, MPI_SUM, comm_);
  if (rank_ == 0)
    first_id = 0;
  out = Particles{};
  for (std::size_t k = 0; k < mine.size(); ++k) {
    const double r = mine[k].radius;
    out.push_back(first_id + static_cast<std::int64_t>(k), box_.wrap(mine[k].x), {}, {}, r,
                  prm_.density * sphere_volume(r));
  }
  out.n_owned = out.size();
}

} // namespace

InsertionResult random_insertion(const InsertionParams& prm, const parallel::Decomposition& decomp,
                                 Particles& out) {
  Inserter inserter(prm, decomp);
  const int rounds = inserter.run();
  inserter.collect(out);
  decomp.redistribute(out); // layers to the decomposition's subdomains
  return {inserter.radius_scale(), rounds};
}

} // namespace wetpack::dem
