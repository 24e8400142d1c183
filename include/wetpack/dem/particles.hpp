// Grain state owned by one rank: owned grains first, then ghost copies of grains owned by
// neighbouring ranks (or periodic images). All per-grain history lives here so that it can be
// migrated, checkpointed and restarted bit for bit.
#pragma once
#include <cstdint>
#include <vector>

#include "wetpack/core/vec3.hpp"

namespace wetpack::dem {

/// Tangential-spring history of one contact, stored on the owned grain, keyed by the other
/// grain's global id (so it survives re-sorting, migration and restart).
struct ContactSpring {
  std::int64_t other_id = -1;
  Vec3 spring;  ///< accumulated tangential displacement [length]
};

/// Structure-of-arrays grain store. Entries [0, n_owned) are owned; [n_owned, size()) ghosts.
/// Ghost positions may be shifted by ±Lz (periodic images across the z cut); x and y are
/// handled by minimum image. Only owned entries carry meaningful force and spring history.
struct Particles {
  std::vector<std::int64_t> id;       ///< global grain id, unique across ranks
  std::vector<Vec3> x;                ///< centre position [length]
  std::vector<Vec3> v;                ///< velocity [length/time]
  std::vector<Vec3> omega;            ///< angular velocity [1/time]
  std::vector<Vec3> force;            ///< total force (owned only) [force]
  std::vector<Vec3> torque;           ///< total torque (owned only)
  std::vector<double> radius;         ///< [length]
  std::vector<double> mass;           ///< [mass]; density 1 unless set otherwise
  std::vector<std::vector<ContactSpring>> springs;  ///< per owned grain, sorted by other_id
  std::size_t n_owned = 0;

  std::size_t size() const { return id.size(); }
  std::size_t n_ghost() const { return id.size() - n_owned; }

  /// Drops all ghost entries (keeps owned ones and their history).
  void clear_ghosts() { resize(n_owned); }

  /// Resizes every per-grain array to n entries (new entries default-initialised).
  void resize(std::size_t n) {
    id.resize(n); x.resize(n); v.resize(n); omega.resize(n); force.resize(n); torque.resize(n);
    radius.resize(n); mass.resize(n); springs.resize(n);
  }

  /// Appends one grain (owned or ghost depending on where the caller is in the array).
  void push_back(std::int64_t gid, const Vec3& pos, const Vec3& vel, const Vec3& w, double r,
                 double m) {
    id.push_back(gid); x.push_back(pos); v.push_back(vel); omega.push_back(w);
    force.push_back({}); torque.push_back({}); radius.push_back(r); mass.push_back(m);
    springs.emplace_back();
  }
};

}  // namespace wetpack::dem
