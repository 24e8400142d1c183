// Domain decomposition of the periodic box over a Cartesian grid of ranks, with ghost halos.
//
// The ranks form a px × py × pz grid (rank = (cz · py + cy) · px + cx); rank (cx, cy, cz)
// owns the grains whose wrapped centre lies in [cx Lx/px, (cx+1) Lx/px) × … × [cz Lz/pz, …).
// Ghosts are copies of the grains within `halo` of a subdomain face, edge or corner, received
// from the up to 26 neighbouring ranks in one message per distinct neighbour.
//
// The two kinds of direction differ as in the slab decomposition this replaces: x and y are
// periodic by minimum image (a ghost keeps its owner's wrapped x and y, so a pair's displacement
// is computed exactly as in a serial run), z is not: across the periodic cut a ghost's z is
// shifted by ±Lz, so a rank sees a contiguous column [z_lo − halo, z_hi + halo). Along x or y
// only a split direction (px > 1) exchanges ghosts; along z a single rank is its own neighbour
// (its ghosts are its own periodic images). A grain goes at most once to each (neighbour,
// z shift), so two offsets reaching the same rank (px = 2) send one copy. Ghost entries are
// stored sorted by (id, shift), so their order depends neither on the partition nor on
// message timing, and the DEM's pair sums run in the same order at every rank count.
#pragma once
#include <mpi.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "wetpack/core/vec3.hpp"
#include "wetpack/geometry/box.hpp"
#include "wetpack/geometry/tessellation.hpp"
#include "wetpack/parallel/grain_records.hpp"

namespace wetpack::parallel {

/// Ranks along x, y, z. All zeros: chosen by choose_grid.
struct RankGrid {
  std::array<int, 3> n{0, 0, 0};
  int count() const { return n[0] * n[1] * n[2]; }
  bool automatic() const { return n[0] == 0 && n[1] == 0 && n[2] == 0; }
  std::string str() const; ///< "px x py x pz"
};

/// Why `grid` cannot decompose `box` with ghost width `halo`, or "" when it can. A split
/// direction needs subdomains at least `halo` wide, and a window of subdomain plus two halos
/// no longer than the box (else a grain would be needed twice on one side); z needs Lz/pz ≥
/// halo (as the slabs did).
std::string grid_problem(const RankGrid& grid, const geometry::Box& box, double halo);

/// Every grid of `size` ranks that grid_problem accepts, by px then py.
std::vector<RankGrid> valid_grids(int size, const geometry::Box& box, double halo);

/// The grid of `size` ranks with the smallest ghost volume (faces exchanged: z always, x and y
/// when split), among those grid_problem accepts; ties go to more ranks along z, then along y.
/// Throws InputError when none fits (naming the largest rank count that would).
RankGrid choose_grid(int size, const geometry::Box& box, double halo);

/// Cartesian partition of a periodic box over the ranks of `comm`. Not copyable (holds send
/// lists). Moves grains of any store that implements GrainRecords (dem::Particles).
class Decomposition {
public:
  /// `comm` is not duplicated and must outlive the object. `halo` [length] is the default ghost
  /// width of build_ghosts. `grid` automatic: choose_grid. Throws wetpack::InputError on every
  /// rank when the grid does not multiply to the rank count or grid_problem objects.
  Decomposition(MPI_Comm comm, const geometry::Box& box, double halo, RankGrid grid = {});
  Decomposition(const Decomposition&) = delete;
  Decomposition& operator=(const Decomposition&) = delete;

  MPI_Comm comm() const { return comm_; }
  int rank() const { return rank_; }
  int size() const { return size_; }
  const RankGrid& grid() const { return grid_; }
  const geometry::Box& box() const { return box_; }
  double halo() const { return halo_; }
  Vec3 lo() const { return lo_; } ///< lower corner of the owned box [length]
  Vec3 hi() const { return hi_; } ///< upper corner (exclusive) [length]
  double z_lo() const { return lo_.z; }
  double z_hi() const { return hi_.z; }
  /// The widest ghost halo build_ghosts accepts for this grid and box [length].
  double max_halo() const;
  /// The narrowest subdomain width along a direction that exchanges ghosts [length].
  double min_width() const;
  /// The owned box with ghost width `halo` (the constructor's by default), for tessellate.
  geometry::Subdomain subdomain(double halo) const;
  geometry::Subdomain subdomain() const { return subdomain(halo_); }

  /// Changes the box (a stress-controlled box): subdomain faces (fixed fractions of the box)
  /// and periodic shifts follow it; existing ghosts are stale until the next build_ghosts, and
  /// owned grains may have to migrate. RunError on every rank when a subdomain becomes thinner
  /// than the halo. Collective in effect: call it on every rank with the same box.
  void set_box(const geometry::Box& box);

  /// Rank owning a (possibly unwrapped) position [length].
  int owner_of(const Vec3& x) const;

  /// Wraps owned positions into the box and sends every owned grain (with its spring history)
  /// whose centre left the subdomain to its owner; drops ghosts first. Grains can only move to
  /// a neighbouring subdomain (throws wetpack::RunError otherwise). Owned grains come out
  /// sorted by id. Collective.
  void migrate(GrainRecords& p) const;

  /// Wraps owned positions into the box and drops ghosts, but moves no grain: each stays with
  /// its rank even when its centre has left the subdomain (by less than the halo's slack), so
  /// ownership does not depend on when neighbour lists are rebuilt. build_ghosts still sends
  /// every grain to each rank whose halo it lies in. For the coupled mechanics between two
  /// tessellations (the flow's cells are the owned grains). Local.
  void keep_owned(GrainRecords& p) const;

  /// Largest distance by which an owned centre lies outside this rank's subdomain, along any
  /// direction that exchanges ghosts (nearest periodic image; 0 when all are inside) [length].
  /// After keep_owned, build_ghosts needs the halo widened by its maximum over the ranks.
  /// Local.
  double outside_distance(const GrainRecords& p) const;

  /// migrate() without the neighbour limit: every owned grain goes to the owner of its centre,
  /// however far (one all-to-all; for set-up steps such as tiling, not for every step).
  /// Owned grains come out sorted by id. Collective.
  void redistribute(GrainRecords& p) const;

  /// Replaces the ghosts by copies of the grains within `halo` [length] of this rank's
  /// subdomain (halo ≤ subdomain width along every exchanging direction, else InputError) and
  /// records the send lists used by refresh_ghosts. Owned positions should be wrapped (call
  /// migrate first). Collective.
  void build_ghosts(GrainRecords& p, double halo);
  /// build_ghosts with the halo given at construction.
  void build_ghosts(GrainRecords& p) { build_ghosts(p, halo_); }

  /// Re-sends x, v and omega of the grains recorded by the last build_ghosts (z shift
  /// re-applied). The owned set must not have changed since. Collective.
  void refresh_ghosts(GrainRecords& p) const;

  /// z shift [length] applied to each ghost (0 or ±Lz), in ghost order (index − n_owned).
  const std::vector<double>& ghost_shift() const { return ghost_shift_; }

  /// Distinct ranks other than this one that ghosts or migrating grains travel to (sorted).
  const std::vector<int>& peers() const { return peers_; }

private:
  /// Ghost traffic with one neighbouring rank (possibly this one, along an unsplit z).
  struct Channel {
    int rank = 0;
    std::vector<std::uint32_t> send;      ///< owned indices sent, in send order
    std::vector<double> send_shift;       ///< z shift the receiver applies to each [length]
    std::vector<std::uint32_t> recv_slot; ///< ghost slot (index − n_owned) of each receive
  };
  /// A neighbour offset in the rank grid, where it leads, and the z shift a grain sent that
  /// way takes at the receiver (-1, 0, +1 times Lz).
  struct Offset {
    int d[3];
    int channel; ///< index into channels_
    int z_wrap;
  };

  void place();       ///< subdomain corners, offsets and channels from rank_, grid_ and box_
  void set_corners(); ///< lo_, hi_ from coords_, grid_ and box_
  /// Coordinate d of a position at its periodic image nearest the subdomain (unchanged inside).
  double near_coordinate(int d, double u) const;
  std::array<int, 3> coords_of(int rank) const;
  int rank_at(std::array<int, 3> c) const;

  MPI_Comm comm_; // not owned
  geometry::Box box_;
  double halo_ = 0.0;
  int rank_ = 0, size_ = 1;
  RankGrid grid_;
  std::array<int, 3> coords_{0, 0, 0};
  Vec3 lo_, hi_;
  std::vector<Offset> offsets_;
  std::vector<Channel> channels_; ///< one per distinct ghost neighbour, by rank
  std::vector<int> peers_;
  std::vector<double> ghost_shift_;
};

} // namespace wetpack::parallel
