// XDMF (version 2) companions of HDF5 snapshots, so that ParaView/VisIt open the grains as a
// Polyvertex point set (one vertex, and one cell, per grain: the connectivity is the dataset
// next to the positions named "vertex", 0..n-1, written by vertex_connectivity_rows) whose
// point attributes are the
// per-grain datasets, referenced as "file.h5:/grains/radius" — the XML holds no heavy data.
// Any dataset with one row per grain, in the same order as the positions, can be attached
// (per-cell fields of the tessellation included). A temporal collection lists several
// snapshots so a run opens as one time series. Only rank 0 writes XML files.
#pragma once
#include <mpi.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "wetpack/io/hdf5_file.hpp"

namespace wetpack::io {

/// One per-grain attribute: name shown by the viewer and the HDF5 dataset that holds it.
struct XdmfAttribute {
  std::string name;      ///< e.g. "radius"
  std::string dataset;   ///< absolute HDF5 path, e.g. "/grains/radius"
  std::int64_t cols = 1; ///< values per grain: 1 Scalar, 3 Vector, 6 Tensor6, 9 Tensor, else Matrix
  int ndims = 1;         ///< 1 for an n dataset, 2 for n x cols
  bool is_integer = false; ///< NumberType "Int" instead of "Float"
  int element_bytes = 8;   ///< Precision: 4 or 8
  /// HDF5 file holding `dataset` as seen from the .xmf; empty: the snapshot's own file
  /// (XdmfSnapshot::h5_reference). Set for the datasets of a separate geometry file.
  std::string h5_reference;
};

/// One snapshot: the point set and its attributes in one HDF5 file.
struct XdmfSnapshot {
  std::string h5_reference;  ///< HDF5 file as seen from the .xmf (see h5_reference())
  std::int64_t n_points = 0; ///< number of grains (rows of every dataset)
  std::string position_dataset = "/grains/position"; ///< n x 3 doubles
  std::vector<XdmfAttribute> attributes;
  std::optional<double> time; ///< simulated time [s], written as <Time Value=...>
  /// n x 1 integer dataset of vertex indices 0..n-1 (one Polyvertex cell per grain); empty:
  /// no connectivity (some readers then make points without cells).
  std::string connectivity_dataset;
  int connectivity_bytes = 8; ///< Precision of the connectivity dataset
  /// HDF5 file of the positions and the connectivity; empty: h5_reference. Snapshots of a run
  /// share one geometry file per tessellation (see with_geometry).
  std::string geometry_reference;
  /// HDF5 file of the positions alone when they are not the geometry file's (a coupled run's
  /// state file holds the grains' current positions); empty: as geometry_reference.
  std::string position_reference;
};

/// The snapshot `state` drawn on the grains of `geometry` (described from the geometry file):
/// positions and connectivity from `geometry`'s file, then the attributes named in `order`,
/// each taken from `state` if it has it, else from `geometry` (its file recorded in the
/// attribute). Throws InputError if the point counts differ or a name of `order` is in
/// neither. Pure function.
XdmfSnapshot with_geometry(const XdmfSnapshot& state, const XdmfSnapshot& geometry,
                           const std::vector<std::string>& order);

/// Name of the connectivity dataset that describe_snapshot looks for next to the positions
/// ("/grains/position" -> "/grains/vertex").
std::string connectivity_dataset_for(const std::string& position_dataset);

/// This rank's rows of the connectivity dataset: the global row indices of its `n_local`
/// rows when every rank writes its rows in rank order (exclusive prefix sum). Collective.
std::vector<std::int64_t> vertex_connectivity_rows(MPI_Comm comm, std::int64_t n_local);

/// Path of `h5_path` relative to the directory of `xmf_path` (both taken relative to the
/// current directory if not absolute), the form XDMF readers resolve. Pure function.
std::string h5_reference(const std::string& xmf_path, const std::string& h5_path);

/// Describes a snapshot from the datasets of `file`: positions must be n x 3 floating point
/// and each attribute dataset must have n rows (InputError naming the file otherwise). The
/// attribute name is the last component of its path. If the file holds
/// connectivity_dataset_for(position_dataset) with n rows, it becomes the connectivity.
/// An empty `position_dataset` describes a file of attributes only (a state snapshot whose
/// grains are in a geometry file, see with_geometry): n is the first attribute's row count.
/// Collective on the file's communicator.
XdmfSnapshot describe_snapshot(const H5File& file, const std::string& h5_reference,
                               const std::string& position_dataset,
                               const std::vector<std::string>& attribute_datasets,
                               std::optional<double> time = std::nullopt);

/// XML text of an XDMF file with one uniform grid for `snapshot`. Pure function.
std::string xdmf_snapshot_text(const XdmfSnapshot& snapshot);

/// XML text of an XDMF file with a temporal collection of `snapshots` (each should carry a
/// time). Pure function.
std::string xdmf_series_text(const std::vector<XdmfSnapshot>& snapshots);

/// Rank 0 of `comm` writes `text` atomically to `xmf_path` ("path.tmp" then rename).
/// InputError naming the file if it exists and `overwrite` is false or it cannot be written.
/// Collective: every rank returns or throws together.
void write_text_file(MPI_Comm comm, const std::string& xmf_path, const std::string& text,
                     bool overwrite = false);

/// Writes the .xmf of one snapshot (collective; rank 0 writes).
void write_xdmf_snapshot(MPI_Comm comm, const std::string& xmf_path, const XdmfSnapshot& snapshot,
                         bool overwrite = false);

/// A run's time series: each add() puts a snapshot in time order and rewrites the collection
/// file atomically, so the file on disk always lists every completed snapshot, with unique,
/// increasing times (a snapshot at the time of an earlier one replaces it: the end state at
/// the time of the last turning point is the same frame). Snapshots without a time are
/// appended.
class XdmfSeries {
public:
  /// `comm` is not owned. InputError on the first add() if `xmf_path` exists and
  /// `overwrite` is false.
  XdmfSeries(MPI_Comm comm, std::string xmf_path, bool overwrite = false)
      : comm_(comm), path_(std::move(xmf_path)), overwrite_(overwrite) {}
  /// Adds `snapshot` (replacing one of equal time) and rewrites the file. Collective.
  void add(const XdmfSnapshot& snapshot);
  const std::vector<XdmfSnapshot>& snapshots() const { return snapshots_; }
  const std::string& path() const { return path_; }

private:
  MPI_Comm comm_; // not owned
  std::string path_;
  bool overwrite_;
  std::vector<XdmfSnapshot> snapshots_;
};

} // namespace wetpack::io
