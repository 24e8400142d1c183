// Readers and writers of packings in other tools' formats: LAMMPS text dumps (atom_style
// sphere: id, type, x, y, z, radius; box from `ITEM: BOX BOUNDS`) and plain `x y z r` rows as
// YADE exports them (box given by the user). Positions are shifted so the box's lower corner is
// wetpack's origin (Box: [0, L) periodic in x, y, z, z vertical).
#include "wetpack/geometry/packing_import.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"

namespace wetpack::geometry {
namespace {

std::string at(const std::string& path, int lineno) {
  return path + ":" + std::to_string(lineno) + ": ";
}

std::vector<std::string> split_words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> words;
  for (std::string w; in >> w;)
    words.push_back(w);
  return words;
}

/// Parses a finite double; false if `text` is not entirely one number.
bool parse_real(const std::string& text, double& value) {
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return end != text.c_str() && *end == '\0' && std::isfinite(value);
}

/// Column indices of one LAMMPS `ITEM: ATOMS` header.
struct DumpColumns {
  int id = -1, x[3] = {-1, -1, -1}, radius = -1, n = 0;
  bool scaled = false, diameter = false;
};

DumpColumns dump_columns(const std::vector<std::string>& words, const std::string& where) {
  DumpColumns c;
  c.n = static_cast<int>(words.size()) - 2; // after "ITEM:" "ATOMS"
  const char* axes[3][3] = {{"x", "xu", "xs"}, {"y", "yu", "ys"}, {"z", "zu", "zs"}};
  for (int k = 0; k < c.n; ++k) {
    const std::string& w = words[static_cast<std::size_t>(k) + 2];
    if (w == "id")
      c.id = k;
    if (w == "radius" || w == "diameter") {
      c.radius = k;
      c.diameter = w == "diameter";
    }
    for (int a = 0; a < 3; ++a)
      for (int v = 0; v < 3; ++v)
        if (w == axes[a][v]) {
          c.x[a] = k;
          if (v == 2)
            c.scaled = true;
        }
  }
  if (c.id < 0 || c.radius < 0 || c.x[0] < 0 || c.x[1] < 0 || c.x[2] < 0)
    throw InputError(where +
                     "expected 'ITEM: ATOMS' with columns id, x, y, z (or xu/xs ...) and radius "
                     "(atom_style sphere: dump custom ... id type x y z radius)");
  return c;
}

/// Parser state of a LAMMPS dump; one snapshot at a time (a new TIMESTEP starts over).
struct DumpReader {
  DumpReader(const std::string& p, const KeepGrain& k) : path(p), keep(k) {}
  const std::string& path;
  const KeepGrain& keep;
  ParsedPacking out;
  Vec3 lo{}, hi{};
  bool have_box = false;
  std::int64_t n_atoms = -1, n_rows = 0;
  DumpColumns cols;
  bool in_atoms = false;
  std::vector<char> seen;

  void start_snapshot() {
    out.grains.clear();
    out.line.clear();
    have_box = false;
    n_atoms = -1;
    n_rows = 0;
    in_atoms = false;
  }

  void box_header(const std::vector<std::string>& w, std::istream& in, int& lineno) {
    const std::string where = at(path, lineno);
    if (w.size() != 6)
      throw InputError(where + "only orthogonal boxes 'ITEM: BOX BOUNDS pp pp pp' are supported");
    if (w[3] != "pp" || w[4] != "pp" || w[5] != "pp")
      throw InputError(where +
                       "wetpack's box is periodic in x, y and z; this dump's boundary is '" + w[3] +
                       " " + w[4] + " " + w[5] + "'");
    for (int k = 0; k < 3; ++k) {
      std::string line;
      ++lineno;
      const auto b = std::getline(in, line) ? split_words(line) : std::vector<std::string>{};
      if (b.size() < 2 || !parse_real(b[0], lo[k]) || !parse_real(b[1], hi[k]) || !(hi[k] > lo[k]))
        throw InputError(at(path, lineno) + "expected the box bounds 'lo hi' with hi > lo");
    }
    out.box.length = hi - lo;
    have_box = true;
  }

  void atom_row(const std::string& line, int lineno) {
    const std::string where = at(path, lineno);
    const auto w = split_words(line);
    if (static_cast<int>(w.size()) != cols.n)
      throw InputError(where + "expected " + std::to_string(cols.n) +
                       " columns as in 'ITEM: ATOMS'");
    double v[5];
    const int idx[5] = {cols.id, cols.x[0], cols.x[1], cols.x[2], cols.radius};
    for (int k = 0; k < 5; ++k)
      if (!parse_real(w[static_cast<std::size_t>(idx[k])], v[k]))
        throw InputError(where + "expected a number in column " + std::to_string(idx[k] + 1));
    const double id = v[0];
    if (id != std::floor(id) || id < 1 || id > static_cast<double>(n_atoms) ||
        seen[static_cast<std::size_t>(id - 1)])
      throw InputError(where + "atom ids must be 1.." + std::to_string(n_atoms) + ", each once");
    seen[static_cast<std::size_t>(id - 1)] = 1;
    const double r = cols.diameter ? 0.5 * v[4] : v[4];
    if (!(r > 0))
      throw InputError(where + "radius must be positive");
    Vec3 x;
    for (int k = 0; k < 3; ++k)
      x[k] = cols.scaled ? v[k + 1] * out.box.length[k] : v[k + 1] - lo[k];
    x = out.box.wrap(
        x); // periodic box: LAMMPS leaves atoms slightly outside between re-neighbourings
    if (keep(x.z, out.box)) {
      out.grains.push_back({static_cast<std::int64_t>(id) - 1, x, r});
      out.line.push_back(lineno);
    }
    ++n_rows;
  }

  /// One `ITEM:` line (and the lines it owns other than atom rows).
  void item(const std::vector<std::string>& w, std::istream& in, int& lineno) {
    const std::string where = at(path, lineno);
    std::string next;
    if (w.size() >= 2 && w[1] == "TIMESTEP") {
      finish_snapshot(lineno);
      start_snapshot();
      ++lineno;
      std::getline(in, next);
    } else if (w.size() == 2 && (w[1] == "UNITS" || w[1] == "TIME")) {
      ++lineno; // dump_modify units/time yes: one value line, not needed here
      std::getline(in, next);
    } else if (w.size() >= 4 && w[1] == "NUMBER" && w[3] == "ATOMS") {
      ++lineno;
      double n = 0;
      const auto v = std::getline(in, next) ? split_words(next) : std::vector<std::string>{};
      if (v.size() != 1 || !parse_real(v[0], n) || n < 1 || n != std::floor(n))
        throw InputError(at(path, lineno) + "expected the number of atoms");
      n_atoms = static_cast<std::int64_t>(n);
      seen.assign(static_cast<std::size_t>(n_atoms), 0);
    } else if (w.size() >= 3 && w[1] == "BOX" && w[2] == "BOUNDS") {
      box_header(w, in, lineno);
    } else if (w.size() >= 2 && w[1] == "ATOMS") {
      if (!have_box)
        throw InputError(
            where +
            "no 'ITEM: BOX BOUNDS' header before the atoms; the box is read, never guessed");
      if (n_atoms < 0)
        throw InputError(where + "no 'ITEM: NUMBER OF ATOMS' header before the atoms");
      cols = dump_columns(w, where);
      in_atoms = true;
    } else {
      throw InputError(where + "unknown LAMMPS dump item '" +
                       (w.size() > 1 ? w[1] : std::string()) + "'");
    }
  }

  void finish_snapshot(int lineno) const {
    if (n_atoms >= 0 && n_rows != n_atoms)
      throw InputError(at(path, lineno) + "the snapshot lists " + std::to_string(n_rows) +
                       " atoms, not " + std::to_string(n_atoms));
  }
};

/// Writes the rows of every rank, in rank order, through one file (collective); `header` and
/// `row` print to the open file.
void write_in_rank_order(MPI_Comm comm, const std::string& path, bool overwrite,
                         const std::function<void(std::FILE*, long long)>& header,
                         const std::vector<ImportedGrain>& owned,
                         const std::function<void(std::FILE*, const ImportedGrain&)>& row) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  long long n = static_cast<long long>(owned.size()), total = 0;
  MPI_Allreduce(&n, &total, 1, MPI_LONG_LONG, MPI_SUM, comm);
  require_collective(comm, overwrite || !std::filesystem::exists(path),
                     path + ": exists; refusing to overwrite it");
  const std::string tmp = path + ".tmp";
  bool ok = true;
  for (int r = 0; r < size; ++r) {
    if (r == rank) {
      std::FILE* f = std::fopen(tmp.c_str(), r == 0 ? "w" : "a");
      ok = f != nullptr;
      if (f) {
        if (r == 0)
          header(f, total);
        for (const auto& g : owned)
          row(f, g);
        ok = std::fclose(f) == 0;
      }
    }
    MPI_Barrier(comm);
  }
  require_collective(comm, ok, path + ": cannot write the packing (option -packing_export)");
  if (rank == 0)
    std::filesystem::rename(tmp, path);
  MPI_Barrier(comm);
}

} // namespace

PackingFormatOptions read_packing_format_options(OptionReader& opts,
                                                 const std::string& import_file) {
  PackingFormatOptions o;
  opts.section("Packing");
  o.import_format = opts.choice(
      "packing_file_format", "auto", {"auto", "csv", "lammps", "xyzr"},
      "format of -packing_file (auto: LAMMPS dump, wetpack CSV or x y z r from the content)");
  o.export_format = opts.choice(
      "packing_export_format", "auto", {"auto", "csv", "lammps", "xyzr"},
      "format of -packing_export (auto: .dump/.lammpstrj LAMMPS, .xyzr/.txt x y z r, else CSV)");
  const auto b =
      opts.reals("packing_box", {}, "length",
                 "box of an x y z r packing: LX,LY,LZ (from the origin) or xlo,ylo,zlo,xhi,yhi,zhi",
                 Range::any());
  if (!b.empty()) {
    if (b.size() != 3 && b.size() != 6)
      throw InputError("option -packing_box needs LX,LY,LZ or xlo,ylo,zlo,xhi,yhi,zhi");
    const Vec3 lo = b.size() == 6 ? Vec3{b[0], b[1], b[2]} : Vec3{0, 0, 0};
    const Vec3 hi = b.size() == 6 ? Vec3{b[3], b[4], b[5]} : Vec3{b[0], b[1], b[2]};
    for (int k = 0; k < 3; ++k)
      if (!(hi[k] > lo[k]))
        throw InputError("option -packing_box: every side must have positive length");
    o.box_bounds = std::make_pair(lo, hi);
  }
  if (import_file.empty()) {
    if (o.box_bounds)
      throw InputError("option -packing_box needs -packing_file (an x y z r packing)");
    return o;
  }
  if (!std::filesystem::exists(import_file))
    throw InputError(import_file + ": cannot open packing file (option -packing_file)");
  const std::string fmt =
      o.import_format == "auto" ? detect_packing_format(import_file) : o.import_format;
  if (fmt == "xyzr" && !o.box_bounds)
    throw InputError(import_file +
                     ": an x y z r packing has no box; give it with -packing_box LX,LY,LZ");
  if (fmt != "xyzr" && o.box_bounds)
    throw InputError("option -packing_box: " + import_file + " is a " + fmt +
                     " packing, whose box is read from the file");
  return o;
}

std::string detect_packing_format(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw InputError(path + ": cannot open packing file (option -packing_file)");
  std::string line;
  for (int lineno = 0; lineno < 1000 && std::getline(in, line); ++lineno) {
    const auto w = split_words(line);
    if (w.empty())
      continue;
    if (w[0] == "ITEM:")
      return "lammps";
    if ((w[0] == "#" && w.size() > 1 && w[1] == "box") || line.rfind("x,y,z,radius", 0) == 0)
      return "csv";
    if (w[0][0] != '#')
      return line.find(',') != std::string::npos ? "csv" : "xyzr";
  }
  return "csv";
}

std::string export_format_for(const std::string& path, const std::string& requested) {
  if (requested != "auto")
    return requested;
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".dump" || ext == ".lammpstrj" || ext == ".lammps")
    return "lammps";
  if (ext == ".xyzr" || ext == ".txt")
    return "xyzr";
  return "csv";
}

ParsedPacking read_packing_lammps(const std::string& path, const KeepGrain& keep) {
  std::ifstream in(path);
  if (!in)
    throw InputError(path + ": cannot open packing file (option -packing_file)");
  DumpReader r(path, keep);
  r.out.format = "lammps";
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    const auto w = split_words(line);
    if (w.empty())
      continue;
    if (w[0] == "ITEM:") {
      r.in_atoms = false;
      r.item(w, in, lineno);
    } else if (r.in_atoms) {
      r.atom_row(line, lineno);
    } else {
      throw InputError(at(path, lineno) + "expected an 'ITEM:' line of a LAMMPS text dump");
    }
  }
  if (!r.have_box)
    throw InputError(path + ": no 'ITEM: BOX BOUNDS' header; the box is read, never guessed");
  if (r.n_rows == 0)
    throw InputError(path + ": no atoms found");
  r.finish_snapshot(lineno);
  r.out.n_total = r.n_atoms;
  return r.out;
}

ParsedPacking read_packing_xyzr(MPI_Comm comm, const std::string& path, const Vec3& lo,
                                const Vec3& hi, const GrainOwner& owner) {
  if (!std::ifstream(path))
    throw InputError(path + ": cannot open packing file (option -packing_file)");
  ParsedPacking out;
  out.format = "xyzr";
  out.box.length = hi - lo;
  const Box& box = out.box;
  const RowParser row = [&](const std::string& line, bool& skip, Vec3& x, double& radius) {
    const auto w = split_words(line);
    skip = w.empty() || w[0][0] == '#';
    if (skip)
      return std::string();
    double v[4];
    if (w.size() != 4 || !parse_real(w[0], v[0]) || !parse_real(w[1], v[1]) ||
        !parse_real(w[2], v[2]) || !parse_real(w[3], v[3]))
      return std::string("expected four numbers 'x y z r'");
    if (!(v[3] > 0))
      return std::string("radius must be positive");
    x = Vec3{v[0], v[1], v[2]};
    for (int k = 0; k < 3; ++k)
      if (x[k] < lo[k] || x[k] > hi[k])
        return std::string("grain outside the box given by -packing_box");
    x = box.wrap(x - lo);
    radius = v[3];
    return std::string();
  };
  out.grains = read_rows_parallel(comm, path, 0, 0, row, out.n_total,
                                  [&](double z) { return owner(z, box); });
  return out;
}

ParsedPacking read_packing_xyzr(const std::string& path, const Vec3& lo, const Vec3& hi,
                                const KeepGrain& keep) {
  return read_packing_xyzr(MPI_COMM_SELF, path, lo, hi,
                           [&](double z, const Box& box) { return keep(z, box) ? 0 : -1; });
}

ParsedPacking read_packing_file(MPI_Comm comm, const std::string& path,
                                const PackingFormatOptions& options, const GrainOwner& owner) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  const KeepGrain keep = [&](double z, const Box& box) { return owner(z, box) == rank; };
  const std::string fmt =
      options.import_format == "auto" ? detect_packing_format(path) : options.import_format;
  if (fmt == "lammps")
    return read_packing_lammps(path, keep);
  if (fmt == "xyzr") {
    if (!options.box_bounds)
      throw InputError(path +
                       ": an x y z r packing has no box; give it with -packing_box LX,LY,LZ");
    return read_packing_xyzr(comm, path, options.box_bounds->first, options.box_bounds->second,
                             owner);
  }
  ParsedPacking out;
  out.format = "csv";
  // read_packing_csv reads the box into out.box before the first grain.
  out.grains = read_packing_csv(comm, path, out.box, out.n_total,
                                [&](double z) { return owner(z, out.box); });
  return out;
}

void write_packing_file(MPI_Comm comm, const std::string& path, const std::string& format,
                        const Box& box, const std::vector<ImportedGrain>& owned, bool overwrite) {
  if (format == "csv")
    return write_packing_csv(comm, path, box, owned, overwrite);
  const Vec3 L = box.length;
  if (format == "lammps") {
    write_in_rank_order(
        comm, path, overwrite,
        [&](std::FILE* f, long long n) {
          std::fprintf(f,
                       "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n%lld\nITEM: BOX BOUNDS pp pp pp\n"
                       "0 %.17g\n0 %.17g\n0 %.17g\nITEM: ATOMS id type x y z radius\n",
                       n, L.x, L.y, L.z);
        },
        owned,
        [](std::FILE* f, const ImportedGrain& g) {
          std::fprintf(f, "%lld 1 %.17g %.17g %.17g %.17g\n", static_cast<long long>(g.id + 1),
                       g.x.x, g.x.y, g.x.z, g.radius);
        });
  } else if (format == "xyzr") {
    write_in_rank_order(
        comm, path, overwrite,
        [&](std::FILE* f, long long n) {
          std::fprintf(f,
                       "#format x_y_z_r\n# wetpack: %lld grains in the periodic box [0,%.17g) x "
                       "[0,%.17g) x [0,%.17g); "
                       "read back with -packing_box %.17g,%.17g,%.17g\n",
                       n, L.x, L.y, L.z, L.x, L.y, L.z);
        },
        owned,
        [](std::FILE* f, const ImportedGrain& g) {
          std::fprintf(f, "%.17g %.17g %.17g %.17g\n", g.x.x, g.x.y, g.x.z, g.radius);
        });
  } else {
    throw InputError("option -packing_export_format: unknown format '" + format + "'");
  }
}

} // namespace wetpack::geometry
