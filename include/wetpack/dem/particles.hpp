// Grain state owned by one rank: owned grains first, then ghost copies of grains owned by
// neighbouring ranks (or periodic images). All per-grain history lives here so that it can be
// migrated, checkpointed and restarted bit for bit. The store packs and unpacks its own
// records for migration and ghosts (parallel::GrainRecords), so its field list is written
// down here and in particles.cpp only.
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>

#include "wetpack/core/vec3.hpp"
#include "wetpack/geometry/grain_view.hpp"
#include "wetpack/parallel/grain_records.hpp"

namespace wetpack::dem {

/// Tangential-spring history of one contact, stored on the owned grain, keyed by the other
/// grain's global id (so it survives re-sorting, migration and restart).
struct ContactSpring {
  std::int64_t other_id = -1;
  Vec3 spring; ///< accumulated tangential displacement [length]
};

/// An attractive pair interaction held by an owned grain (a capillary bridge to `other_id`):
/// two law parameters the bond law reads (for bridges: volume and contact angle). Both grains
/// of a pair hold it. Kept sorted by other_id; migrates with its grain.
struct GrainBond {
  std::int64_t other_id = -1;
  double a = 0.0, b = 0.0;
};

/// Rolling- and twisting-spring history of one contact (contact_law.hpp), stored like
/// ContactSpring. Only contacts evaluated with rolling or twisting resistance on have one.
struct ContactRoll {
  std::int64_t other_id = -1;
  Vec3 theta;         ///< accumulated relative rolling rotation θ_r [rad]
  double twist = 0.0; ///< accumulated relative twist ψ about the normal [rad]
};

/// Structure-of-arrays grain store. Entries [0, n_owned) are owned; [n_owned, size()) ghosts.
/// Ghost positions may be shifted by ±Lz (periodic images across the z cut); x and y are
/// handled by minimum image. Only owned entries carry meaningful force and spring history.
struct Particles final : parallel::GrainRecords {
  std::vector<std::int64_t> id;                    ///< global grain id, unique across ranks
  std::vector<Vec3> x;                             ///< centre position [length]
  std::vector<Vec3> v;                             ///< velocity [length/time]
  std::vector<Vec3> omega;                         ///< angular velocity [1/time]
  std::vector<Vec3> force;                         ///< total force (owned only) [force]
  std::vector<Vec3> torque;                        ///< total torque (owned only)
  std::vector<double> radius;                      ///< [length]
  std::vector<double> mass;                        ///< [mass]; density 1 unless set otherwise
  std::vector<std::vector<ContactSpring>> springs; ///< per owned grain, sorted by other_id
  std::vector<std::vector<GrainBond>> bonds;       ///< per owned grain, sorted by other_id
  std::vector<std::vector<ContactRoll>> rolls;     ///< per owned grain, sorted by other_id
  /// Per ghost (entry n_owned + g at g): its owner's z before the image shift (the owner's
  /// x.z bit for bit; a shifted z minus the shift need not give it back).
  std::vector<double> ghost_home_z;
  std::size_t n_owned = 0;

  std::size_t size() const { return id.size(); }
  std::size_t n_ghost() const { return id.size() - n_owned; }

  /// Drops all ghost entries (keeps owned ones and their history).
  void clear_ghosts() { resize(n_owned); }

  /// Frees every per-grain array's spare capacity (ghosts appended for a tessellation, or a
  /// tiling's growth by push_back, leave up to twice the owned grains allocated).
  void shrink_to_fit() {
    id.shrink_to_fit();
    x.shrink_to_fit();
    v.shrink_to_fit();
    omega.shrink_to_fit();
    force.shrink_to_fit();
    torque.shrink_to_fit();
    radius.shrink_to_fit();
    mass.shrink_to_fit();
    springs.shrink_to_fit();
    bonds.shrink_to_fit();
    rolls.shrink_to_fit();
    ghost_home_z.shrink_to_fit();
  }

  /// Resizes every per-grain array to n entries (new entries default-initialised).
  void resize(std::size_t n) {
    id.resize(n);
    x.resize(n);
    v.resize(n);
    omega.resize(n);
    force.resize(n);
    torque.resize(n);
    radius.resize(n);
    mass.resize(n);
    springs.resize(n);
    bonds.resize(n);
    rolls.resize(n);
    // Truncated only: a ghost added otherwise than by append_ghost has no recorded home z
    // (view() then gives none and home_z() its x.z), never a made-up one.
    ghost_home_z.resize(std::min(ghost_home_z.size(), n > n_owned ? n - n_owned : 0));
  }

  /// Appends one grain (owned or ghost depending on where the caller is in the array).
  void push_back(std::int64_t gid, const Vec3& pos, const Vec3& vel, const Vec3& w, double r,
                 double m) {
    id.push_back(gid);
    x.push_back(pos);
    v.push_back(vel);
    omega.push_back(w);
    force.push_back({});
    torque.push_back({});
    radius.push_back(r);
    mass.push_back(m);
    springs.emplace_back();
    bonds.emplace_back();
    rolls.emplace_back();
  }

  /// Ids, centres and radii of every entry, for the tessellation. Valid until the next resize.
  geometry::GrainView view() const {
    geometry::GrainView g{id, x, radius, n_owned, {}};
    if (ghost_home_z.size() == n_ghost())
      g.ghost_home_z = ghost_home_z;
    return g;
  }

  /// Entry i's z before any image shift: its owner's x.z (x.z itself for an owned entry, and
  /// for a ghost whose home z is not recorded).
  double home_z(std::size_t i) const {
    return i >= n_owned && i - n_owned < ghost_home_z.size() ? ghost_home_z[i - n_owned] : x[i].z;
  }

  // parallel::GrainRecords: migration record = every field and the spring and rolling
  // history; ghost
  // record = x, v, omega, radius, mass (id beside it); motion record = x, v, omega.
  std::size_t owned_count() const override { return n_owned; }
  std::int64_t record_id(std::size_t i) const override { return id[i]; }
  Vec3 position(std::size_t i) const override { return x[i]; }
  void set_position(std::size_t i, const Vec3& pos) override { x[i] = pos; }
  void drop_ghosts() override { clear_ghosts(); }
  void pack_owned(std::size_t i, std::vector<char>& out) const override;
  void remove_owned(std::span<const char> leaving) override;
  void unpack_owned(std::span<const char> bytes) override;
  void sort_owned_by_id() override;
  std::size_t ghost_record_size() const override { return 11; }
  void pack_ghost(std::size_t i, std::vector<double>& out) const override;
  void append_ghost(std::int64_t gid, const double* record, double z_shift) override;
  std::size_t motion_record_size() const override { return 9; }
  void pack_motion(std::size_t i, std::vector<double>& out) const override;
  void unpack_motion(std::size_t i, const double* record, double z_shift) override;
};

} // namespace wetpack::dem
