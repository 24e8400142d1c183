// Schema and provenance root attributes of wetpack HDF5 files.
#include "wetpack/io/provenance.hpp"

#include <ctime>

#include "wetpack/core/error.hpp"

#ifndef WETPACK_VERSION
#define WETPACK_VERSION "unknown"
#endif

namespace wetpack::io {

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

Provenance make_provenance(MPI_Comm comm, const SchemaId& schema, const std::string& options) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  std::string created = rank == 0 ? utc_now_iso8601() : std::string(20, ' ');
  int len = static_cast<int>(created.size());
  MPI_Bcast(&len, 1, MPI_INT, 0, comm);
  created.resize(static_cast<std::size_t>(len));
  MPI_Bcast(created.data(), len, MPI_CHAR, 0, comm);
  return {schema.name, schema.version, WETPACK_VERSION, build_commit(), options, created};
}

void write_provenance(H5File& file, const Provenance& p) {
  file.write_attribute("/", "schema_name", p.schema_name);
  file.write_attribute("/", "schema_version", static_cast<std::int64_t>(p.schema_version));
  file.write_attribute("/", "wetpack_version", p.wetpack_version);
  file.write_attribute("/", "git_commit", p.git_commit);
  file.write_attribute("/", "options", p.options);
  file.write_attribute("/", "created_utc", p.created_utc);
}

SchemaId read_schema(H5File& file) {
  if (!file.has_attribute("/", "schema_name") || !file.has_attribute("/", "schema_version"))
    throw InputError(file.path() + ": no schema attributes (not a wetpack file?)");
  return {file.read_string_attribute("/", "schema_name"),
          static_cast<int>(file.read_int_attribute("/", "schema_version"))};
}

Provenance read_provenance(H5File& file) {
  const SchemaId s = read_schema(file);
  return {s.name,
          s.version,
          file.read_string_attribute("/", "wetpack_version"),
          file.read_string_attribute("/", "git_commit"),
          file.read_string_attribute("/", "options"),
          file.read_string_attribute("/", "created_utc")};
}

void require_schema(H5File& file, const std::string& name, int version, const std::string& path) {
  // has_attribute throws its own message when the file is corrupt; only a readable file
  // without the attributes is "no schema".
  if (!file.has_attribute("/", "schema_name") || !file.has_attribute("/", "schema_version"))
    throw InputError(path + ": no schema attributes, expected schema " + name + " version " +
                     std::to_string(version));
  const SchemaId found = read_schema(file);
  if (found.name == name && found.version == version)
    return;
  std::string message =
      path + ": schema " + found.name + " version " + std::to_string(found.version) + ", expected ";
  if (found.name != name)
    message += name + " version ";
  throw InputError(message + std::to_string(version));
}

} // namespace wetpack::io
