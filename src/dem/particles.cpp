// The grain store's records for migration and ghosts (parallel::GrainRecords). Each record
// lists the fields in one place; the slab decomposition only moves the bytes and doubles.
#include "wetpack/dem/particles.hpp"

#include <algorithm>
#include <cstring>
#include <numeric>

namespace wetpack::dem {
namespace {

/// Appends the bytes of a trivially copyable value.
template <class T> void put(std::vector<char>& out, const T& v) {
  const std::size_t n = out.size();
  out.resize(n + sizeof(T));
  std::memcpy(out.data() + n, &v, sizeof(T));
}

/// Reads a trivially copyable value at `pos` and advances it.
template <class T> T get(std::span<const char> bytes, std::size_t& pos) {
  T v;
  std::memcpy(&v, bytes.data() + pos, sizeof(T));
  pos += sizeof(T);
  return v;
}

/// Applies a permutation (new[k] = old[perm[k]]) to entries [0, perm.size()).
template <class T> void permute(std::vector<T>& a, const std::vector<std::size_t>& perm) {
  std::vector<T> tmp(perm.size());
  for (std::size_t k = 0; k < perm.size(); ++k)
    tmp[k] = std::move(a[perm[k]]);
  for (std::size_t k = 0; k < perm.size(); ++k)
    a[k] = std::move(tmp[k]);
}

} // namespace

void Particles::pack_owned(std::size_t i, std::vector<char>& out) const {
  put(out, id[i]);
  put(out, x[i]);
  put(out, v[i]);
  put(out, omega[i]);
  put(out, force[i]);
  put(out, torque[i]);
  put(out, radius[i]);
  put(out, mass[i]);
  put(out, static_cast<std::uint64_t>(springs[i].size()));
  for (const auto& s : springs[i])
    put(out, s);
  put(out, static_cast<std::uint64_t>(bonds[i].size()));
  for (const auto& b : bonds[i])
    put(out, b);
  put(out, static_cast<std::uint64_t>(rolls[i].size()));
  for (const auto& r : rolls[i])
    put(out, r);
}

void Particles::remove_owned(std::span<const char> leaving) {
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n_owned; ++i) {
    if (leaving[i])
      continue;
    if (kept != i) {
      id[kept] = id[i];
      x[kept] = x[i];
      v[kept] = v[i];
      omega[kept] = omega[i];
      force[kept] = force[i];
      torque[kept] = torque[i];
      radius[kept] = radius[i];
      mass[kept] = mass[i];
      springs[kept] = std::move(springs[i]);
      bonds[kept] = std::move(bonds[i]);
      rolls[kept] = std::move(rolls[i]);
    }
    ++kept;
  }
  resize(kept);
  n_owned = kept;
}

void Particles::unpack_owned(std::span<const char> bytes) {
  std::size_t pos = 0;
  while (pos < bytes.size()) {
    const std::size_t i = size();
    resize(i + 1);
    id[i] = get<std::int64_t>(bytes, pos);
    x[i] = get<Vec3>(bytes, pos);
    v[i] = get<Vec3>(bytes, pos);
    omega[i] = get<Vec3>(bytes, pos);
    force[i] = get<Vec3>(bytes, pos);
    torque[i] = get<Vec3>(bytes, pos);
    radius[i] = get<double>(bytes, pos);
    mass[i] = get<double>(bytes, pos);
    springs[i].resize(get<std::uint64_t>(bytes, pos));
    for (auto& s : springs[i])
      s = get<ContactSpring>(bytes, pos);
    bonds[i].resize(get<std::uint64_t>(bytes, pos));
    for (auto& b : bonds[i])
      b = get<GrainBond>(bytes, pos);
    rolls[i].resize(get<std::uint64_t>(bytes, pos));
    for (auto& r : rolls[i])
      r = get<ContactRoll>(bytes, pos);
  }
  n_owned = size();
  ghost_home_z.clear();
}

void Particles::sort_owned_by_id() {
  std::vector<std::size_t> perm(n_owned);
  std::iota(perm.begin(), perm.end(), 0);
  const auto by_id = [&](std::size_t a, std::size_t b) { return id[a] < id[b]; };
  if (std::is_sorted(perm.begin(), perm.end(), by_id))
    return;
  std::sort(perm.begin(), perm.end(), by_id);
  permute(id, perm);
  permute(x, perm);
  permute(v, perm);
  permute(omega, perm);
  permute(force, perm);
  permute(torque, perm);
  permute(radius, perm);
  permute(mass, perm);
  permute(springs, perm);
  permute(bonds, perm);
  permute(rolls, perm);
}

void Particles::pack_ghost(std::size_t i, std::vector<double>& out) const {
  out.insert(out.end(), {x[i].x, x[i].y, x[i].z, v[i].x, v[i].y, v[i].z, omega[i].x, omega[i].y,
                         omega[i].z, radius[i], mass[i]});
}

void Particles::append_ghost(std::int64_t gid, const double* r, double z_shift) {
  // Ghosts appended otherwise (none today) count their own z as home.
  ghost_home_z.resize(std::min(ghost_home_z.size(), n_ghost()));
  while (ghost_home_z.size() < n_ghost())
    ghost_home_z.push_back(x[n_owned + ghost_home_z.size()].z);
  push_back(gid, {r[0], r[1], r[2] + z_shift}, {r[3], r[4], r[5]}, {r[6], r[7], r[8]}, r[9], r[10]);
  ghost_home_z.push_back(r[2]);
}

void Particles::pack_motion(std::size_t i, std::vector<double>& out) const {
  out.insert(out.end(),
             {x[i].x, x[i].y, x[i].z, v[i].x, v[i].y, v[i].z, omega[i].x, omega[i].y, omega[i].z});
}

void Particles::unpack_motion(std::size_t i, const double* r, double z_shift) {
  x[i] = {r[0], r[1], r[2] + z_shift};
  if (i >= n_owned && i - n_owned < ghost_home_z.size())
    ghost_home_z[i - n_owned] = r[2];
  v[i] = {r[3], r[4], r[5]};
  omega[i] = {r[6], r[7], r[8]};
}

} // namespace wetpack::dem
