// Slab domain decomposition along z (the vertical, MODEL.md §1) with ghost halos.
//
// Rank k of P owns grains whose wrapped centre z lies in [k Lz/P, (k+1) Lz/P). Ghosts are
// copies of grains within `halo` of a slab face, received from the ranks below and above
// (k ± 1 mod P). Across the periodic cut the copy's z is shifted by ±Lz, so a rank sees a
// contiguous column [z_lo − halo, z_hi + halo) and x, y are handled by minimum image. At
// P = 1 the rank is its own neighbour (its ghosts are its own periodic images); at P = 2
// both neighbours are the same rank with different shifts. Ghost entries are stored sorted
// by (id, shift) so that their order does not depend on the partition or on message timing.
#pragma once
#include <mpi.h>

#include <cstdint>
#include <vector>

#include "wetpack/geometry/box.hpp"
#include "wetpack/parallel/grain_records.hpp"

namespace wetpack::parallel {

/// Slab partition of a periodic box over the ranks of `comm`. Not copyable (holds send lists).
/// Moves grains of any store that implements GrainRecords (dem::Particles).
class SlabDecomposition {
public:
  /// `comm` is not duplicated and must outlive the object. Throws wetpack::InputError on every
  /// rank when Lz/P < halo ("subdomain thickness ... is thinner than the halo ...").
  /// `halo` [length] is the default ghost width of build_ghosts.
  SlabDecomposition(MPI_Comm comm, const geometry::Box& box, double halo);
  SlabDecomposition(const SlabDecomposition&) = delete;
  SlabDecomposition& operator=(const SlabDecomposition&) = delete;

  MPI_Comm comm() const { return comm_; }
  int rank() const { return rank_; }
  int size() const { return size_; }
  const geometry::Box& box() const { return box_; }
  double halo() const { return halo_; }
  double z_lo() const { return z_lo_; } ///< lower slab face [length]
  double z_hi() const { return z_hi_; } ///< upper slab face (exclusive) [length]
  int rank_below() const { return (rank_ + size_ - 1) % size_; }
  int rank_above() const { return (rank_ + 1) % size_; }

  /// Changes the box (a stress-controlled box): slab faces and periodic shifts follow it;
  /// existing ghosts are stale until the next build_ghosts, and owned grains may have to
  /// migrate. RunError on every rank when a slab becomes thinner than the halo. Collective
  /// in effect: call it on every rank with the same box.
  void set_box(const geometry::Box& box);

  /// Rank owning a (possibly unwrapped) height z [length].
  int owner_of(double z) const;

  /// Wraps owned positions into the box and sends every owned grain (with its spring history)
  /// whose z left the slab to its owner; drops ghosts first. Grains can only move to a
  /// neighbouring slab (throws wetpack::RunError otherwise). Owned grains come out sorted by
  /// id. Collective.
  void migrate(GrainRecords& p) const;

  /// migrate() without the neighbour limit: every owned grain goes to the owner of its z,
  /// however far (one all-to-all; for set-up steps such as tiling, not for every step).
  /// Owned grains come out sorted by id. Collective.
  void redistribute(GrainRecords& p) const;

  /// Replaces the ghosts by copies of the grains within `halo` [length] of this rank's slab
  /// faces (halo ≤ slab thickness, else InputError) and records the send lists used by
  /// refresh_ghosts. Owned positions should be wrapped (call migrate first). Collective.
  void build_ghosts(GrainRecords& p, double halo);
  /// build_ghosts with the halo given at construction.
  void build_ghosts(GrainRecords& p) { build_ghosts(p, halo_); }

  /// Re-sends x, v and omega of the grains recorded by the last build_ghosts (z shift
  /// re-applied). The owned set must not have changed since. Collective.
  void refresh_ghosts(GrainRecords& p) const;

  /// z shift [length] applied to each ghost (0 or ±Lz), in ghost order (index − n_owned).
  const std::vector<double>& ghost_shift() const { return ghost_shift_; }

private:
  /// One direction of the halo exchange: grains sent to `send_to`, ghosts from `recv_from`.
  struct Channel {
    int send_to = 0;
    int recv_from = 0;
    int tag = 0;
    double recv_shift = 0.0;              ///< z shift applied to what arrives [length]
    std::vector<std::uint32_t> send;      ///< owned indices sent, in send order
    std::vector<std::uint32_t> recv_slot; ///< ghost slot (index − n_owned) of each receive
  };

  MPI_Comm comm_; // not owned
  geometry::Box box_;
  double halo_ = 0.0;
  int rank_ = 0, size_ = 1;
  double z_lo_ = 0.0, z_hi_ = 0.0;
  Channel down_, up_; ///< down_ sends to rank_below(), up_ sends to rank_above()
  std::vector<double> ghost_shift_;
};

} // namespace wetpack::parallel
