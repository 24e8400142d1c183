// Partition-independent random sequential insertion by colour rounds (see insertion.hpp).
#include "wetpack/dem/insertion.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <numbers>
#include <numeric>
#include <sstream>
#include <vector>

#include "wetpack/core/collective.hpp"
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
  /// The most radius-queue items (sorted block plus released) any rank held at once.
  std::int64_t queue_items_max() const;
  std::int64_t released() const { return released_total_; }
  std::int64_t front_max() const { return front_max_; }

private:
  double draw_radius(std::uint64_t h) const;
  void draw_queue();
  /// The rank whose block [t_q, t_{q+1}) holds position `pos` of S.
  int block_owner(std::int64_t pos) const;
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
  // The radius queue, distributed: the N radii sorted largest first (S) are cut into the
  // ranks' blocks of positions [t_q, t_{q+1}), t_q = floor(q N / P); grains released from
  // their cells go to the front (F) as segments held by the ranks that released them. The
  // queue is F followed by S[s_next_, N).
  struct Segment {
    int rank;           // holder
    std::int64_t count; // items
    std::size_t offset; // first item in the holder's front_store_ (meaningful on the holder)
  };
  std::int64_t block_begin(int q) const {
    return static_cast<std::int64_t>(
        (static_cast<unsigned __int128>(prm_.n_grains) * static_cast<unsigned>(q)) /
        static_cast<unsigned>(size_));
  }
  std::int64_t remaining() const { return front_size_ + (prm_.n_grains - s_next_); }
  std::vector<double> block_;       // S[block_begin(rank_), block_begin(rank_ + 1))
  std::int64_t s_next_ = 0;         // next unused position of S
  std::vector<Segment> front_;      // F, front first
  std::vector<double> front_store_; // this rank's items of F
  std::int64_t front_size_ = 0;
  std::int64_t queue_items_max_ = 0; // most queue items this rank held at once
  std::vector<double> pending_;      // per owned cell: radius waiting (0: none)
  std::vector<int> tries_;
  std::vector<Grain> fresh_; // accepted in the current phase
  std::vector<double> released_;
  std::int64_t released_total_ = 0;
  std::int64_t front_max_ = 0; // the longest front of the queue (global)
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
  return prm_.radius_sampler(h); // checked against [a, b] by draw_queue
}

int Inserter::block_owner(std::int64_t pos) const {
  int lo = 0, hi = size_ - 1; // the last q with block_begin(q) <= pos
  while (lo < hi) {
    const int mid = lo + (hi - lo + 1) / 2;
    if (block_begin(mid) <= pos)
      lo = mid;
    else
      hi = mid - 1;
  }
  return lo;
}

namespace {

/// Bit pattern of a double; for non-negative values it orders as the values do.
std::uint64_t bits_of(double x) {
  std::uint64_t u = 0;
  std::memcpy(&u, &x, sizeof u);
  return u;
}
double from_bits(std::uint64_t u) {
  double x = 0;
  std::memcpy(&x, &u, sizeof x);
  return x;
}
/// In `v` sorted largest first: the number of items > x, and of items >= x.
std::int64_t count_above(const std::vector<double>& v, double x) {
  return std::lower_bound(v.begin(), v.end(), x, std::greater<>()) - v.begin();
}
std::int64_t count_at_least(const std::vector<double>& v, double x) {
  return std::upper_bound(v.begin(), v.end(), x, std::greater<>()) - v.begin();
}

} // namespace

void Inserter::draw_queue() {
  // The N radii, drawn once from hashes of (seed, j) and sorted largest first. Cells without a
  // pending grain take the next items of the queue; a rejected grain stays pending in its cell
  // and retries a new position in the next round. All N drawn radii are placed, so the packing
  // holds exactly the drawn sample (no thinning of the large grains by rejections), and large
  // grains go first, while there is room for them.
  //
  // Distributed: rank q draws the radii j of its block [t_q, t_{q+1}) and holds the sorted
  // sequence S at the same positions. Only the values matter (equal radii are
  // interchangeable), so S is fixed by the multiset of the draws: the values at the block ends
  // come from a bisection on the bit patterns against global counts, the values strictly
  // between a block's two end values go to its rank, and the copies of the end values are
  // made there from the global counts. O(N / P + P) per rank.
  const std::int64_t n = prm_.n_grains;
  const std::int64_t j_lo = block_begin(rank_), j_hi = block_begin(rank_ + 1);
  const double a = prm_.radius_min, b = prm_.radius_max;
  std::vector<double> mine(static_cast<std::size_t>(j_hi - j_lo));
  std::int64_t bad_j = n;
  for (std::int64_t j = j_lo; j < j_hi; ++j) {
    const double r = draw_radius(radius_hash(prm_.seed, j));
    if (!(r >= a && r <= b) && bad_j == n)
      bad_j = j;
    mine[static_cast<std::size_t>(j - j_lo)] = r;
  }
  std::int64_t first_bad = n;
  MPI_Allreduce(&bad_j, &first_bad, 1, MPI_INT64_T, MPI_MIN, comm_);
  if (first_bad < n) { // the first bad draw in j order, as a serial draw meets it
    const int holder = block_owner(first_bad);
    double r = holder == rank_ ? mine[static_cast<std::size_t>(first_bad - j_lo)] : 0.0;
    MPI_Bcast(&r, 1, MPI_DOUBLE, holder, comm_);
    std::ostringstream msg;
    msg << "random insertion: the radius sampler returned " << r << " outside [" << a << ", " << b
        << "]";
    throw RunError(msg.str());
  }
  std::sort(mine.begin(), mine.end(), std::greater<>());

  // The values at the first and last position of every non-empty block: the smallest v with
  // #{r > v} <= position, by bisection on the bit patterns in [a, b].
  std::vector<std::int64_t> target; // positions 2q, 2q + 1: first and last of block q
  for (int q = 0; q < size_; ++q) {
    const std::int64_t t0 = block_begin(q), t1 = block_begin(q + 1);
    target.push_back(t0 < t1 ? t0 : -1);
    target.push_back(t0 < t1 ? t1 - 1 : -1);
  }
  const std::size_t n_target = target.size();
  std::vector<std::uint64_t> lo(n_target, bits_of(a)), hi(n_target, bits_of(b));
  std::vector<std::int64_t> local(n_target), global(n_target);
  for (;;) {
    bool open = false;
    for (std::size_t i = 0; i < n_target; ++i) {
      const std::uint64_t mid = lo[i] + (hi[i] - lo[i]) / 2;
      local[i] = target[i] >= 0 && lo[i] < hi[i] ? count_above(mine, from_bits(mid)) : 0;
      open = open || (target[i] >= 0 && lo[i] < hi[i]);
    }
    if (!open) // the same on every rank: lo and hi follow the global counts
      break;
    MPI_Allreduce(local.data(), global.data(), static_cast<int>(n_target), MPI_INT64_T, MPI_SUM,
                  comm_);
    for (std::size_t i = 0; i < n_target; ++i)
      if (target[i] >= 0 && lo[i] < hi[i]) {
        const std::uint64_t mid = lo[i] + (hi[i] - lo[i]) / 2;
        if (global[i] <= target[i])
          hi[i] = mid;
        else
          lo[i] = mid + 1;
      }
  }
  std::vector<double> end_value(n_target);
  std::vector<std::int64_t> counts(2 * n_target), sums(2 * n_target);
  for (std::size_t i = 0; i < n_target; ++i) {
    end_value[i] = from_bits(lo[i]);
    counts[2 * i] = count_above(mine, end_value[i]);
    counts[2 * i + 1] = count_at_least(mine, end_value[i]);
  }
  MPI_Allreduce(counts.data(), sums.data(), static_cast<int>(2 * n_target), MPI_INT64_T, MPI_SUM,
                comm_);

  // Values strictly between block q's end values go to rank q.
  std::vector<int> n_send(size_, 0), n_recv(size_, 0), s_displ(size_, 0), r_displ(size_, 0);
  std::vector<double> send;
  for (int q = 0; q < size_; ++q) {
    s_displ[q] = static_cast<int>(send.size());
    if (target[2 * q] < 0)
      continue;
    const double top = end_value[2 * q], bottom = end_value[2 * q + 1];
    const std::int64_t from = count_at_least(mine, top), to = count_above(mine, bottom);
    for (std::int64_t k = from; k < to; ++k)
      send.push_back(mine[static_cast<std::size_t>(k)]);
    n_send[q] = static_cast<int>(send.size()) - s_displ[q];
  }
  MPI_Alltoall(n_send.data(), 1, MPI_INT, n_recv.data(), 1, MPI_INT, comm_);
  for (int q = 1; q < size_; ++q)
    r_displ[q] = r_displ[q - 1] + n_recv[q - 1];
  std::vector<double> inner(static_cast<std::size_t>(r_displ[size_ - 1] + n_recv[size_ - 1]));
  MPI_Alltoallv(send.data(), n_send.data(), s_displ.data(), MPI_DOUBLE, inner.data(), n_recv.data(),
                r_displ.data(), MPI_DOUBLE, comm_);
  mine = {};
  send = {};
  std::sort(inner.begin(), inner.end(), std::greater<>());

  block_.clear();
  if (j_lo < j_hi) {
    const std::size_t i0 = 2 * static_cast<std::size_t>(rank_), i1 = i0 + 1;
    const double top = end_value[i0], bottom = end_value[i1];
    const std::int64_t size = j_hi - j_lo;
    // copies of the top value in my block: from j_lo to the end of its run (or of the block)
    const std::int64_t n_top = top == bottom ? size : sums[2 * i0 + 1] - j_lo;
    const std::int64_t n_bottom = top == bottom ? 0 : j_hi - sums[2 * i1];
    block_.assign(static_cast<std::size_t>(n_top), top);
    block_.insert(block_.end(), inner.begin(), inner.end());
    block_.insert(block_.end(), static_cast<std::size_t>(n_bottom), bottom);
  }
  // Every rank's block holds exactly its positions (else the sort is wrong: stop everywhere).
  if (!all_ok(comm_, static_cast<std::int64_t>(block_.size()) == j_hi - j_lo))
    throw RunError("random insertion: internal error in the distributed sort of the radii");
  queue_items_max_ = static_cast<std::int64_t>(block_.size());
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

namespace {

/// The inverse of a modulo m (gcd(a, m) = 1, m >= 1), by the extended Euclid algorithm.
std::int64_t inverse_mod(std::int64_t a, std::int64_t m) {
  std::int64_t r0 = m, r1 = a % m, s0 = 0, s1 = 1;
  while (r1 != 0) {
    const std::int64_t q = r0 / r1;
    std::int64_t t = r0 - q * r1;
    r0 = r1;
    r1 = t;
    t = s0 - q * s1;
    s0 = s1;
    s1 = t;
  }
  return ((s0 % m) + m) % m;
}

} // namespace

void Inserter::take_from_queue(int round, int colour) {
  // Cells of this colour that take a new grain: a global slot by an exclusive scan in cell
  // order, scrambled by s -> k = (m_a s + m_b) mod m so that the queue's size order does not
  // map onto position; slot s takes queue item k when k < n_new. The holders of the queue
  // items send each to the rank of its slot (s from k by the inverse map).
  const std::int64_t left = remaining();
  std::vector<std::size_t> taking; // own cells that take a grain, in global cell order
  if (left > 0)
    for_each_cell_of_colour(colour, [&](int l, int iy, int ix) {
      const std::size_t c = own_cell(l, iy, ix);
      if (pending_[c] == 0.0)
        taking.push_back(c);
    });
  std::int64_t n_take = static_cast<std::int64_t>(taking.size());
  std::int64_t slot = 0, m = 0;
  MPI_Exscan(&n_take, &slot, 1, MPI_INT64_T, MPI_SUM, comm_);
  if (rank_ == 0)
    slot = 0;
  MPI_Allreduce(&n_take, &m, 1, MPI_INT64_T, MPI_SUM, comm_);
  const std::int64_t n_new = std::min<std::int64_t>(m, left);
  if (n_new == 0) // the same on every rank
    return;
  std::int64_t m_a = 1, m_b = 0;
  if (m > 1) {
    m_a = static_cast<std::int64_t>(0.6180339887498949 * static_cast<double>(m)) | 1;
    while (std::gcd(m_a, m) != 1)
      ++m_a;
    m_b = static_cast<std::int64_t>(
        splitmix64(prm_.seed ^ splitmix64(static_cast<std::uint64_t>(round * 8 + colour))) %
        static_cast<std::uint64_t>(m));
  }
  const std::int64_t a_inv = inverse_mod(m_a, m);
  std::vector<std::int64_t> first_slot(static_cast<std::size_t>(size_));
  MPI_Allgather(&slot, 1, MPI_INT64_T, first_slot.data(), 1, MPI_INT64_T, comm_);

  struct Item {
    std::int64_t slot;
    double radius;
  };
  std::vector<std::vector<Item>> out(static_cast<std::size_t>(size_));
  auto send = [&](std::int64_t k, double r) {
    const std::int64_t s = static_cast<std::int64_t>(
        (static_cast<unsigned __int128>(a_inv) * static_cast<std::uint64_t>((k - m_b + m) % m)) %
        static_cast<std::uint64_t>(m));
    const int q = static_cast<int>(std::upper_bound(first_slot.begin(), first_slot.end(), s) -
                                   first_slot.begin()) -
                  1;
    out[static_cast<std::size_t>(q)].push_back({s, r});
  };
  // Items 0 .. n_new - 1 of the queue F ++ S[s_next_, N) that this rank holds.
  std::int64_t k0 = 0;
  for (const Segment& seg : front_) {
    if (k0 >= n_new)
      break;
    if (seg.rank == rank_)
      for (std::int64_t i = 0; i < seg.count && k0 + i < n_new; ++i)
        send(k0 + i, front_store_[seg.offset + static_cast<std::size_t>(i)]);
    k0 += seg.count;
  }
  const std::int64_t b0 = block_begin(rank_), b1 = block_begin(rank_ + 1);
  const std::int64_t to_s = s_next_ + std::max<std::int64_t>(0, n_new - front_size_);
  for (std::int64_t pos = std::max(s_next_, b0); pos < std::min(to_s, b1); ++pos)
    send(front_size_ + (pos - s_next_), block_[static_cast<std::size_t>(pos - b0)]);

  std::vector<int> n_send(size_), n_recv(size_), s_displ(size_, 0), r_displ(size_, 0);
  std::vector<Item> flat;
  for (int q = 0; q < size_; ++q) {
    s_displ[q] = static_cast<int>(flat.size() * sizeof(Item));
    flat.insert(flat.end(), out[q].begin(), out[q].end());
    n_send[q] = static_cast<int>(out[q].size() * sizeof(Item));
  }
  MPI_Alltoall(n_send.data(), 1, MPI_INT, n_recv.data(), 1, MPI_INT, comm_);
  for (int q = 1; q < size_; ++q)
    r_displ[q] = r_displ[q - 1] + n_recv[q - 1];
  std::vector<Item> got(static_cast<std::size_t>(r_displ[size_ - 1] + n_recv[size_ - 1]) /
                        sizeof(Item));
  MPI_Alltoallv(flat.data(), n_send.data(), s_displ.data(), MPI_BYTE, got.data(), n_recv.data(),
                r_displ.data(), MPI_BYTE, comm_);
  for (const Item& it : got)
    pending_[taking[static_cast<std::size_t>(it.slot - slot)]] = it.radius;

  // Pop the n_new items off the front of the queue.
  std::int64_t from_front = std::min(front_size_, n_new);
  front_size_ -= from_front;
  s_next_ += n_new - from_front;
  std::size_t used = 0;
  while (from_front > 0) {
    Segment& seg = front_[used];
    const std::int64_t take = std::min(seg.count, from_front);
    seg.count -= take;
    seg.offset += static_cast<std::size_t>(take);
    from_front -= take;
    if (seg.count == 0)
      ++used;
  }
  front_.erase(front_.begin(), front_.begin() + static_cast<std::ptrdiff_t>(used));
  if (front_size_ == 0) {
    front_.clear();
    front_store_.clear();
  }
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
  // back to the front of the queue in global cell order: one segment per releasing rank, in
  // rank order, each held by its rank.
  std::int64_t counts[2] = {static_cast<std::int64_t>(fresh_.size()),
                            static_cast<std::int64_t>(released_.size())};
  std::int64_t sums[2] = {0, 0};
  MPI_Allreduce(counts, sums, 2, MPI_INT64_T, MPI_SUM, comm_);
  if (sums[1] > 0) {
    std::vector<std::int64_t> n_by_rank(static_cast<std::size_t>(size_));
    MPI_Allgather(&counts[1], 1, MPI_INT64_T, n_by_rank.data(), 1, MPI_INT64_T, comm_);
    std::vector<Segment> segs;
    for (int q = 0; q < size_; ++q)
      if (n_by_rank[static_cast<std::size_t>(q)] > 0)
        segs.push_back({q, n_by_rank[static_cast<std::size_t>(q)],
                        q == rank_ ? front_store_.size() : std::size_t{0}});
    front_store_.insert(front_store_.end(), released_.begin(), released_.end());
    segs.insert(segs.end(), front_.begin(), front_.end());
    front_ = std::move(segs);
    front_size_ += sums[1];
    front_max_ = std::max(front_max_, front_size_);
    released_total_ += sums[1];
    queue_items_max_ =
        std::max(queue_items_max_, static_cast<std::int64_t>(block_.size() + front_store_.size()));
  }
  return sums[0];
}

std::int64_t Inserter::queue_items_max() const {
  std::int64_t most = 0;
  MPI_Allreduce(&queue_items_max_, &most, 1, MPI_INT64_T, MPI_MAX, comm_);
  return most;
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
  return {inserter.radius_scale(), rounds, inserter.queue_items_max(), inserter.released(),
          inserter.front_max()};
}

} // namespace wetpack::dem
