// The coupled mechanics of one run of a scene (README "Coupled mechanics"): the glue between
// the scan controller, the sample's grains and tessellation, and mech::MechCoupling.
//
//   frozen       the contact stress of the packing is computed once (one DEM force
//                evaluation); no DEM step, no re-tessellation.
//   dynamic      the DEM follows the hydraulic clock (velocities kept), with the same
//                re-tessellation rule as quasistatic.
//   quasistatic  after every accepted hydraulic step the DEM relaxes under the bridge forces
//                of the committed water (held); when a grain moved more than
//                -mech_retess_fraction of the mean radius since the last tessellation, or
//                changed rank, the sample is re-tessellated and the transport rebound
//                (water by grain id, bridges by grain pair, V_br^n rebased: MODEL.md §2).
#pragma once
#include <mpi.h>

#include <memory>
#include <string>
#include <unordered_set>

#include "wetpack/io/hdf5_file.hpp"
#include "wetpack/mech/coupling.hpp"
#include "wetpack/scene/sample.hpp"
#include "wetpack/scene/scan_controller.hpp"

namespace wetpack::scene {

class MechanicsRun {
public:
  /// Not owned: sample (its grains move in quasistatic mode). Collective.
  MechanicsRun(MPI_Comm comm, Sample& sample, const mech::MechParams& mech,
               const water::WaterParams& water);

  /// Quasistatic: relaxes the packing with the bridges of the initial water state before the
  /// first record, and measures displacements from there (the packing's own settling is not
  /// counted as a response to the water). Frozen: nothing. Collective.
  void settle(transport::FlowProblem& flow);
  /// The initial bridges formed anew on the current cells with the committed water (θ_min):
  /// after a re-tessellation of the settling, before any hydraulic step.
  void form_initial_bridges(transport::FlowProblem& flow);
  /// After an accepted step of length `dt` (ScanController accept hook): quasistatic relaxes,
  /// dynamic advances the DEM by dt. Collective.
  void after_accept(transport::FlowProblem& flow, double dt);
  /// The mechanics columns of a record (ScanController record hook). Collective.
  void annotate(StepRecord& r, const transport::SampleState& s);
  /// Writes /cells/sigma_eff (n × 9, row-major) and /cells/sigma_eff_mean of the owned cells:
  /// each grain's half of its contact pairs, −Σ F ⊗ d / 2, over its cell volume, compression
  /// positive (the per-cell effective stress of eq. 6, mean = tr/3). Collective.
  void write_cell_stress(io::H5File& f);
  /// Coupled runs: the DEM state a restart needs (io/checkpoint.hpp, mech_dataset) into a
  /// snapshot. Frozen: nothing. Collective.
  void write_restart(io::H5File& f);
  /// Coupled runs: the grains' current positions (mech_dataset::kPosition) alone, what a stage
  /// frame draws them at. Frozen: nothing. Collective.
  void write_positions(io::H5File& f);
  /// Restart of a coupled run: the DEM state of snapshot `path` (after
  /// restore_tessellation_positions and the sample's tessellation); the run then continues
  /// without settling. InputError naming the file for a snapshot without it. Collective.
  void read_restart(const std::string& path, transport::FlowProblem& flow);
  /// Before the sample's tessellation of a restarted coupled run: the grains go to the
  /// positions of the snapshot's last tessellation (/grains/position) and the box to its box,
  /// so that the cells are those the snapshot's water lives on. Collective.
  static void restore_tessellation_positions(MPI_Comm comm, const std::string& path,
                                             Sample& sample);
  /// What the mechanics did, for run.log and the console (rank 0 prints).
  std::string summary() const;

private:
  /// Relaxes, then re-tessellates and rebinds `flow` when a grain moved far or changed rank.
  /// dt < 0: a quasistatic relaxation; dt ≥ 0: a dynamic advance by dt.
  mech::RelaxResult relax_and_retessellate(transport::FlowProblem& flow, double dt = -1.0);
  /// Between tessellations: the graph's face distances and normals from the grains' current
  /// positions (owned and DEM ghosts, by grain id; minimum image in the current box), then
  /// the transport's per-face constants and the bridges' rupture and formation by the new
  /// gaps (FlowProblem::refresh_face_geometry). Cells, volumes and face areas stay those of
  /// the last tessellation. Collective.
  void move_faces_with_grains(transport::FlowProblem& flow);
  /// After a rebind: moves the water of cells above (1 − margin) of their void to their
  /// neighbours (mech/overfill.hpp); RunError when it cannot be placed. With -mech_overfill
  /// keep the cells keep it (counted only). Collective.
  void redistribute_overfill(transport::FlowProblem& flow);
  /// The DEM's box (frozen: the sample's).
  const geometry::Box& current_box() const;
  /// Keeps the per-grain contact stress terms of the current DEM state (write_cell_stress).
  void keep_cell_terms();
  /// Takes the current positions as the start of the run's displacements.
  void mark_start();
  MPI_Comm comm_;
  Sample& sample_;
  mech::MechParams mech_;
  std::unique_ptr<mech::MechCoupling> coupling_;
  dem::PairStressSums sums_;       ///< at the last relaxation (frozen: once)
  std::vector<double> cell_terms_; ///< per-grain contact terms (9 each) of the last relaxation
  double solid_volume_ = 0.0;
  geometry::Box box_start_;                ///< the box at the start of the run (strains)
  double max_displacement_ = 0.0;          ///< since the run began [length]
  double max_displacement_skeleton_ = 0.0; ///< the same over the load-bearing grains
  std::int64_t last_substeps_ = 0, retessellations_ = 0;
  bool faces_moved_ = false; ///< the faces followed the grains since the last tessellation
  std::int64_t settle_substeps_ = 0;
  std::int64_t overfilled_cells_ = 0;     ///< cells whose excess water moved (or was kept)
  std::int64_t moved_bridge_changes_ = 0; ///< bridges ruptured or formed by the gaps' motion
  double overfill_moved_ = 0.0;           ///< water moved so [length³]
  /// -mech_overfill keep: the water above (1 − fill_margin) V_void those cells kept, summed
  /// over the re-tessellations (a cell overfull at several is counted at each) [length³]
  double overfill_kept_ = 0.0;
  double settle_displacement_ = 0.0; ///< largest displacement of the settling [length]
  std::unordered_map<std::int64_t, Vec3> x_run_start_;
  std::unordered_set<std::int64_t> skeleton_; ///< grains with ≥ 4 contacts at the start
  bool resumed_ = false;                      ///< restarted: no settling
};

} // namespace wetpack::scene
