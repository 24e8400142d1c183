// Cartesian decomposition: ownership, migration with spring history, ghost halos. The records
// themselves are packed by the grain store (GrainRecords); this file only moves them.
#include "wetpack/parallel/decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <tuple>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"

namespace wetpack::parallel {

namespace {

constexpr int tag_ghost_size = 7101;
constexpr int tag_ghost = 7102;
constexpr int tag_migrate_size = 7103;
constexpr int tag_migrate = 7104;
constexpr const char* axis_name[3] = {"x", "y", "z"};

/// Sizes then payloads with each peer (one message each way per peer, possibly empty).
template <class T>
std::vector<std::vector<T>> exchange(MPI_Comm comm, const std::vector<int>& peers,
                                     const std::vector<std::vector<T>>& out, int tag_size,
                                     int tag_data) {
  const std::size_t n = peers.size();
  std::vector<std::uint64_t> send_size(n), recv_size(n, 0);
  std::vector<MPI_Request> req;
  req.reserve(2 * n);
  for (std::size_t k = 0; k < n; ++k) {
    send_size[k] = out[k].size();
    req.emplace_back();
    MPI_Irecv(&recv_size[k], 1, MPI_UINT64_T, peers[k], tag_size, comm, &req.back());
    req.emplace_back();
    MPI_Isend(&send_size[k], 1, MPI_UINT64_T, peers[k], tag_size, comm, &req.back());
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
  req.clear();
  std::vector<std::vector<T>> in(n);
  for (std::size_t k = 0; k < n; ++k) {
    in[k].resize(recv_size[k]);
    req.emplace_back();
    MPI_Irecv(in[k].data(), static_cast<int>(recv_size[k] * sizeof(T)), MPI_BYTE, peers[k],
              tag_data, comm, &req.back());
    req.emplace_back();
    MPI_Isend(out[k].data(), static_cast<int>(send_size[k] * sizeof(T)), MPI_BYTE, peers[k],
              tag_data, comm, &req.back());
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
  return in;
}

/// Payloads of known sizes with each peer (refresh: the sizes of the last build).
void exchange_known(MPI_Comm comm, const std::vector<int>& peers,
                    const std::vector<std::vector<double>>& out,
                    std::vector<std::vector<double>>& in, int tag) {
  std::vector<MPI_Request> req;
  req.reserve(2 * peers.size());
  for (std::size_t k = 0; k < peers.size(); ++k) {
    req.emplace_back();
    MPI_Irecv(in[k].data(), static_cast<int>(in[k].size()), MPI_DOUBLE, peers[k], tag, comm,
              &req.back());
    req.emplace_back();
    MPI_Isend(out[k].data(), static_cast<int>(out[k].size()), MPI_DOUBLE, peers[k], tag, comm,
              &req.back());
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
}

} // namespace

std::string RankGrid::str() const {
  return std::to_string(n[0]) + "x" + std::to_string(n[1]) + "x" + std::to_string(n[2]);
}

std::string grid_problem(const RankGrid& grid, const geometry::Box& box, double halo) {
  std::ostringstream msg;
  for (int d = 0; d < 3; ++d) {
    const int p = grid.n[d];
    const double len = box.length[d], width = len / p;
    if (p < 1) {
      msg << "needs at least one rank along " << axis_name[d];
      return msg.str();
    }
    const bool exchanges = d == 2 || p > 1;
    if (!exchanges)
      continue;
    if (width < halo) {
      msg << "subdomain " << axis_name[d] << " width " << width << " is thinner than the halo "
          << halo;
      return msg.str();
    }
    if (d < 2 && width + 2.0 * halo > len) {
      msg << "subdomain " << axis_name[d] << " width " << width << " plus two halos " << halo
          << " exceeds the box side " << len;
      return msg.str();
    }
  }
  return "";
}

std::vector<RankGrid> valid_grids(int size, const geometry::Box& box, double halo) {
  std::vector<RankGrid> out;
  for (int px = 1; px <= size; ++px)
    for (int py = 1; px * py <= size; ++py)
      if (size % (px * py) == 0) {
        const RankGrid g{{px, py, size / (px * py)}};
        if (grid_problem(g, box, halo).empty())
          out.push_back(g);
      }
  return out;
}

RankGrid choose_grid(int size, const geometry::Box& box, double halo) {
  RankGrid best;
  double best_cost = std::numeric_limits<double>::infinity();
  for (const RankGrid& g : valid_grids(size, box, halo)) {
    const Vec3 w{box.length.x / g.n[0], box.length.y / g.n[1], box.length.z / g.n[2]};
    // Ghost volume per rank: two layers of thickness halo on each exchanging face pair.
    double cost = 2.0 * w.x * w.y;
    if (g.n[0] > 1)
      cost += 2.0 * w.y * w.z;
    if (g.n[1] > 1)
      cost += 2.0 * w.x * w.z;
    // Ties (within rounding) to the grid with more ranks along z, then along y.
    const bool better = cost < best_cost * (1.0 - 1e-12) ||
                        (cost <= best_cost * (1.0 + 1e-12) &&
                         std::tie(g.n[2], g.n[1]) > std::tie(best.n[2], best.n[1]));
    if (better) {
      best = g;
      best_cost = cost;
    }
  }
  if (best.count() == 0) {
    std::ostringstream msg;
    const double lz = box.length.z;
    if (lz < halo)
      // Not a matter of ranks: the box is lower than the ghost halo of its largest grain.
      msg << "box height " << lz << " is below the ghost halo " << halo
          << " (-tess_halo times the largest grain diameter): the largest grain is too large "
             "for this box; use a taller box or smaller grains";
    else {
      int most = 1;
      for (int q = 1; q < size; ++q)
        if (!valid_grids(q, box, halo).empty())
          most = q;
      msg << "no rank grid of " << size << " ranks gives subdomains at least as wide as the halo "
          << halo << " in a box " << box.length.x << " x " << box.length.y << " x " << lz
          << ": use fewer ranks (at most " << most << ")";
    }
    throw InputError(msg.str());
  }
  return best;
}

Decomposition::Decomposition(MPI_Comm comm, const geometry::Box& box, double halo, RankGrid grid)
    : comm_(comm), box_(box), halo_(halo) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  if (!(halo >= 0.0))
    throw InputError("ghost halo width must be non-negative");
  if (grid.automatic()) {
    grid_ = choose_grid(size_, box_, halo_);
  } else {
    grid_ = grid;
    if (grid_.count() != size_)
      throw InputError("option -decomp_grid: " + grid_.str() + " is " +
                       std::to_string(grid_.count()) + " ranks, but the run has " +
                       std::to_string(size_));
    if (const std::string e = grid_problem(grid_, box_, halo_); !e.empty())
      throw InputError("option -decomp_grid " + grid_.str() + ": " + e + ": use fewer ranks there");
  }
  coords_ = coords_of(rank_);
  place();
}

std::array<int, 3> Decomposition::coords_of(int rank) const {
  return {rank % grid_.n[0], (rank / grid_.n[0]) % grid_.n[1], rank / (grid_.n[0] * grid_.n[1])};
}

int Decomposition::rank_at(std::array<int, 3> c) const {
  for (int d = 0; d < 3; ++d)
    c[d] = (c[d] % grid_.n[d] + grid_.n[d]) % grid_.n[d];
  return (c[2] * grid_.n[1] + c[1]) * grid_.n[0] + c[0];
}

void Decomposition::set_corners() {
  for (int d = 0; d < 3; ++d) {
    const double len = box_.length[d];
    lo_[d] = len * coords_[d] / grid_.n[d];
    hi_[d] = len * (coords_[d] + 1) / grid_.n[d];
  }
}

double Decomposition::near_coordinate(int d, double u) const {
  if (u < lo_[d] || u >= hi_[d])
    u -= box_.length[d] * std::nearbyint((u - 0.5 * (lo_[d] + hi_[d])) / box_.length[d]);
  return u;
}

void Decomposition::place() {
  set_corners();
  // Offsets: along x and y only where split, along z always (a lone rank is its own neighbour).
  // One channel per distinct neighbour rank, in rank order: the message order does not matter
  // (arrivals are sorted), but a fixed one keeps runs repeatable.
  offsets_.clear();
  std::vector<int> ranks;
  auto range = [&](int d) { return d == 2 || grid_.n[d] > 1 ? 1 : 0; };
  for (int dz = -range(2); dz <= range(2); ++dz)
    for (int dy = -range(1); dy <= range(1); ++dy)
      for (int dx = -range(0); dx <= range(0); ++dx) {
        if (dx == 0 && dy == 0 && dz == 0)
          continue;
        Offset o{{dx, dy, dz}, 0, 0};
        // channel holds the rank until the ranks are numbered below
        o.channel = rank_at({coords_[0] + dx, coords_[1] + dy, coords_[2] + dz});
        if (dz > 0 && coords_[2] == grid_.n[2] - 1)
          o.z_wrap = -1; // my top grains appear below the receiver's bottom
        if (dz < 0 && coords_[2] == 0)
          o.z_wrap = 1;
        offsets_.push_back(o);
        ranks.push_back(o.channel);
      }
  std::sort(ranks.begin(), ranks.end());
  ranks.erase(std::unique(ranks.begin(), ranks.end()), ranks.end());
  channels_.assign(ranks.size(), Channel{});
  peers_.clear();
  for (std::size_t k = 0; k < ranks.size(); ++k) {
    channels_[k].rank = ranks[k];
    if (ranks[k] != rank_)
      peers_.push_back(ranks[k]); // also the migration peers
  }
  for (Offset& o : offsets_)
    o.channel =
        static_cast<int>(std::lower_bound(ranks.begin(), ranks.end(), o.channel) - ranks.begin());
  ghost_shift_.clear();
}

double Decomposition::min_width() const {
  double w = hi_.z - lo_.z;
  for (int d = 0; d < 2; ++d)
    if (grid_.n[d] > 1)
      w = std::min(w, hi_[d] - lo_[d]);
  return w;
}

double Decomposition::max_halo() const {
  double h = min_width();
  for (int d = 0; d < 2; ++d)
    if (grid_.n[d] > 1)
      h = std::min(h, 0.5 * (box_.length[d] - (hi_[d] - lo_[d])));
  return h;
}

geometry::Subdomain Decomposition::subdomain(double halo) const {
  return geometry::Subdomain(lo_, hi_, halo, grid_.n[0] > 1, grid_.n[1] > 1);
}

void Decomposition::set_box(const geometry::Box& box) {
  if (const std::string e = grid_problem(grid_, box, halo_); !e.empty())
    throw RunError("the box changed to " + std::to_string(box.length.x) + " x " +
                   std::to_string(box.length.y) + " x " + std::to_string(box.length.z) +
                   " and the rank grid " + grid_.str() + " no longer fits it: " + e);
  box_ = box;
  set_corners();
}

int Decomposition::owner_of(const Vec3& x) const {
  std::array<int, 3> c{};
  for (int d = 0; d < 3; ++d) {
    const double len = box_.length[d];
    const double u = x[d] - len * std::floor(x[d] / len);
    c[d] = std::clamp(static_cast<int>(std::floor(u * grid_.n[d] / len)), 0, grid_.n[d] - 1);
  }
  return rank_at(c);
}

void Decomposition::migrate(GrainRecords& p) const {
  p.drop_ghosts();
  const std::size_t n_owned = p.owned_count();
  for (std::size_t i = 0; i < n_owned; ++i)
    p.set_position(i, box_.wrap(p.position(i)));

  std::vector<std::vector<char>> out(peers_.size());
  std::vector<char> leaving(n_owned, 0);
  bool far = false;
  for (std::size_t i = 0; i < n_owned; ++i) {
    const int o = owner_of(p.position(i));
    if (o == rank_)
      continue;
    const auto it = std::find(peers_.begin(), peers_.end(), o);
    if (it == peers_.end()) {
      far = true;
      continue;
    }
    p.pack_owned(i, out[it - peers_.begin()]);
    leaving[i] = 1;
  }
  int far_any = far ? 1 : 0, far_global = 0;
  MPI_Allreduce(&far_any, &far_global, 1, MPI_INT, MPI_MAX, comm_);
  if (far_global)
    throw RunError("a grain moved further than one subdomain between two neighbour-list rebuilds");
  const auto in = exchange(comm_, peers_, out, tag_migrate_size, tag_migrate);

  // Compact the staying grains, append the arrivals, restore the canonical order (by id).
  p.remove_owned(leaving);
  for (const auto& b : in)
    p.unpack_owned(b);
  p.sort_owned_by_id();
}

void Decomposition::keep_owned(GrainRecords& p) const {
  p.drop_ghosts();
  // x and y wrapped as always; z at the image nearest the subdomain, so that a grain that
  // crossed the periodic cut keeps its neighbours (z has no minimum image). Inside the
  // subdomain nothing changes.
  for (std::size_t i = 0; i < p.owned_count(); ++i) {
    const double z = p.position(i).z;
    Vec3 x = box_.wrap(p.position(i));
    x.z = near_coordinate(2, z);
    p.set_position(i, x);
  }
}

double Decomposition::outside_distance(const GrainRecords& p) const {
  double out = 0.0;
  for (std::size_t i = 0; i < p.owned_count(); ++i) {
    const Vec3 x = p.position(i);
    for (int d = 0; d < 3; ++d) {
      if (d < 2 && grid_.n[d] == 1)
        continue;
      const double u = near_coordinate(d, x[d]);
      out = std::max({out, lo_[d] - u, u - hi_[d]});
    }
  }
  return out;
}

void Decomposition::redistribute(GrainRecords& p) const {
  p.drop_ghosts();
  const std::size_t n_owned = p.owned_count();
  for (std::size_t i = 0; i < n_owned; ++i)
    p.set_position(i, box_.wrap(p.position(i)));
  std::vector<std::vector<char>> out(static_cast<std::size_t>(size_));
  std::vector<char> leaving(n_owned, 0);
  for (std::size_t i = 0; i < n_owned; ++i) {
    const int o = owner_of(p.position(i));
    if (o == rank_)
      continue;
    p.pack_owned(i, out[static_cast<std::size_t>(o)]);
    leaving[i] = 1;
  }
  const std::vector<std::vector<char>> in = exchange_bytes(comm_, out);
  p.remove_owned(leaving);
  for (const std::vector<char>& bytes : in)
    p.unpack_owned(std::span<const char>(bytes.data(), bytes.size()));
  p.sort_owned_by_id();
}

void Decomposition::build_ghosts(GrainRecords& p, double halo) {
  for (int d = 0; d < 3; ++d)
    if ((d == 2 || grid_.n[d] > 1) && (!(halo >= 0.0) || halo > hi_[d] - lo_[d])) {
      std::ostringstream msg;
      msg << "ghost halo " << halo << " is wider than the subdomain " << axis_name[d] << " width "
          << hi_[d] - lo_[d] << ": use fewer ranks than " << size_;
      throw InputError(msg.str());
    }
  p.drop_ghosts();
  for (Channel& c : channels_) {
    c.send.clear();
    c.send_shift.clear();
  }
  // Each owned grain goes once to every (channel, z shift) one of its offsets reaches.
  const double lz = box_.length.z;
  std::vector<std::pair<int, int>> keys; // (channel, z wrap) of this grain
  for (std::size_t i = 0; i < p.owned_count(); ++i) {
    const Vec3 x = p.position(i);
    bool near_lo[3], near_hi[3];
    for (int d = 0; d < 3; ++d) {
      // A grain kept by keep_owned may have wrapped across the periodic boundary.
      const double u = near_coordinate(d, x[d]);
      near_lo[d] = u < lo_[d] + halo;
      near_hi[d] = u >= hi_[d] - halo;
    }
    if (!(near_lo[0] || near_hi[0] || near_lo[1] || near_hi[1] || near_lo[2] || near_hi[2]))
      continue;
    keys.clear();
    for (const Offset& o : offsets_) {
      bool needed = true;
      for (int d = 0; d < 3 && needed; ++d)
        needed = o.d[d] == 0 || (o.d[d] < 0 ? near_lo[d] : near_hi[d]);
      if (needed &&
          std::find(keys.begin(), keys.end(), std::pair{o.channel, o.z_wrap}) == keys.end())
        keys.emplace_back(o.channel, o.z_wrap);
    }
    std::sort(keys.begin(), keys.end());
    for (const auto& [c, wrap] : keys) {
      channels_[c].send.push_back(static_cast<std::uint32_t>(i));
      channels_[c].send_shift.push_back(wrap * lz);
    }
  }
  // Record: the id's bits, the z shift, then the store's ghost record.
  const std::size_t rec = 2 + p.ghost_record_size();
  std::vector<int> ranks(channels_.size());
  std::vector<std::vector<double>> out(channels_.size());
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    ranks[c] = channels_[c].rank;
    auto& sb = out[c];
    sb.reserve(channels_[c].send.size() * rec);
    for (std::size_t k = 0; k < channels_[c].send.size(); ++k) {
      const std::uint32_t i = channels_[c].send[k];
      const std::int64_t id = p.record_id(i);
      double id_bits;
      std::memcpy(&id_bits, &id, sizeof id_bits);
      sb.push_back(id_bits);
      sb.push_back(channels_[c].send_shift[k]);
      p.pack_ghost(i, sb);
    }
  }
  const auto in = exchange(comm_, ranks, out, tag_ghost_size, tag_ghost);

  // Deterministic order: sort all arrivals by (id, shift).
  struct Arrival {
    std::int64_t id;
    double shift;
    int channel;
    std::uint32_t index;
  };
  std::vector<Arrival> arrivals;
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    const std::size_t n = in[c].size() / rec;
    channels_[c].recv_slot.assign(n, 0);
    for (std::size_t k = 0; k < n; ++k) {
      std::int64_t id;
      std::memcpy(&id, &in[c][k * rec], sizeof id);
      arrivals.push_back(
          {id, in[c][k * rec + 1], static_cast<int>(c), static_cast<std::uint32_t>(k)});
    }
  }
  std::sort(arrivals.begin(), arrivals.end(), [](const Arrival& a, const Arrival& b) {
    return std::tie(a.id, a.shift) < std::tie(b.id, b.shift);
  });
  ghost_shift_.resize(arrivals.size());
  for (std::size_t g = 0; g < arrivals.size(); ++g) {
    const Arrival& a = arrivals[g];
    p.append_ghost(a.id, &in[a.channel][a.index * rec + 2], a.shift);
    channels_[a.channel].recv_slot[a.index] = static_cast<std::uint32_t>(g);
    ghost_shift_[g] = a.shift;
  }
}

void Decomposition::refresh_ghosts(GrainRecords& p) const {
  const std::size_t rec = p.motion_record_size();
  std::vector<int> ranks(channels_.size());
  std::vector<std::vector<double>> out(channels_.size()), in(channels_.size());
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    ranks[c] = channels_[c].rank;
    out[c].reserve(channels_[c].send.size() * rec);
    for (std::uint32_t i : channels_[c].send)
      p.pack_motion(i, out[c]);
    in[c].resize(channels_[c].recv_slot.size() * rec);
  }
  exchange_known(comm_, ranks, out, in, tag_ghost);
  for (std::size_t c = 0; c < channels_.size(); ++c)
    for (std::size_t k = 0; k < channels_[c].recv_slot.size(); ++k) {
      const std::uint32_t g = channels_[c].recv_slot[k];
      p.unpack_motion(p.owned_count() + g, &in[c][k * rec], ghost_shift_[g]);
    }
}

} // namespace wetpack::parallel
