// Schema and provenance of wetpack output files. Every file carries, as root attributes, the
// name and version of its layout (schema) and how it was produced: wetpack version, git
// commit, every resolved option (one per line) and the UTC creation time (ISO 8601). A reader
// checks the schema before touching any dataset, so an old or foreign file is refused with a
// message naming it instead of being misread.
#pragma once
#include <string>

#include "wetpack/io/hdf5_file.hpp"

namespace wetpack::io {

/// Name and version of a file layout, e.g. {"wetpack-snapshot", 1}.
struct SchemaId {
  std::string name;
  int version = 0;
};

/// What produced a file; written as root attributes of the same names.
struct Provenance {
  std::string schema_name;
  int schema_version = 0;
  std::string wetpack_version;
  std::string git_commit;
  std::string options;     ///< all resolved options, one "-name value" per line
  std::string created_utc; ///< "YYYY-MM-DDThh:mm:ssZ"
};

/// Current UTC time as "YYYY-MM-DDThh:mm:ssZ". Call on one rank and broadcast if the value
/// must agree between ranks (make_provenance does).
std::string utc_now_iso8601();

/// The git commit this binary was built from (12 hex digits, "-dirty" when tracked files
/// differed from it; "unknown" outside a git checkout), read at build time.
const char* build_commit();

/// Provenance of this build (WETPACK_VERSION, build_commit()) for `schema`, with the
/// given options text and rank 0's current time on every rank of `comm`. Collective.
Provenance make_provenance(MPI_Comm comm, const SchemaId& schema, const std::string& options);

/// Writes `p` as root attributes of `file`. Collective; `p` must be equal on all ranks.
void write_provenance(H5File& file, const Provenance& p);

/// Reads all provenance attributes; InputError naming the file if any is missing.
Provenance read_provenance(H5File& file);

/// Reads the schema name and version; InputError naming the file if they are missing.
SchemaId read_schema(H5File& file);

/// Throws InputError("PATH: schema NAME version V, expected W") unless `file` has schema
/// `name` at version `version` (a different name gives "..., expected NAME2 version W").
/// `path` is the file name to report (usually file.path()).
void require_schema(H5File& file, const std::string& name, int version, const std::string& path);

} // namespace wetpack::io
