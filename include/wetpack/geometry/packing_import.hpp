// Packings made elsewhere (MODEL.md §1): besides wetpack's own `x,y,z,radius` CSV, a LAMMPS
// text dump (`dump custom ... id type x y z radius`, atom_style sphere; the box from its
// `ITEM: BOX BOUNDS` header, shifted so that its lower corner is wetpack's origin) and a plain
// whitespace-separated `x y z r` export as YADE writes it (`export.textExt(..., 'x_y_z_r')`,
// `#` comment lines allowed), whose box must be given (-packing_box). The box is always read
// or given, never guessed from the grains. Every error names the file and line (InputError,
// exit status 2). Writers of the same three formats make round trips testable.
#pragma once
#include <mpi.h>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "wetpack/core/options.hpp"
#include "wetpack/geometry/box.hpp"
#include "wetpack/geometry/packing.hpp"

namespace wetpack::geometry {

/// Whether this rank keeps a grain at height z (in [0, box.length.z)) of the file's box.
using KeepGrain = std::function<bool(double z, const Box& box)>;
/// The rank that keeps a grain at height z of the packing's box (negative: no rank).
using GrainOwner = std::function<int(double z, const Box& box)>;

/// How a packing file is read or written.
struct PackingFormatOptions {
  std::string import_format = "auto"; ///< auto | csv | lammps | xyzr (auto: from the content)
  std::string export_format = "auto"; ///< auto | csv | lammps | xyzr (auto: from the extension)
  /// Box of an xyzr file, [lo, hi) per axis (given as LX,LY,LZ from 0 or as six bounds).
  std::optional<std::pair<Vec3, Vec3>> box_bounds;
};

/// Reads -packing_file_format, -packing_export_format and -packing_box (InputError naming the
/// option on a bad value; -packing_box only with the xyzr format, which needs it).
PackingFormatOptions read_packing_format_options(OptionReader& opts,
                                                 const std::string& import_file);

/// Grains of one packing file as this rank keeps them.
struct ParsedPacking {
  Box box;                           ///< lengths, lower corner at the origin
  std::int64_t n_total = 0;          ///< grains in the file
  std::vector<ImportedGrain> grains; ///< kept grains (shifted and wrapped into box; file line)
  std::string format;                ///< csv | lammps | xyzr as read
};

/// Format of `path` from its content: "lammps" if it starts with "ITEM: TIMESTEP", "csv" if
/// a `# box` line or an `x,y,z,radius` header comes before the data, else "xyzr".
std::string detect_packing_format(const std::string& path);

/// Format for writing `path`: `requested` unless "auto"; then .dump/.lammpstrj/.lammps ->
/// lammps, .xyzr/.txt -> xyzr, anything else csv.
std::string export_format_for(const std::string& path, const std::string& requested);

/// Reads `path` in `options.import_format` (detected when "auto"); each rank of `comm` gets the
/// grains with `owner(z, box)` its rank. Grain id: the row in the file (csv, xyzr) or the LAMMPS
/// atom id − 1 (ids must be 1..N, each once). A LAMMPS dump with several snapshots gives its last
/// one. Every format is read in parallel, each rank its share of the lines (CSV and x y z r:
/// read_rows_parallel; LAMMPS: read_packing_lammps).
/// Collective.
ParsedPacking read_packing_file(MPI_Comm comm, const std::string& path,
                                const PackingFormatOptions& options, const GrainOwner& owner);

/// LAMMPS text dump (the last snapshot if there are several), read in parallel: each rank of
/// `comm` reads the lines that start in its 1/P of the bytes; the `ITEM:` lines (a few per
/// snapshot) go to every rank, which parses every header from the file; each rank parses its
/// atom rows, atom ids meet on rank id mod P to be checked once each, and each grain of the
/// last snapshot goes to the rank `owner(z, box)` (in file order there). The first problem in
/// the file is thrown on every rank. Collective.
ParsedPacking read_packing_lammps(MPI_Comm comm, const std::string& path, const GrainOwner& owner);
/// The same on one process: the grains with `keep(z, box)` true.
ParsedPacking read_packing_lammps(const std::string& path, const KeepGrain& keep);

/// Plain `x y z r` rows in the box [lo, hi) (shifted to the origin), read in parallel: each
/// rank of `comm` parses its share of the lines and gets the grains with `owner(z, box)` its
/// rank (read_rows_parallel; ids are rows, blank and `#` lines skipped). Collective.
ParsedPacking read_packing_xyzr(MPI_Comm comm, const std::string& path, const Vec3& lo,
                                const Vec3& hi, const GrainOwner& owner);
/// The same on one process: the grains with `keep(z, box)` true.
ParsedPacking read_packing_xyzr(const std::string& path, const Vec3& lo, const Vec3& hi,
                                const KeepGrain& keep);

/// Writes the owned grains of every rank to `path` in `format` (csv | lammps | xyzr), in rank
/// order through rank 0's file (collective). LAMMPS: `ITEM: ATOMS id type x y z radius` with
/// id = grain id + 1 and the box [0, L) periodic; xyzr: a `#format x_y_z_r` line and a comment
/// naming the box. Refuses to overwrite unless `overwrite` (InputError naming the file).
void write_packing_file(MPI_Comm comm, const std::string& path, const std::string& format,
                        const Box& box, const std::vector<ImportedGrain>& owned, bool overwrite);

} // namespace wetpack::geometry
