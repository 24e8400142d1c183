// Slab decomposition: ownership, migration with spring history, ghost halos. The records
// themselves are packed by the grain store (GrainRecords); this file only moves them.
#include "wetpack/parallel/slab_decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <tuple>

#include "wetpack/core/error.hpp"

namespace wetpack::parallel {

namespace {

constexpr int tag_down = 7101; // messages travelling to the rank below
constexpr int tag_up = 7102;   // messages travelling to the rank above
constexpr int tag_migrate_size = 7103;
constexpr int tag_migrate = 7104;

} // namespace

SlabDecomposition::SlabDecomposition(MPI_Comm comm, const geometry::Box& box, double halo)
    : comm_(comm), box_(box), halo_(halo) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  const double lz = box_.length.z;
  const double thickness = lz / size_;
  if (!(halo >= 0.0))
    throw InputError("ghost halo width must be non-negative");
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
  down_.recv_shift = rank_ == size_ - 1 ? lz : 0.0; // bottom grains of rank 0 appear on top
  up_.send_to = rank_above();
  up_.recv_from = rank_below();
  up_.tag = tag_up;
  up_.recv_shift = rank_ == 0 ? -lz : 0.0;
}

void SlabDecomposition::set_box(const geometry::Box& box) {
  const double lz = box.length.z;
  if (lz / size_ < halo_)
    throw RunError("the box shrank to a height of " + std::to_string(lz) +
                   ": its slabs are thinner than the ghost halo " + std::to_string(halo_));
  box_ = box;
  z_lo_ = lz * rank_ / size_;
  z_hi_ = lz * (rank_ + 1) / size_;
  down_.recv_shift = rank_ == size_ - 1 ? lz : 0.0;
  up_.recv_shift = rank_ == 0 ? -lz : 0.0;
}

int SlabDecomposition::owner_of(double z) const {
  const double lz = box_.length.z;
  z -= lz * std::floor(z / lz);
  const int k = static_cast<int>(std::floor(z * size_ / lz));
  return std::clamp(k, 0, size_ - 1);
}

void SlabDecomposition::migrate(GrainRecords& p) const {
  p.drop_ghosts();
  const std::size_t n_owned = p.owned_count();
  for (std::size_t i = 0; i < n_owned; ++i)
    p.set_position(i, box_.wrap(p.position(i)));

  // Peers: distinct neighbours other than this rank (none at P = 1, one at P = 2).
  std::vector<int> peers;
  for (int q : {rank_below(), rank_above()})
    if (q != rank_ && std::find(peers.begin(), peers.end(), q) == peers.end())
      peers.push_back(q);

  std::vector<std::vector<char>> out(peers.size());
  std::vector<char> leaving(n_owned, 0);
  bool far = false;
  for (std::size_t i = 0; i < n_owned; ++i) {
    const int o = owner_of(p.position(i).z);
    if (o == rank_)
      continue;
    const auto it = std::find(peers.begin(), peers.end(), o);
    if (it == peers.end()) {
      far = true;
      continue;
    }
    p.pack_owned(i, out[it - peers.begin()]);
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
    send_size[k] = out[k].size();
    req.emplace_back();
    MPI_Irecv(&recv_size[k], 1, MPI_UINT64_T, peers[k], tag_migrate_size, comm_, &req.back());
    req.emplace_back();
    MPI_Isend(&send_size[k], 1, MPI_UINT64_T, peers[k], tag_migrate_size, comm_, &req.back());
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
  req.clear();
  std::vector<std::vector<char>> in(peers.size());
  for (std::size_t k = 0; k < peers.size(); ++k) {
    in[k].resize(recv_size[k]);
    req.emplace_back();
    MPI_Irecv(in[k].data(), static_cast<int>(recv_size[k]), MPI_BYTE, peers[k], tag_migrate, comm_,
              &req.back());
    req.emplace_back();
    MPI_Isend(out[k].data(), static_cast<int>(send_size[k]), MPI_BYTE, peers[k], tag_migrate, comm_,
              &req.back());
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);

  // Compact the staying grains, append the arrivals, restore the canonical order (by id).
  p.remove_owned(leaving);
  for (const auto& b : in)
    p.unpack_owned(b);
  p.sort_owned_by_id();
}

void SlabDecomposition::redistribute(GrainRecords& p) const {
  p.drop_ghosts();
  const std::size_t n_owned = p.owned_count();
  for (std::size_t i = 0; i < n_owned; ++i)
    p.set_position(i, box_.wrap(p.position(i)));
  std::vector<std::vector<char>> out(static_cast<std::size_t>(size_));
  std::vector<char> leaving(n_owned, 0);
  for (std::size_t i = 0; i < n_owned; ++i) {
    const int o = owner_of(p.position(i).z);
    if (o == rank_)
      continue;
    p.pack_owned(i, out[static_cast<std::size_t>(o)]);
    leaving[i] = 1;
  }
  std::vector<int> send_count(size_), recv_count(size_), send_displ(size_, 0), recv_displ(size_, 0);
  for (int q = 0; q < size_; ++q)
    send_count[q] = static_cast<int>(out[q].size());
  MPI_Alltoall(send_count.data(), 1, MPI_INT, recv_count.data(), 1, MPI_INT, comm_);
  std::vector<char> send, recv;
  for (int q = 0; q < size_; ++q) {
    send_displ[q] = static_cast<int>(send.size());
    send.insert(send.end(), out[q].begin(), out[q].end());
  }
  int total = 0;
  for (int q = 0; q < size_; ++q) {
    recv_displ[q] = total;
    total += recv_count[q];
  }
  recv.resize(static_cast<std::size_t>(total));
  MPI_Alltoallv(send.data(), send_count.data(), send_displ.data(), MPI_BYTE, recv.data(),
                recv_count.data(), recv_displ.data(), MPI_BYTE, comm_);
  p.remove_owned(leaving);
  for (int q = 0; q < size_; ++q)
    p.unpack_owned(std::span<const char>(recv.data() + recv_displ[q],
                                         static_cast<std::size_t>(recv_count[q])));
  p.sort_owned_by_id();
}

void SlabDecomposition::build_ghosts(GrainRecords& p, double halo) {
  const double thickness = z_hi_ - z_lo_;
  if (!(halo >= 0.0) || halo > thickness) {
    std::ostringstream msg;
    msg << "ghost halo " << halo << " is wider than the subdomain thickness " << thickness
        << ": use fewer ranks than " << size_;
    throw InputError(msg.str());
  }
  p.drop_ghosts();
  down_.send.clear();
  up_.send.clear();
  for (std::size_t i = 0; i < p.owned_count(); ++i) {
    const double z = p.position(i).z;
    if (z < z_lo_ + halo)
      down_.send.push_back(static_cast<std::uint32_t>(i));
    if (z >= z_hi_ - halo)
      up_.send.push_back(static_cast<std::uint32_t>(i));
  }
  // Record: the id's bits, then the store's ghost record.
  const std::size_t rec = 1 + p.ghost_record_size();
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
    sb.reserve(ch[c]->send.size() * rec);
    for (std::uint32_t i : ch[c]->send) {
      const std::int64_t id = p.record_id(i);
      double id_bits;
      std::memcpy(&id_bits, &id, sizeof id_bits);
      sb.push_back(id_bits);
      p.pack_ghost(i, sb);
    }
    recvbuf[c].resize(n_recv[c] * rec);
    req.emplace_back();
    MPI_Irecv(recvbuf[c].data(), static_cast<int>(recvbuf[c].size()), MPI_DOUBLE, ch[c]->recv_from,
              ch[c]->tag, comm_, &req.back());
    req.emplace_back();
    MPI_Isend(sb.data(), static_cast<int>(sb.size()), MPI_DOUBLE, ch[c]->send_to, ch[c]->tag, comm_,
              &req.back());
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
  for (int c = 0; c < 2; ++c)
    ch[c]->recv_slot.assign(n_recv[c], 0);
  ghost_shift_.resize(arrivals.size());
  for (std::size_t g = 0; g < arrivals.size(); ++g) {
    const Arrival& a = arrivals[g];
    p.append_ghost(a.id, &recvbuf[a.channel][a.index * rec + 1], a.shift);
    ch[a.channel]->recv_slot[a.index] = static_cast<std::uint32_t>(g);
    ghost_shift_[g] = a.shift;
  }
}

void SlabDecomposition::refresh_ghosts(GrainRecords& p) const {
  const std::size_t rec = p.motion_record_size();
  const Channel* ch[2] = {&down_, &up_};
  std::vector<double> sendbuf[2], recvbuf[2];
  std::vector<MPI_Request> req;
  for (int c = 0; c < 2; ++c) {
    auto& sb = sendbuf[c];
    sb.reserve(ch[c]->send.size() * rec);
    for (std::uint32_t i : ch[c]->send)
      p.pack_motion(i, sb);
    recvbuf[c].resize(ch[c]->recv_slot.size() * rec);
    req.emplace_back();
    MPI_Irecv(recvbuf[c].data(), static_cast<int>(recvbuf[c].size()), MPI_DOUBLE, ch[c]->recv_from,
              ch[c]->tag, comm_, &req.back());
    req.emplace_back();
    MPI_Isend(sb.data(), static_cast<int>(sb.size()), MPI_DOUBLE, ch[c]->send_to, ch[c]->tag, comm_,
              &req.back());
  }
  MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
  for (int c = 0; c < 2; ++c)
    for (std::size_t k = 0; k < ch[c]->recv_slot.size(); ++k)
      p.unpack_motion(p.owned_count() + ch[c]->recv_slot[k], &recvbuf[c][k * rec],
                      ch[c]->recv_shift);
}

} // namespace wetpack::parallel
