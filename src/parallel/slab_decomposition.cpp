// Slab decomposition: ownership, migration with spring history, ghost halos.
#include "wetpack/parallel/slab_decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <sstream>
#include <tuple>

#include "wetpack/core/error.hpp"

namespace wetpack::parallel {

namespace {

constexpr int tag_down = 7101;  // messages travelling to the rank below
constexpr int tag_up = 7102;    // messages travelling to the rank above
constexpr int tag_migrate_size = 7103;
constexpr int tag_migrate = 7104;

/// Byte buffer with typed append/read (trivially copyable values only).
struct Buffer {
  std::vector<char> bytes;
  std::size_t pos = 0;
  template <class T> void put(const T& v) {
    const std::size_t n = bytes.size();
    bytes.resize(n + sizeof(T));
    std::memcpy(bytes.data() + n, &v, sizeof(T));
  }
  template <class T> T get() {
    T v;
    std::memcpy(&v, bytes.data() + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
};

/// Applies a permutation (new[k] = old[perm[k]]) to entries [first, first + perm.size()).
template <class T>
void permute(std::vector<T>& a, const std::vector<std::size_t>& perm, std::size_t first) {
  std::vector<T> tmp(perm.size());
  for (std::size_t k = 0; k < perm.size(); ++k) tmp[k] = std::move(a[first + perm[k]]);
  for (std::size_t k = 0; k < perm.size(); ++k) a[first + k] = std::move(tmp[k]);
}

void permute_all(dem::Particles& p, const std::vector<std::size_t>& perm, std::size_t first) {
  permute(p.id, perm, first); permute(p.x, perm, first); permute(p.v, perm, first);
  permute(p.omega, perm, first); permute(p.force, perm, first); permute(p.torque, perm, first);
  permute(p.radius, perm, first); permute(p.mass, perm, first);
  permute(p.springs, perm, first);
}

}  // namespace

SlabDecomposition::SlabDecomposition(MPI_Comm comm, const geometry::Box& box, double halo)
    : comm_(comm), box_(box), halo_(halo) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  const double lz = box_.length.z;
  const double thickness = lz / size_;
  if (!(halo >= 0.0)) throw InputError("ghost halo width must be non-negative");
  if (thickness < halo) {
    std::ostringstream msg;
    if (size_ == 1 || lz < halo)
      // Not a matter of ranks: the box is lower than the ghost halo of its largest grain.
      msg << "box height " << lz << " is below the ghost halo " << halo
          << " (-tess_halo times the largest grain diameter): the largest grain is too large "
             "for this box; use a taller box or smaller grains";
    else
      msg << "subdomain thickness " << thickness << " is thinner than the halo " << halo
          << ": use fewer ranks than " << size_ << " (at most "
          << std::max(1, static_cast<int>(std::floor(lz / halo))) << " for a box of height " << lz
          << ")";
    throw InputError(msg.str());
  }
  z_lo_ = lz * rank_ / size_;
  z_hi_ = lz * (rank_ + 1) / size_;
  down_.send_to = rank_below();
  down_.recv_from = rank_above();
  down_.tag = tag_down;
  down_.recv_shift = rank_ == size_ - 1 ? lz : 0.0;  // bottom grains of rank 0 appear on top
  up_.send_to = rank_above();
  up_.recv_from = rank_below();
  up_.tag = tag_up;
  up_.recv_shift = rank_ == 0 ? -lz : 0.0;
}

int SlabDecomposition::owner_of(double z) const {
  const double lz = box_.length.z;
  z -= lz * std::floor(z / lz);
  const int k = static_cast<int>(std::floor(z * size_ / lz));
  return std::clamp(k, 0, size_ - 1);
}

void SlabDecomposition::migrate(dem::Particles& p) const {
  p.clear_ghosts();
  for (std::size_t i = 0; i < p.n_owned; ++i) p.x[i] = box_.wrap(p.x[i]);

  // Peers: distinct neighbours other than this rank (none at P = 1, one at P = 2).
  std::vector<int> peers;
  for (int q : {rank_below(), rank_above()})
    if (q != rank_ && std::find(peers.begin(), peers.end(), q) == peers.end()) peers.push_back(q);

  std::vector<Buffer> out(peers.size());
  std::vector<std::uint64_t> n_out(peers.size(), 0);
  std::vector<char> leaving(p.n_owned, 0);
  bool far = false;
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const int o = owner_of(p.x[i].z);
    if (o == rank_) continue;
    const auto it = std::find(peers.begin(), peers.end(), o);
    if (it == peers.end()) { far = true; continue; }
    Buffer& b = out[it - peers.begin()];
    b.put(p.id[i]); b.put(p.x[i]); b.put(p.v[i]); b.put(p.omega[i]); b.put(p.force[i]);
    b.put(p.torque[i]); b.put(p.radius[i]); b.put(p.mass[i]);
    b.put(static_cast<std::uint64_t>(p.springs[i].size()));
    for (const auto& s : p.springs[i]) b.put(s);
    ++n_out[it - peers.begin()];
    leaving[i] = 1;
  }
  int far_any = far ? 1 : 0, far_global = 0;
  MPI_Allreduce(&far_any, &far_global, 1, MPI_INT, MPI_MAX, comm_);
  if (far_global)
    throw RunError("a grain moved further than one slab between two neighbour-list rebuilds");

  // Exchange buffer sizes, then the records.
  std::vector<std::uint64_t> send_size(peers.size()), recv_size(peers.size(), 0);
  std::vector<MPI_Request> req;
  for (std::size_t k = 0; k < peers.size(); ++k) {
    send_size[k] = out[k].bytes.size();
    req.emplace_back();
    MPI_Irecv(&recv_size[k], 1, MPI_UINT64_T, peers[k], tag_migrate_size, comm_, &req.back());
    req.emplace_back();
    MPI_Isend(&send_size[k], 1, MPI_UINT64_T, peers[k], tag_migrate_size, comm_, &req.back());
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
  req.clear();
  std::vector<Buffer> in(peers.size());
  for (std::size_t k = 0; k < peers.size(); ++k) {
    in[k].bytes.resize(recv_size[k]);
    req.emplace_back();
    MPI_Irecv(in[k].bytes.data(), static_cast<int>(recv_size[k]), MPI_BYTE, peers[k], tag_migrate,
              comm_, &req.back());
    req.emplace_back();
    MPI_Isend(out[k].bytes.data(), static_cast<int>(send_size[k]), MPI_BYTE, peers[k],
              tag_migrate, comm_, &req.back());
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);

  // Compact the staying grains, append the arrivals.
  std::size_t kept = 0;
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    if (leaving[i]) continue;
    if (kept != i) {
      p.id[kept] = p.id[i]; p.x[kept] = p.x[i]; p.v[kept] = p.v[i]; p.omega[kept] = p.omega[i];
      p.force[kept] = p.force[i]; p.torque[kept] = p.torque[i]; p.radius[kept] = p.radius[i];
      p.mass[kept] = p.mass[i]; p.springs[kept] = std::move(p.springs[i]);
    }
    ++kept;
  }
  p.resize(kept);
  for (auto& b : in) {
    while (b.pos < b.bytes.size()) {
      const std::size_t i = p.size();
      p.resize(i + 1);
      p.id[i] = b.get<std::int64_t>(); p.x[i] = b.get<Vec3>(); p.v[i] = b.get<Vec3>();
      p.omega[i] = b.get<Vec3>(); p.force[i] = b.get<Vec3>(); p.torque[i] = b.get<Vec3>();
      p.radius[i] = b.get<double>(); p.mass[i] = b.get<double>();
      p.springs[i].resize(b.get<std::uint64_t>());
      for (auto& s : p.springs[i]) s = b.get<dem::ContactSpring>();
    }
  }
  p.n_owned = p.size();

  // Canonical order: owned grains sorted by id.
  std::vector<std::size_t> perm(p.n_owned);
  std::iota(perm.begin(), perm.end(), 0);
  if (!std::is_sorted(perm.begin(), perm.end(),
                      [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; })) {
    std::sort(perm.begin(), perm.end(),
              [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
    permute_all(p, perm, 0);
  }
}

void SlabDecomposition::build_ghosts(dem::Particles& p, double halo) {
  const double thickness = z_hi_ - z_lo_;
  if (!(halo >= 0.0) || halo > thickness) {
    std::ostringstream msg;
    msg << "ghost halo " << halo << " is wider than the subdomain thickness " << thickness
        << ": use fewer ranks than " << size_;
    throw InputError(msg.str());
  }
  p.clear_ghosts();
  down_.send.clear();
  up_.send.clear();
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    if (p.x[i].z < z_lo_ + halo) down_.send.push_back(static_cast<std::uint32_t>(i));
    if (p.x[i].z >= z_hi_ - halo) up_.send.push_back(static_cast<std::uint32_t>(i));
  }
  // Record: id, x, v, omega, radius, mass.
  constexpr int rec = 1 + 9 + 2;
  Channel* ch[2] = {&down_, &up_};
  std::vector<double> sendbuf[2], recvbuf[2];
  std::uint64_t n_send[2], n_recv[2] = {0, 0};
  std::vector<MPI_Request> req;
  for (int c = 0; c < 2; ++c) {
    n_send[c] = ch[c]->send.size();
    req.emplace_back();
    MPI_Irecv(&n_recv[c], 1, MPI_UINT64_T, ch[c]->recv_from, ch[c]->tag, comm_, &req.back());
    req.emplace_back();
    MPI_Isend(&n_send[c], 1, MPI_UINT64_T, ch[c]->send_to, ch[c]->tag, comm_, &req.back());
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
  req.clear();
  for (int c = 0; c < 2; ++c) {
    auto& sb = sendbuf[c];
    for (std::uint32_t i : ch[c]->send) {
      double id_bits;
      std::memcpy(&id_bits, &p.id[i], sizeof id_bits);
      sb.insert(sb.end(), {id_bits, p.x[i].x, p.x[i].y, p.x[i].z, p.v[i].x, p.v[i].y, p.v[i].z,
                           p.omega[i].x, p.omega[i].y, p.omega[i].z, p.radius[i], p.mass[i]});
    }
    recvbuf[c].resize(n_recv[c] * rec);
    req.emplace_back();
    MPI_Irecv(recvbuf[c].data(), static_cast<int>(recvbuf[c].size()), MPI_DOUBLE,
              ch[c]->recv_from, ch[c]->tag, comm_, &req.back());
    req.emplace_back();
    MPI_Isend(sb.data(), static_cast<int>(sb.size()), MPI_DOUBLE, ch[c]->send_to, ch[c]->tag,
              comm_, &req.back());
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);

  // Deterministic order: sort all arrivals by (id, shift).
  struct Arrival {
    std::int64_t id;
    double shift;
    int channel;
    std::uint32_t index;
  };
  std::vector<Arrival> arrivals;
  arrivals.reserve(n_recv[0] + n_recv[1]);
  for (int c = 0; c < 2; ++c)
    for (std::uint32_t k = 0; k < n_recv[c]; ++k) {
      std::int64_t id;
      std::memcpy(&id, &recvbuf[c][k * rec], sizeof id);
      arrivals.push_back({id, ch[c]->recv_shift, c, k});
    }
  std::sort(arrivals.begin(), arrivals.end(), [](const Arrival& a, const Arrival& b) {
    return std::tie(a.id, a.shift) < std::tie(b.id, b.shift);
  });
  for (int c = 0; c < 2; ++c) ch[c]->recv_slot.assign(n_recv[c], 0);
  ghost_shift_.resize(arrivals.size());
  for (std::size_t g = 0; g < arrivals.size(); ++g) {
    const Arrival& a = arrivals[g];
    const double* r = &recvbuf[a.channel][a.index * rec];
    const Vec3 x{r[1], r[2], r[3] + a.shift};
    p.push_back(a.id, x, {r[4], r[5], r[6]}, {r[7], r[8], r[9]}, r[10], r[11]);
    ch[a.channel]->recv_slot[a.index] = static_cast<std::uint32_t>(g);
    ghost_shift_[g] = a.shift;
  }
}

void SlabDecomposition::refresh_ghosts(dem::Particles& p) const {
  constexpr int rec = 9;
  const Channel* ch[2] = {&down_, &up_};
  std::vector<double> sendbuf[2], recvbuf[2];
  std::vector<MPI_Request> req;
  for (int c = 0; c < 2; ++c) {
    auto& sb = sendbuf[c];
    sb.reserve(ch[c]->send.size() * rec);
    for (std::uint32_t i : ch[c]->send)
      sb.insert(sb.end(), {p.x[i].x, p.x[i].y, p.x[i].z, p.v[i].x, p.v[i].y, p.v[i].z,
                           p.omega[i].x, p.omega[i].y, p.omega[i].z});
    recvbuf[c].resize(ch[c]->recv_slot.size() * rec);
    req.emplace_back();
    MPI_Irecv(recvbuf[c].data(), static_cast<int>(recvbuf[c].size()), MPI_DOUBLE,
              ch[c]->recv_from, ch[c]->tag, comm_, &req.back());
    req.emplace_back();
    MPI_Isend(sb.data(), static_cast<int>(sb.size()), MPI_DOUBLE, ch[c]->send_to, ch[c]->tag,
              comm_, &req.back());
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
  for (int c = 0; c < 2; ++c)
    for (std::size_t k = 0; k < ch[c]->recv_slot.size(); ++k) {
      const std::size_t g = p.n_owned + ch[c]->recv_slot[k];
      const double* r = &recvbuf[c][k * rec];
      p.x[g] = {r[0], r[1], r[2] + ch[c]->recv_shift};
      p.v[g] = {r[3], r[4], r[5]};
      p.omega[g] = {r[6], r[7], r[8]};
    }
}

}  // namespace wetpack::parallel
