// Readers and writers of packings in other tools' formats: LAMMPS text dumps (atom_style
// sphere: id, type, x, y, z, radius; box from `ITEM: BOX BOUNDS`) and plain `x y z r` rows as
// YADE exports them (box given by the user). Positions are shifted so the box's lower corner is
// wetpack's origin (Box: [0, L) periodic in x, y, z, z vertical).
#include "wetpack/geometry/packing_import.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <tuple>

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

/// The three bound lines of an `ITEM: BOX BOUNDS pp pp pp` header `w` (read from `in`, line
/// numbers counted in `lineno`) into lo, hi.
void read_box_bounds(const std::string& path, const std::vector<std::string>& w, std::istream& in,
                     int& lineno, Vec3& lo, Vec3& hi) {
  const std::string where = at(path, lineno);
  if (w.size() != 6)
    throw InputError(where + "only orthogonal boxes 'ITEM: BOX BOUNDS pp pp pp' are supported");
  if (w[3] != "pp" || w[4] != "pp" || w[5] != "pp")
    throw InputError(where + "wetpack's box is periodic in x, y and z; this dump's boundary is '" +
                     w[3] + " " + w[4] + " " + w[5] + "'");
  for (int k = 0; k < 3; ++k) {
    std::string line;
    ++lineno;
    const auto b = std::getline(in, line) ? split_words(line) : std::vector<std::string>{};
    if (b.size() < 2 || !parse_real(b[0], lo[k]) || !parse_real(b[1], hi[k]) || !(hi[k] > lo[k]))
      throw InputError(at(path, lineno) + "expected the box bounds 'lo hi' with hi > lo");
  }
}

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

namespace {

/// The first problem of a parallel read: its file line (INT64_MAX: none) and message.
struct Problem {
  std::int64_t line = std::numeric_limits<std::int64_t>::max();
  std::string what;
  void note(std::int64_t l, const std::string& w) {
    if (l < line) {
      line = l;
      what = w;
    }
  }
};

/// Throws, on every rank, the problem of the lowest line among the ranks' (collective).
void throw_first(MPI_Comm comm, const Problem& p) {
  struct {
    long line; // MPI_LONG_INT: (long, int); long is 64 bits here (LP64)
    int rank;
  } mine{static_cast<long>(p.line), 0}, first{};
  static_assert(sizeof(long) == sizeof(std::int64_t));
  MPI_Comm_rank(comm, &mine.rank);
  MPI_Allreduce(&mine, &first, 1, MPI_LONG_INT, MPI_MINLOC, comm);
  if (first.line == static_cast<long>(std::numeric_limits<std::int64_t>::max()))
    return;
  std::string what = p.what;
  int n = static_cast<int>(what.size());
  MPI_Bcast(&n, 1, MPI_INT, first.rank, comm);
  what.resize(static_cast<std::size_t>(n));
  MPI_Bcast(what.data(), n, MPI_CHAR, first.rank, comm);
  throw InputError(what);
}

/// The headers of one snapshot of a dump (every rank parses all of them).
struct DumpSnapshot {
  std::int64_t timestep_line = 0; ///< its `ITEM: TIMESTEP` line (0: before any)
  std::int64_t n_atoms = -1;
  bool have_box = false;
  Vec3 lo{}, hi{};
  Box box;
  DumpColumns cols;
  std::int64_t atoms_line = -1; ///< its `ITEM: ATOMS` line (-1: none yet)
};

/// One `ITEM:` line of the file: where it is.
struct ItemLine {
  std::int64_t line;
  std::uint64_t offset;
};

} // namespace

ParsedPacking read_packing_lammps(MPI_Comm comm, const std::string& path, const GrainOwner& owner) {
  if (!std::ifstream(path))
    throw InputError(path + ": cannot open packing file (option -packing_file)");
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  // 1. Each rank its share of the lines; their numbers from a scan of the counts.
  std::uint64_t first = 0;
  const std::string text =
      read_my_lines(path, 0, std::filesystem::file_size(path), rank, size, first);
  std::vector<std::size_t> starts; // line starts within text
  for (std::size_t at = 0; at < text.size();) {
    starts.push_back(at);
    const std::size_t end = text.find('\n', at);
    at = end == std::string::npos ? text.size() : end + 1;
  }
  std::int64_t n_lines = static_cast<std::int64_t>(starts.size()), before = 0, total_lines = 0;
  MPI_Exscan(&n_lines, &before, 1, MPI_INT64_T, MPI_SUM, comm);
  if (rank == 0)
    before = 0;
  MPI_Allreduce(&n_lines, &total_lines, 1, MPI_INT64_T, MPI_SUM, comm);
  auto line_text = [&](std::size_t k) {
    const std::size_t b = starts[k];
    std::size_t e = text.find('\n', b);
    if (e == std::string::npos)
      e = text.size();
    std::string line = text.substr(b, e - b);
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    return line;
  };
  // 2. The `ITEM:` lines of every rank, to every rank (a few per snapshot).
  std::vector<long long> mine;
  for (std::size_t k = 0; k < starts.size(); ++k) {
    const auto w = split_words(line_text(k));
    if (!w.empty() && w[0] == "ITEM:") {
      mine.push_back(before + static_cast<long long>(k) + 1);
      mine.push_back(static_cast<long long>(first + starts[k]));
    }
  }
  std::vector<ItemLine> items;
  {
    int n = static_cast<int>(mine.size());
    std::vector<int> counts(static_cast<std::size_t>(size)), displs(static_cast<std::size_t>(size));
    MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
    int sum = 0;
    for (int r = 0; r < size; ++r) {
      displs[static_cast<std::size_t>(r)] = sum;
      sum += counts[static_cast<std::size_t>(r)];
    }
    std::vector<long long> all(static_cast<std::size_t>(sum));
    MPI_Allgatherv(mine.data(), n, MPI_LONG_LONG_INT, all.data(), counts.data(), displs.data(),
                   MPI_LONG_LONG_INT, comm);
    for (std::size_t k = 0; k + 1 < all.size(); k += 2)
      items.push_back({all[k], static_cast<std::uint64_t>(all[k + 1])});
  }
  // 3. Every rank parses every header (the same numbers and the same first problem), reading
  // each item's own lines from the file. An `ITEM:` line that a header owns as its value is
  // not an item (as the line-by-line reading takes it).
  Problem problem;
  std::vector<DumpSnapshot> snaps(1);
  std::vector<std::pair<std::int64_t, std::int64_t>> owned; // [item line, last owned line]
  {
    std::ifstream in(path, std::ios::binary);
    std::int64_t consumed = 0;
    int lineno = 0; // the line being parsed: the item's or one of its value lines
    try {
      for (const ItemLine& it : items) {
        if (it.line <= consumed)
          continue;
        in.clear();
        in.seekg(static_cast<std::streamoff>(it.offset));
        std::string line;
        std::getline(in, line);
        lineno = static_cast<int>(it.line);
        const auto w = split_words(line);
        const std::string where = at(path, lineno);
        std::string next;
        DumpSnapshot& s = snaps.back();
        if (w.size() >= 2 && w[1] == "TIMESTEP") {
          snaps.push_back(DumpSnapshot{});
          snaps.back().timestep_line = it.line;
          ++lineno;
          std::getline(in, next);
        } else if (w.size() == 2 && (w[1] == "UNITS" || w[1] == "TIME")) {
          ++lineno;
          std::getline(in, next);
        } else if (w.size() >= 4 && w[1] == "NUMBER" && w[3] == "ATOMS") {
          ++lineno;
          double n = 0;
          const auto v = std::getline(in, next) ? split_words(next) : std::vector<std::string>{};
          if (v.size() != 1 || !parse_real(v[0], n) || n < 1 || n != std::floor(n))
            throw InputError(at(path, lineno) + "expected the number of atoms");
          s.n_atoms = static_cast<std::int64_t>(n);
        } else if (w.size() >= 3 && w[1] == "BOX" && w[2] == "BOUNDS") {
          read_box_bounds(path, w, in, lineno, s.lo, s.hi);
          s.box.length = s.hi - s.lo;
          s.have_box = true;
        } else if (w.size() >= 2 && w[1] == "ATOMS") {
          if (!s.have_box)
            throw InputError(
                where +
                "no 'ITEM: BOX BOUNDS' header before the atoms; the box is read, never guessed");
          if (s.n_atoms < 0)
            throw InputError(where + "no 'ITEM: NUMBER OF ATOMS' header before the atoms");
          s.cols = dump_columns(w, where);
          s.atoms_line = it.line;
        } else {
          throw InputError(where + "unknown LAMMPS dump item '" +
                           (w.size() > 1 ? w[1] : std::string()) + "'");
        }
        consumed = lineno;
        owned.push_back({it.line, static_cast<std::int64_t>(lineno)});
      }
    } catch (const InputError& e) {
      // Every header problem is at the line being parsed (the message names it).
      const std::int64_t l = lineno;
      const std::string what = e.what();
      problem.note(l, what);
      owned.push_back({std::numeric_limits<std::int64_t>::max(), 0}); // nothing after it
    }
  }
  // 4. Each rank its rows: a line owned by a header is skipped, a line after an `ITEM: ATOMS`
  // (and before the next item) is an atom row of that snapshot, any other non-blank line is
  // a problem.
  const std::size_t n_snap = snaps.size();
  std::vector<std::int64_t> rows_of(n_snap, 0);
  struct IdRecord {
    std::int64_t snap, id, line;
  };
  std::vector<std::vector<char>> id_out(static_cast<std::size_t>(size));
  std::vector<ImportedGrain> last_rows;
  {
    std::size_t item = 0, snap = 0; // the last header at or before the line, its snapshot
    // Snapshot index of each header entry (TIMESTEP starts a new one).
    std::vector<std::size_t> snap_of(owned.size(), 0);
    {
      std::size_t sidx = 0;
      for (std::size_t h = 0; h < owned.size(); ++h) {
        if (sidx + 1 < n_snap && owned[h].first == snaps[sidx + 1].timestep_line)
          ++sidx;
        snap_of[h] = sidx;
      }
    }
    bool have_item = false;
    for (std::size_t k = 0; k < starts.size(); ++k) {
      const std::int64_t l = before + static_cast<std::int64_t>(k) + 1;
      if (l >= problem.line)
        break; // only a problem before the first one found (a header's) can come first
      while (item < owned.size() && owned[item].first <= l) {
        have_item = true;
        snap = snap_of[item];
        ++item;
      }
      if (have_item && l <= owned[item - 1].second)
        continue; // a header line or a value line of one
      const std::string line = line_text(k);
      const auto w = split_words(line);
      if (w.empty())
        continue;
      const DumpSnapshot& s = snaps[snap];
      const bool in_atoms = have_item && owned[item - 1].first == s.atoms_line;
      const std::string where = at(path, static_cast<int>(l));
      if (!in_atoms) {
        problem.note(l, where + "expected an 'ITEM:' line of a LAMMPS text dump");
        break;
      }
      if (static_cast<int>(w.size()) != s.cols.n) {
        problem.note(l, where + "expected " + std::to_string(s.cols.n) +
                            " columns as in 'ITEM: ATOMS'");
        break;
      }
      double v[5];
      const int idx[5] = {s.cols.id, s.cols.x[0], s.cols.x[1], s.cols.x[2], s.cols.radius};
      bool numbers = true;
      for (int c = 0; c < 5 && numbers; ++c)
        if (!parse_real(w[static_cast<std::size_t>(idx[c])], v[c])) {
          problem.note(l, where + "expected a number in column " + std::to_string(idx[c] + 1));
          numbers = false;
        }
      if (!numbers)
        break;
      const double id = v[0];
      if (id != std::floor(id) || id < 1 || id > static_cast<double>(s.n_atoms)) {
        problem.note(l, where + "atom ids must be 1.." + std::to_string(s.n_atoms) + ", each once");
        break;
      }
      const double r = s.cols.diameter ? 0.5 * v[4] : v[4];
      if (!(r > 0)) {
        problem.note(l, where + "radius must be positive");
        break;
      }
      const IdRecord rec{static_cast<std::int64_t>(snap), static_cast<std::int64_t>(id), l};
      const char* b = reinterpret_cast<const char*>(&rec);
      auto& to = id_out[static_cast<std::size_t>(rec.id % size)];
      to.insert(to.end(), b, b + sizeof rec);
      ++rows_of[snap];
      if (snap + 1 == n_snap) {
        Vec3 x;
        for (int c = 0; c < 3; ++c)
          x[c] = s.cols.scaled ? v[c + 1] * s.box.length[c] : v[c + 1] - s.lo[c];
        // periodic box: LAMMPS leaves atoms slightly outside between re-neighbourings
        last_rows.push_back({static_cast<std::int64_t>(id) - 1, s.box.wrap(x), r, l});
      }
    }
  }
  // 5. Each id once per snapshot: the records of id k meet on rank k mod P; a repeat is a
  // problem at its later line.
  {
    std::vector<IdRecord> recs;
    for (const std::vector<char>& in : exchange_bytes(comm, id_out)) {
      const std::size_t at0 = recs.size(), n = in.size() / sizeof(IdRecord);
      recs.resize(at0 + n);
      if (n > 0) // memcpy wants non-null pointers, even for no bytes
        std::memcpy(static_cast<void*>(recs.data() + at0), in.data(), n * sizeof(IdRecord));
    }
    std::sort(recs.begin(), recs.end(), [](const IdRecord& a, const IdRecord& b) {
      return std::tie(a.snap, a.id, a.line) < std::tie(b.snap, b.id, b.line);
    });
    for (std::size_t k = 1; k < recs.size(); ++k)
      if (recs[k].snap == recs[k - 1].snap && recs[k].id == recs[k - 1].id)
        problem.note(recs[k].line,
                     at(path, static_cast<int>(recs[k].line)) + "atom ids must be 1.." +
                         std::to_string(snaps[static_cast<std::size_t>(recs[k].snap)].n_atoms) +
                         ", each once");
  }
  // 6. Each snapshot lists its number of atoms: checked where the next one starts (or at the
  // end of the file).
  MPI_Allreduce(MPI_IN_PLACE, rows_of.data(), static_cast<int>(n_snap), MPI_INT64_T, MPI_SUM, comm);
  for (std::size_t k = 0; k + 1 < n_snap; ++k)
    if (snaps[k].n_atoms >= 0 && rows_of[k] != snaps[k].n_atoms)
      problem.note(snaps[k + 1].timestep_line,
                   at(path, static_cast<int>(snaps[k + 1].timestep_line)) + "the snapshot lists " +
                       std::to_string(rows_of[k]) + " atoms, not " +
                       std::to_string(snaps[k].n_atoms));
  throw_first(comm, problem);
  const DumpSnapshot& last = snaps.back();
  if (!last.have_box)
    throw InputError(path + ": no 'ITEM: BOX BOUNDS' header; the box is read, never guessed");
  if (rows_of.back() == 0)
    throw InputError(path + ": no atoms found");
  if (last.n_atoms >= 0 && rows_of.back() != last.n_atoms)
    throw InputError(at(path, static_cast<int>(total_lines)) + "the snapshot lists " +
                     std::to_string(rows_of.back()) + " atoms, not " +
                     std::to_string(last.n_atoms));
  // 7. The last snapshot's grains to the ranks that keep them, in file order.
  ParsedPacking out;
  out.format = "lammps";
  out.box = last.box;
  out.n_total = last.n_atoms;
  std::vector<std::vector<char>> to(static_cast<std::size_t>(size));
  for (const ImportedGrain& g : last_rows) {
    const int q = owner(g.x.z, out.box);
    if (q < 0 || q >= size)
      continue;
    const char* b = reinterpret_cast<const char*>(&g);
    to[static_cast<std::size_t>(q)].insert(to[static_cast<std::size_t>(q)].end(), b, b + sizeof g);
  }
  for (const std::vector<char>& in : exchange_bytes(comm, to)) {
    const std::size_t at0 = out.grains.size(), n = in.size() / sizeof(ImportedGrain);
    out.grains.resize(at0 + n);
    if (n > 0) // memcpy wants non-null pointers, even for no bytes
      std::memcpy(static_cast<void*>(out.grains.data() + at0), in.data(),
                  n * sizeof(ImportedGrain));
  }
  return out;
}

ParsedPacking read_packing_lammps(const std::string& path, const KeepGrain& keep) {
  return read_packing_lammps(MPI_COMM_SELF, path,
                             [&](double z, const Box& box) { return keep(z, box) ? 0 : -1; });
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
    return read_packing_lammps(comm, path, owner);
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
