// Writing and reading the restart part of state snapshots (see checkpoint.hpp): the one place
// that knows the names of its datasets and attributes.
#include "wetpack/io/checkpoint.hpp"

#include <algorithm>
#include <bit>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <unordered_map>
#include <unordered_set>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/rendezvous.hpp"
#include "wetpack/io/provenance.hpp"

namespace wetpack::io {
namespace {

namespace ds = state_dataset;

void write_header(H5File& f, const CheckpointHeader& h) {
  f.write_attribute("/", "time", h.time);
  f.write_attribute("/", "dt", h.dt);
  f.write_attribute("/", "steps", h.steps);
  f.write_attribute("/", "failures", h.failures);
  f.write_attribute("/", "direction", h.direction);
  f.write_attribute("/", "cycle", h.cycle);
  f.write_attribute("/", "stalled_steps", h.stalled_steps);
  f.write_attribute("/", "inflow_cumulative", h.inflow_cumulative);
  f.write_attribute("/", "predictor_dt", h.predictor_dt);
  f.write_attribute("/", "load_rate_volume", h.load_rate_volume);
  f.write_attribute("/", "n_grains", h.n_grains);
  f.write_attribute("/", "packing_key", h.packing_key);
  f.write_attribute("/", "packing_origin", h.packing_origin);
  f.write_attribute("/", "hash_grains", std::bit_cast<std::int64_t>(h.hash_grains));
  f.write_attribute("/", "hash_positions", std::bit_cast<std::int64_t>(h.hash_positions));
  f.write_attribute("/", "box_x", h.box.x);
  f.write_attribute("/", "box_y", h.box.y);
  f.write_attribute("/", "box_z", h.box.z);
  f.write_attribute("/", "stat_bridge_steps", h.stat_bridge_steps);
  f.write_attribute("/", "stat_outside_calibration", h.stat_outside_calibration);
  f.write_attribute("/", "stat_area_fallbacks", h.stat_area_fallbacks);
  f.write_attribute("/", "recorder_steps", h.recorder_steps);
  f.write_attribute("/", "recorder_snapshots", h.recorder_snapshots);
  f.write_attribute("/", "recorder_path", h.recorder_path);
}

/// Each rank reads its share of the per-grain rows; the rendezvous hands every owned grain its
/// row (O(N/P) read and held per rank).
CheckpointGrains read_grains(MPI_Comm comm, H5File& f, const std::string& path,
                             std::span<const std::int64_t> owned) {
  struct Values {
    double water, last_change;
  };
  std::vector<std::int64_t> keys;
  std::vector<Values> rows;
  for_my_rows(comm, f.row_count(ds::kGrainId), [&](std::int64_t b, std::int64_t e) {
    const auto id = f.read_rows<std::int64_t>(ds::kGrainId, b, e);
    const auto w = f.read_rows<double>(ds::kWater, b, e);
    const auto d = f.read_rows<double>(ds::kLastChange, b, e);
    for (std::size_t k = 0; k < id.size(); ++k) {
      keys.push_back(id[k]);
      rows.push_back({w[k], d[k]});
    }
  });
  std::string problem;
  for (std::int64_t id : keys)
    if (id < 0 && problem.empty())
      problem = path + ": " + ds::kGrainId + " holds the negative id " + std::to_string(id);
  require_collective(comm, problem.empty(), problem);
  const auto found = rendezvous_fetch<Values>(comm, keys, rows, owned);
  CheckpointGrains g;
  g.gid.assign(owned.begin(), owned.end());
  g.water.assign(owned.size(), -1.0);
  g.last_change.assign(owned.size(), 0.0);
  for (std::size_t k = 0; k < owned.size() && problem.empty(); ++k)
    if (found[k].size() != 1)
      problem = path +
                (found[k].empty() ? ": the state does not cover grain "
                                  : ": the state holds two rows of grain ") +
                std::to_string(owned[k]) + (found[k].empty() ? " of this sample" : "");
    else {
      g.water[k] = found[k][0].water;
      g.last_change[k] = found[k][0].last_change;
    }
  require_collective(comm, problem.empty(), problem);
  return g;
}

/// The bridge rows (faces with i < j, in their order, with the reverse flag) and the directed
/// faces not implied by a row, from every active directed face of this rank's owned grains.
struct SplitFaces {
  CheckpointFaces rows, others;
  std::vector<std::int32_t> reverse;
};

SplitFaces split_faces(const CheckpointFaces& d, std::span<const std::int64_t> owned) {
  // Each owned grain's faces [first, last) in d: they are contiguous (FlowProblem::state lists
  // them cell by cell), so the reverse of a face is found among the few faces of its other
  // grain.
  struct Run {
    std::size_t first = 0, last = 0;
  };
  // Grain id -> its run: a dense table over the ids' range when they are compact (the usual
  // numbering 0..N-1 split into blocks), else a hash map.
  std::int64_t lo = 0, hi = -1;
  if (!owned.empty()) {
    const auto [a, b] = std::minmax_element(owned.begin(), owned.end());
    lo = *a;
    hi = *b;
  }
  const bool dense = hi - lo < 8 * static_cast<std::int64_t>(owned.size()) + 1024;
  std::vector<Run> table;
  std::vector<std::uint8_t> is_owned;
  std::unordered_map<std::int64_t, Run> map;
  if (dense) {
    table.resize(static_cast<std::size_t>(hi - lo + 1));
    is_owned.resize(table.size(), 0);
    for (const std::int64_t id : owned)
      is_owned[static_cast<std::size_t>(id - lo)] = 1;
  } else {
    map.reserve(owned.size());
    for (const std::int64_t id : owned)
      map.emplace(id, Run{});
  }
  auto run_of = [&](std::int64_t id) -> Run* {
    if (!dense) {
      const auto it = map.find(id);
      return it == map.end() ? nullptr : &it->second;
    }
    if (id < lo || id > hi || !is_owned[static_cast<std::size_t>(id - lo)])
      return nullptr;
    return &table[static_cast<std::size_t>(id - lo)];
  };
  for (std::size_t k = 0; k < d.i.size();) {
    std::size_t e = k + 1;
    while (e < d.i.size() && d.i[e] == d.i[k])
      ++e;
    Run* run = run_of(d.i[k]);
    if (!run || run->last != 0)
      throw RunError("checkpoint: the bridge faces of grain " + std::to_string(d.i[k]) +
                     " are not one contiguous run of an owned grain");
    *run = {k, e};
    k = e;
  }
  const auto same = [](double a, double b) {
    return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
  };
  // The reverse of a row's face k (i < j) is implied when this rank owns both grains and that
  // face holds the same bits (a face whose other grain is a ghost here is written by that
  // grain's rank, as one of the others).
  std::vector<std::uint8_t> implied(d.i.size(), 0);
  SplitFaces out;
  std::size_t n_rows = 0;
  for (std::size_t k = 0; k < d.i.size(); ++k)
    n_rows += d.i[k] < d.j[k] ? 1 : 0;
  for (auto* v : {&out.rows.i, &out.rows.j})
    v->reserve(n_rows);
  for (auto* v : {&out.rows.theta, &out.rows.V_ref})
    v->reserve(n_rows);
  out.reverse.reserve(n_rows);
  auto keep = [](CheckpointFaces& to, const CheckpointFaces& from, std::size_t k) {
    to.i.push_back(from.i[k]);
    to.j.push_back(from.j[k]);
    to.theta.push_back(from.theta[k]);
    to.V_ref.push_back(from.V_ref[k]);
  };
  for (std::size_t k = 0; k < d.i.size(); ++k) {
    if (!(d.i[k] < d.j[k])) {
      if (!implied[k])
        keep(out.others, d, k);
      continue;
    }
    std::int32_t reverse = 0;
    if (const Run* run = run_of(d.j[k]))
      for (std::size_t r = run->first; r < run->last; ++r)
        if (d.j[r] == d.i[k]) {
          reverse = same(d.theta[r], d.theta[k]) && same(d.V_ref[r], d.V_ref[k]) ? 1 : 0;
          implied[r] = static_cast<std::uint8_t>(reverse);
          break;
        }
    out.reverse.push_back(reverse);
    keep(out.rows, d, k);
  }
  return out;
}

/// The directed faces whose own grain is in `owned`: from the bridge rows (face i -> j, and
/// j -> i where the row says so) and the other directed faces. Each rank reads its share of
/// the rows; the rendezvous hands each owned grain its faces.
CheckpointFaces read_faces(MPI_Comm comm, H5File& f, std::span<const std::int64_t> owned) {
  struct Face {
    std::int64_t j;
    double theta, V_ref;
  };
  std::vector<std::int64_t> keys;
  std::vector<Face> faces;
  for_my_rows(comm, f.row_count(ds::kBridgeI), [&](std::int64_t b, std::int64_t e) {
    const auto i = f.read_rows<std::int64_t>(ds::kBridgeI, b, e);
    const auto j = f.read_rows<std::int64_t>(ds::kBridgeJ, b, e);
    const auto th = f.read_rows<double>(ds::kBridgeTheta, b, e);
    const auto vr = f.read_rows<double>(ds::kBridgeV, b, e);
    const auto rev = f.read_rows<std::int32_t>(ds::kBridgeReverse, b, e);
    for (std::size_t k = 0; k < i.size(); ++k) {
      keys.push_back(i[k]);
      faces.push_back({j[k], th[k], vr[k]});
      if (rev[k] != 0) {
        keys.push_back(j[k]);
        faces.push_back({i[k], th[k], vr[k]});
      }
    }
  });
  for_my_rows(comm, f.row_count(ds::kFaceI), [&](std::int64_t b, std::int64_t e) {
    const auto i = f.read_rows<std::int64_t>(ds::kFaceI, b, e);
    const auto j = f.read_rows<std::int64_t>(ds::kFaceJ, b, e);
    const auto th = f.read_rows<double>(ds::kFaceTheta, b, e);
    const auto vr = f.read_rows<double>(ds::kFaceVref, b, e);
    for (std::size_t k = 0; k < i.size(); ++k) {
      keys.push_back(i[k]);
      faces.push_back({j[k], th[k], vr[k]});
    }
  });
  // Faces of grains this sample does not own anywhere are dropped, as before.
  const auto found = rendezvous_fetch<Face>(comm, keys, faces, owned);
  CheckpointFaces out;
  for (std::size_t k = 0; k < owned.size(); ++k)
    for (const Face& face : found[k]) {
      out.i.push_back(owned[k]);
      out.j.push_back(face.j);
      out.theta.push_back(face.theta);
      out.V_ref.push_back(face.V_ref);
    }
  return out;
}

} // namespace

void write_checkpoint(H5File& f, const Checkpoint& c) {
  write_header(f, c.header);
  f.write_1d(ds::kGrainId, c.grains.gid);
  f.write_1d(ds::kWater, c.grains.water, "length^3");
  f.write_1d(ds::kLastChange, c.grains.last_change, "length^3");
  const SplitFaces s = split_faces(c.faces, c.grains.gid);
  // The grain ids of the bridge rows as 32-bit integers when every id fits (the reader
  // converts): a third of the bytes of a bridge row's identity.
  long long largest = 0;
  for (std::size_t k = 0; k < s.rows.i.size(); ++k)
    largest = std::max<long long>(largest, std::max(std::abs(s.rows.i[k]), std::abs(s.rows.j[k])));
  MPI_Allreduce(MPI_IN_PLACE, &largest, 1, MPI_LONG_LONG, MPI_MAX, f.comm());
  if (largest <= std::numeric_limits<std::int32_t>::max()) {
    const std::vector<std::int32_t> i32(s.rows.i.begin(), s.rows.i.end());
    const std::vector<std::int32_t> j32(s.rows.j.begin(), s.rows.j.end());
    f.write_1d(ds::kBridgeI, i32);
    f.write_1d(ds::kBridgeJ, j32);
  } else {
    f.write_1d(ds::kBridgeI, s.rows.i);
    f.write_1d(ds::kBridgeJ, s.rows.j);
  }
  f.write_1d(ds::kBridgeTheta, s.rows.theta, "rad");
  f.write_1d(ds::kBridgeV, s.rows.V_ref, "length^3");
  f.write_1d(ds::kBridgeReverse, s.reverse);
  f.write_1d(ds::kFaceI, s.others.i);
  f.write_1d(ds::kFaceJ, s.others.j);
  f.write_1d(ds::kFaceTheta, s.others.theta, "rad");
  f.write_1d(ds::kFaceVref, s.others.V_ref, "length^3");
  int rank = 0;
  MPI_Comm_rank(f.comm(), &rank);
  const std::vector<double> none;
  f.write_2d(ds::kRecords, rank == 0 ? c.records : none, kRecordColumns);
}

std::string state_geometry_path(const H5File& f, const std::string& path) {
  if (!f.has_attribute("/", kGeometryAttribute))
    throw InputError(path + ": names no geometry file (root attribute " +
                     std::string(kGeometryAttribute) + ")");
  const std::string name = f.read_string_attribute("/", kGeometryAttribute);
  return (std::filesystem::path(path).parent_path() / name).string();
}

void require_state_schema(H5File& f, const std::string& path) {
  if (f.has_attribute("/", "schema_name") &&
      f.read_string_attribute("/", "schema_name") == kStageFrameSchemaName)
    throw InputError(path +
                     ": is a stage frame (the state at a stage inside a step, for viewing), not "
                     "a snapshot a run continues from; use the stage's snapshot, "
                     "snapshots/state_NNNN.h5 at its snapshot_time in stages/index.csv");
  try {
    require_schema(f, kStateSchemaName, kStateSchemaVersion, path);
  } catch (const InputError& err) {
    throw InputError(
        std::string(err.what()) +
        " (a run restarts only from snapshots of this wetpack's schema; continue an older one "
        "with the wetpack that wrote it)");
  }
}

CheckpointHeader read_checkpoint_header(H5File& f) {
  CheckpointHeader h;
  auto real = [&](const char* name) { return f.read_double_attribute("/", name); };
  auto integer = [&](const char* name) { return f.read_int_attribute("/", name); };
  h.time = real("time");
  h.dt = real("dt");
  h.steps = integer("steps");
  h.failures = integer("failures");
  h.direction = static_cast<int>(integer("direction"));
  h.cycle = static_cast<int>(integer("cycle"));
  h.stalled_steps = static_cast<int>(integer("stalled_steps"));
  h.inflow_cumulative = real("inflow_cumulative");
  h.predictor_dt = real("predictor_dt");
  if (f.has_attribute("/", "load_rate_volume")) // absent before it was stored: recomputed
    h.load_rate_volume = real("load_rate_volume");
  h.n_grains = integer("n_grains");
  h.packing_key = f.read_string_attribute("/", "packing_key");
  h.packing_origin = f.read_string_attribute("/", "packing_origin");
  h.hash_grains = static_cast<std::uint64_t>(integer("hash_grains"));
  h.hash_positions = static_cast<std::uint64_t>(integer("hash_positions"));
  h.box = {real("box_x"), real("box_y"), real("box_z")};
  h.stat_bridge_steps = integer("stat_bridge_steps");
  h.stat_outside_calibration = integer("stat_outside_calibration");
  h.stat_area_fallbacks = integer("stat_area_fallbacks");
  h.recorder_steps = integer("recorder_steps");
  h.recorder_snapshots = integer("recorder_snapshots");
  h.recorder_path = real("recorder_path");
  return h;
}

Checkpoint read_checkpoint(MPI_Comm comm, H5File& f, const std::string& path,
                           std::span<const std::int64_t> owned) {
  require_state_schema(f, path);
  Checkpoint c;
  c.header = read_checkpoint_header(f);
  c.grains = read_grains(comm, f, path, owned);
  c.faces = read_faces(comm, f, owned);
  c.records = f.read_all<double>(ds::kRecords);
  return c;
}

} // namespace wetpack::io
