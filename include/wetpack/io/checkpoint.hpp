// State snapshots (checkpoints), schema wetpack-state version 5: the names of every dataset and
// attribute the restart reads, written and read here and nowhere else. A snapshot holds the
// evolving state only; the sample's static /grains, /cells and /faces are in the run's geometry
// file (snapshots/geometry_NNNN.h5, one per tessellation, named by the root attribute
// "geometry"; see scene/run_output.hpp). It holds the outputs (/cells/S, ..., /bridges/F, A)
// and the restart part written here:
//
//   /grains/id                             the grains, in the order of every per-grain dataset
//   /water/V, /restart/last_change         per grain
//   /bridges/{i,j,theta,V}                 one row per bridge (i < j): the committed θ^n and
//                                          V_br^n of the directed face of grain i towards j
//   /restart/reverse                       per bridge row, 1 if the face j -> i holds the same
//                                          θ^n and V_br^n (the usual case: it is not stored)
//   /restart/faces/{i,j,theta,V_ref}       every other active directed face (i > j), e.g. one
//                                          whose grains lie on two ranks
//   /restart/records                       step records (kRecordColumns per row), rank 0
//   root attributes                        stepping, controller, statistics, recorder and the
//                                          packing's identity (CheckpointHeader)
//
// So the directed faces are restored exactly while each bridge is stored once. Version 5 dropped
// /restart/turning_times (written, restored and never read). Version 4 moved the geometry out
// (and /cells/void_volume with it: the water is checked against the rebuilt cells) and stores
// each bridge once; version 3 (every directed face in /restart/faces, the geometry in every
// snapshot). Older snapshots are refused in one line naming the file.
#pragma once
#include <mpi.h>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "wetpack/core/vec3.hpp"
#include "wetpack/io/hdf5_file.hpp"

namespace wetpack::io {

/// Schema of the state snapshots (bump on any change of the names or layout below).
inline constexpr const char* kStateSchemaName = "wetpack-state";
/// Schema of a stage frame (stages/frame_<label>.h5): per-cell fields of the state inside a
/// step, for viewing; no restart part.
inline constexpr const char* kStageFrameSchemaName = "wetpack-stage-frame";
inline constexpr int kStateSchemaVersion = 5;

/// Columns of /restart/records: time, direction, cycle, Sr, psi, psi_bar, Theta, water,
/// inflow_cumulative, dt, snes_its, ksp_its (as in retention.csv; phase as ±1).
inline constexpr std::size_t kRecordColumns = 12;

/// Dataset names of the restart part (and the sample datasets it reads).
namespace state_dataset {
inline constexpr const char* kGrainId = "/grains/id";
inline constexpr const char* kWater = "/water/V";
inline constexpr const char* kLastChange = "/restart/last_change";
inline constexpr const char* kBridgeI = "/bridges/i";
inline constexpr const char* kBridgeJ = "/bridges/j";
inline constexpr const char* kBridgeTheta = "/bridges/theta";
inline constexpr const char* kBridgeV = "/bridges/V";
inline constexpr const char* kBridgeReverse = "/restart/reverse";
inline constexpr const char* kFaceI = "/restart/faces/i";
inline constexpr const char* kFaceJ = "/restart/faces/j";
inline constexpr const char* kFaceTheta = "/restart/faces/theta";
inline constexpr const char* kFaceVref = "/restart/faces/V_ref";
inline constexpr const char* kRecords = "/restart/records";
} // namespace state_dataset

/// Root attribute of a snapshot naming its geometry file, relative to the snapshot's directory
/// (e.g. "geometry_0000.h5"); a coupled run's restart reads the cells' positions there.
inline constexpr const char* kGeometryAttribute = "geometry";

/// The geometry file of the snapshot `file` (at `path`): its kGeometryAttribute resolved
/// against the snapshot's directory. InputError naming `path` if the attribute is missing.
std::string state_geometry_path(const H5File& file, const std::string& path);

/// The coupled-mechanics part of a snapshot (only with -mech_mode quasistatic|dynamic):
/// per grain in the order of /grains/id the DEM's current positions, velocities and spins
/// (/grains/position holds the positions of the last tessellation, the cells'), the positions
/// the run's displacements are measured from and the load-bearing flag; the contact
/// histories as flat (grain, other grain, values) rows; counters and boxes as attributes of
/// kGroup. Optional: a snapshot without it is a frozen run's.
namespace mech_dataset {
inline constexpr const char* kGroup = "/mech";
inline constexpr const char* kPosition = "/mech/position";
inline constexpr const char* kVelocity = "/mech/velocity";
inline constexpr const char* kOmega = "/mech/omega";
inline constexpr const char* kRunStart = "/mech/run_start";
inline constexpr const char* kSkeleton = "/mech/skeleton";
inline constexpr const char* kSpringI = "/mech/springs/i";
inline constexpr const char* kSpringJ = "/mech/springs/j";
inline constexpr const char* kSpring = "/mech/springs/xi";
inline constexpr const char* kRollI = "/mech/rolls/i";
inline constexpr const char* kRollJ = "/mech/rolls/j";
inline constexpr const char* kRollTheta = "/mech/rolls/theta";
inline constexpr const char* kRollTwist = "/mech/rolls/twist";
} // namespace mech_dataset

/// The root attributes of a snapshot's restart part (equal on every rank).
struct CheckpointHeader {
  double time = 0.0, dt = 0.0;
  std::int64_t steps = 0, failures = 0;
  int direction = +1, cycle = 0, stalled_steps = 0;
  double inflow_cumulative = 0.0, predictor_dt = 0.0;
  std::int64_t n_grains = 0;
  std::string packing_key, packing_origin;
  std::uint64_t hash_grains = 0, hash_positions = 0;
  Vec3 box{};
  std::int64_t stat_bridge_steps = 0, stat_outside_calibration = 0, stat_area_fallbacks = 0;
  std::int64_t recorder_steps = 0, recorder_snapshots = 0;
  double recorder_path = 0.0;
  /// Homogeneous loading: the branch's source [volume/time] (ControllerState::rate_volume; 0
  /// in snapshots written before it was stored, and for other loadings).
  double load_rate_volume = 0.0;
};

/// Per-grain restart values of this rank (owned grains, in the order of /grains/id).
struct CheckpointGrains {
  std::vector<std::int64_t> gid;
  std::vector<double> water, last_change;
};

/// Directed bridge faces of this rank's owned cells: face of grain i's cell towards grain j
/// (in memory every active directed face; on file split as the header comment says).
struct CheckpointFaces {
  std::vector<std::int64_t> i, j;
  std::vector<double> theta, V_ref;
};

struct Checkpoint {
  CheckpointHeader header;
  CheckpointGrains grains;
  CheckpointFaces faces;
  std::vector<double> records; ///< rows of kRecordColumns (the same on every rank)
};

/// Writes the restart part of `c` into `file`: /grains/id from c.grains.gid, the bridges (rows
/// in the order of c.faces' faces with i < j, which is the order of the outputs' per-bridge
/// datasets), records and turning times from rank 0. c.faces must list each grain's faces in
/// one contiguous run (FlowProblem::state does; RunError otherwise). Collective.
void write_checkpoint(H5File& file, const Checkpoint& c);

/// InputError "PATH: schema wetpack-state version V, expected 5 (...)" unless `file` is a state
/// snapshot of this schema version.
void require_state_schema(H5File& file, const std::string& path);

/// The root attributes. Collective.
CheckpointHeader read_checkpoint_header(H5File& file);

/// The header, the grains `owned` (in that order; a grain the file lacks is an InputError
/// naming it and the file, agreed on every rank), their directed faces, the records and the
/// turning times. Collective.
Checkpoint read_checkpoint(MPI_Comm comm, H5File& file, const std::string& path,
                           std::span<const std::int64_t> owned);

/// What a state file must match, known from the options alone.
struct CheckpointExpectation {
  std::string packing_key;    ///< this run's packing options ("" for an imported packing)
  std::int64_t n_grains = -1; ///< this run's grain count (-1: imported, known later)
  double theta_min = 0.0, theta_max = 0.0; ///< [rad] range over all runs of the scene
};

/// Checks every value of the restart part, reading the per-grain and per-face datasets in
/// blocks spread over the ranks: grain count and packing key against `expect`, the scalars
/// (finite, in range), water V > 0 and the predictor finite (V < V_void is checked against the
/// rebuilt cells by the restart), the angles within [θ_min, θ_max],
/// the records (ending at the state's time, phase and cycle) and the water balance
/// V − V(first record) = inflow − inflow(first record). InputError naming the file and the
/// value, agreed on every rank. Collective.
void validate_checkpoint(MPI_Comm comm, H5File& file, const std::string& path,
                         const CheckpointExpectation& expect);

} // namespace wetpack::io
