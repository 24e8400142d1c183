// XDMF 2 light-data files for grain snapshots: Polyvertex topology (NodesPerElement = 1, with
// explicit connectivity 0..n-1, so every reader makes cell i of vertex i), XYZ geometry from the n
// x 3 position dataset, and one Node-centred attribute per per-grain dataset, all referencing HDF5
// ("file.h5:/path").
#include "wetpack/io/xdmf.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "root_check.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/io/atomic_path.hpp"

namespace wetpack::io {

namespace {

/// Escapes the five XML special characters.
std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
    case '&':
      out += "&amp;";
      break;
    case '<':
      out += "&lt;";
      break;
    case '>':
      out += "&gt;";
      break;
    case '"':
      out += "&quot;";
      break;
    case '\'':
      out += "&apos;";
      break;
    default:
      out += c;
    }
  }
  return out;
}

std::string format_g17(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

const char* attribute_type(std::int64_t cols) {
  switch (cols) {
  case 1:
    return "Scalar";
  case 3:
    return "Vector";
  case 6:
    return "Tensor6";
  case 9:
    return "Tensor";
  default:
    return "Matrix";
  }
}

/// <DataItem> referencing `dataset` of the HDF5 file `h5` (as seen from the .xmf).
void data_item(std::ostringstream& xml, const std::string& h5, const std::string& dataset,
               const std::string& dims, bool is_integer, int bytes, const std::string& indent) {
  xml << indent << "<DataItem Format=\"HDF\" Dimensions=\"" << dims << "\" NumberType=\""
      << (is_integer ? "Int" : "Float") << "\" Precision=\"" << bytes << "\">" << xml_escape(h5)
      << ':' << xml_escape(dataset) << "</DataItem>\n";
}

/// One <Grid> element for a snapshot.
void grid(std::ostringstream& xml, const XdmfSnapshot& s, const std::string& indent) {
  const std::string n = std::to_string(s.n_points);
  const std::string& geometry =
      s.geometry_reference.empty() ? s.h5_reference : s.geometry_reference;
  xml << indent << "<Grid Name=\"grains\" GridType=\"Uniform\">\n";
  if (s.time)
    xml << indent << "  <Time Value=\"" << format_g17(*s.time) << "\"/>\n";
  xml << indent << "  <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
      << "\" NodesPerElement=\"1\"";
  if (s.connectivity_dataset.empty()) {
    xml << "/>\n";
  } else {
    xml << ">\n";
    data_item(xml, geometry, s.connectivity_dataset, n + " 1", true, s.connectivity_bytes,
              indent + "    ");
    xml << indent << "  </Topology>\n";
  }
  xml << indent << "  <Geometry GeometryType=\"XYZ\">\n";
  data_item(xml, s.position_reference.empty() ? geometry : s.position_reference, s.position_dataset,
            n + " 3", false, 8, indent + "    ");
  xml << indent << "  </Geometry>\n";
  for (const XdmfAttribute& a : s.attributes) {
    xml << indent << "  <Attribute Name=\"" << xml_escape(a.name) << "\" AttributeType=\""
        << attribute_type(a.cols) << "\" Center=\"Node\">\n";
    const std::string dims = a.ndims == 1 ? n : n + " " + std::to_string(a.cols);
    data_item(xml, a.h5_reference.empty() ? s.h5_reference : a.h5_reference, a.dataset, dims,
              a.is_integer, a.element_bytes, indent + "    ");
    xml << indent << "  </Attribute>\n";
  }
  xml << indent << "</Grid>\n";
}

const char* kHeader = "<?xml version=\"1.0\" ?>\n"
                      "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
                      "<Xdmf Version=\"2.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n"
                      "  <Domain>\n";
const char* kFooter = "  </Domain>\n</Xdmf>\n";

} // namespace

std::string h5_reference(const std::string& xmf_path, const std::string& h5_path) {
  namespace fs = std::filesystem;
  const fs::path base = fs::absolute(xmf_path).lexically_normal().parent_path();
  return fs::absolute(h5_path).lexically_normal().lexically_proximate(base).generic_string();
}

XdmfSnapshot describe_snapshot(const H5File& file, const std::string& h5_ref,
                               const std::string& position_dataset,
                               const std::vector<std::string>& attribute_datasets,
                               std::optional<double> time) {
  std::int64_t n = -1;
  XdmfSnapshot s{h5_ref, 0, position_dataset, {}, time, {}, 8, {}, {}};
  if (!position_dataset.empty()) {
    const DatasetShape pos = file.shape(position_dataset);
    if (pos.ndims != 2 || pos.cols != 3 || pos.is_integer)
      throw InputError(file.path() + ": " + position_dataset +
                       ": positions must be an n x 3 floating-point dataset");
    n = pos.rows;
    const std::string conn = connectivity_dataset_for(position_dataset);
    if (file.exists(conn)) {
      const DatasetShape c = file.shape(conn);
      if (c.rows != pos.rows || c.cols != 1 || !c.is_integer)
        throw InputError(file.path() + ": " + conn + ": connectivity must be " +
                         std::to_string(pos.rows) + " integers");
      s.connectivity_dataset = conn;
      s.connectivity_bytes = c.element_bytes;
    }
  }
  for (const std::string& d : attribute_datasets) {
    const DatasetShape a = file.shape(d);
    if (n < 0)
      n = a.rows; // no positions in this file: the first attribute sets the count
    if (a.rows != n)
      throw InputError(file.path() + ": " + d + ": " + std::to_string(a.rows) +
                       " rows, but there are " + std::to_string(n) + " grains");
    const std::size_t slash = d.find_last_of('/');
    s.attributes.push_back({slash == std::string::npos ? d : d.substr(slash + 1),
                            d,
                            a.cols,
                            a.ndims,
                            a.is_integer,
                            a.element_bytes,
                            {}});
  }
  s.n_points = std::max<std::int64_t>(n, 0);
  return s;
}

XdmfSnapshot with_geometry(const XdmfSnapshot& state, const XdmfSnapshot& geometry,
                           const std::vector<std::string>& order) {
  if (state.n_points != geometry.n_points)
    throw InputError(state.h5_reference + ": " + std::to_string(state.n_points) +
                     " grains, but its geometry " + geometry.h5_reference + " has " +
                     std::to_string(geometry.n_points));
  XdmfSnapshot out = state;
  out.geometry_reference = geometry.h5_reference;
  out.position_dataset = geometry.position_dataset;
  out.connectivity_dataset = geometry.connectivity_dataset;
  out.connectivity_bytes = geometry.connectivity_bytes;
  out.attributes.clear();
  auto find = [](const XdmfSnapshot& s, const std::string& name) -> const XdmfAttribute* {
    for (const XdmfAttribute& a : s.attributes)
      if (a.name == name)
        return &a;
    return nullptr;
  };
  for (const std::string& name : order) {
    if (const XdmfAttribute* a = find(state, name)) {
      out.attributes.push_back(*a);
    } else if (const XdmfAttribute* g = find(geometry, name)) {
      out.attributes.push_back(*g);
      if (out.attributes.back().h5_reference.empty())
        out.attributes.back().h5_reference = geometry.h5_reference;
    } else {
      throw InputError(state.h5_reference + ": no dataset for the attribute " + name +
                       " in the snapshot or its geometry " + geometry.h5_reference);
    }
  }
  return out;
}

std::string connectivity_dataset_for(const std::string& position_dataset) {
  const std::size_t slash = position_dataset.find_last_of('/');
  return (slash == std::string::npos ? std::string() : position_dataset.substr(0, slash + 1)) +
         "vertex";
}

std::vector<std::int64_t> vertex_connectivity_rows(MPI_Comm comm, std::int64_t n_local) {
  long long mine = n_local, offset = 0;
  MPI_Exscan(&mine, &offset, 1, MPI_LONG_LONG, MPI_SUM, comm);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  if (rank == 0)
    offset = 0; // MPI_Exscan leaves rank 0's result undefined
  std::vector<std::int64_t> rows(static_cast<std::size_t>(n_local));
  for (std::int64_t k = 0; k < n_local; ++k)
    rows[static_cast<std::size_t>(k)] = offset + k;
  return rows;
}

std::string xdmf_snapshot_text(const XdmfSnapshot& snapshot) {
  std::ostringstream xml;
  xml << kHeader;
  grid(xml, snapshot, "    ");
  xml << kFooter;
  return xml.str();
}

std::string xdmf_series_text(const std::vector<XdmfSnapshot>& snapshots) {
  std::ostringstream xml;
  xml << kHeader;
  xml << "    <Grid Name=\"series\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const XdmfSnapshot& s : snapshots)
    grid(xml, s, "      ");
  xml << "    </Grid>\n" << kFooter;
  return xml.str();
}

void write_text_file(MPI_Comm comm, const std::string& path, const std::string& text,
                     bool overwrite) {
  AtomicPath atomic(comm, path, overwrite);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  int status = 0;
  std::string message;
  if (rank == 0) {
    errno = 0;
    std::FILE* out = std::fopen(atomic.tmp_path().c_str(), "wb");
    bool ok = out && std::fwrite(text.data(), 1, text.size(), out) == text.size();
    ok = out && std::fflush(out) == 0 && ok;
    const int saved = errno;
    ok = out && std::fclose(out) == 0 && ok;
    if (!ok) {
      status = 1;
      message = path + ": cannot write file: " + std::strerror(saved ? saved : errno);
    }
  }
  detail::throw_if_root_failed<OutputError>(comm, status, message);
  atomic.commit();
}

void write_xdmf_snapshot(MPI_Comm comm, const std::string& xmf_path, const XdmfSnapshot& snapshot,
                         bool overwrite) {
  write_text_file(comm, xmf_path, xdmf_snapshot_text(snapshot), overwrite);
}

void XdmfSeries::add(const XdmfSnapshot& snapshot) {
  const std::vector<XdmfSnapshot> before = snapshots_;
  // Time order with unique times: a frame of equal time is replaced, later ones stay after it.
  auto at = snapshots_.end();
  if (snapshot.time)
    at = std::find_if(snapshots_.begin(), snapshots_.end(),
                      [&](const XdmfSnapshot& s) { return s.time && *s.time >= *snapshot.time; });
  if (at != snapshots_.end() && *at->time == *snapshot.time)
    *at = snapshot;
  else
    snapshots_.insert(at, snapshot);
  try {
    write_text_file(comm_, path_, xdmf_series_text(snapshots_), overwrite_);
  } catch (...) {
    snapshots_ = before;
    throw;
  }
  overwrite_ = true; // later rewrites replace our own file
}

} // namespace wetpack::io
