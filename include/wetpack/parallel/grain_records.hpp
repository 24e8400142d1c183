// What the slab decomposition needs from a grain store, and nothing more: the centres (for
// ownership and halo tests) and records the store packs and unpacks itself. The store's field
// list is then written down once, by the store (dem::Particles), and parallel/ does not
// depend on dem/.
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "wetpack/core/vec3.hpp"

namespace wetpack::parallel {

/// A grain store with owned entries [0, owned_count()) followed by ghosts. Three record
/// kinds travel between ranks: a migration record (everything, history included, as bytes),
/// a ghost record (what a neighbour needs to compute contacts, as doubles; the id travels
/// beside it) and a motion record (what changes between ghost rebuilds, as doubles).
class GrainRecords {
public:
  /// Number of owned entries.
  virtual std::size_t owned_count() const = 0;
  /// Global id of entry i.
  virtual std::int64_t record_id(std::size_t i) const = 0;
  /// Centre of entry i [length].
  virtual Vec3 position(std::size_t i) const = 0;
  /// Sets the centre of owned entry i [length] (the decomposition wraps centres into the box).
  virtual void set_position(std::size_t i, const Vec3& x) = 0;
  /// Drops every ghost entry.
  virtual void drop_ghosts() = 0;

  /// Appends the migration record of owned entry i to `out`.
  virtual void pack_owned(std::size_t i, std::vector<char>& out) const = 0;
  /// Removes the owned entries with `leaving[i] != 0` (no ghosts present), keeping the order.
  virtual void remove_owned(std::span<const char> leaving) = 0;
  /// Appends every migration record in `bytes` as an owned entry (no ghosts present).
  virtual void unpack_owned(std::span<const char> bytes) = 0;
  /// Sorts the owned entries by id (the canonical order, independent of the partition).
  virtual void sort_owned_by_id() = 0;

  /// Doubles in a ghost record (the id not included).
  virtual std::size_t ghost_record_size() const = 0;
  /// Appends the ghost record of owned entry i to `out`.
  virtual void pack_ghost(std::size_t i, std::vector<double>& out) const = 0;
  /// Appends a ghost with global id `id` from `record`, its centre's z shifted by `z_shift`.
  virtual void append_ghost(std::int64_t id, const double* record, double z_shift) = 0;

  /// Doubles in a motion record.
  virtual std::size_t motion_record_size() const = 0;
  /// Appends the motion record of owned entry i to `out`.
  virtual void pack_motion(std::size_t i, std::vector<double>& out) const = 0;
  /// Overwrites the motion of entry i (a ghost) from `record`, z shifted by `z_shift`.
  virtual void unpack_motion(std::size_t i, const double* record, double z_shift) = 0;

protected:
  GrainRecords() = default;
  GrainRecords(const GrainRecords&) = default;
  GrainRecords& operator=(const GrainRecords&) = default;
  ~GrainRecords() = default;
};

} // namespace wetpack::parallel
