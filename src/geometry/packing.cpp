// Packing options, size distributions, box sizing and CSV import/export (MODEL.md §1).
#include "wetpack/geometry/packing.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "wetpack/core/collective.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/core/petsc_error.hpp"

namespace wetpack::geometry {

PackingParams read_packing_params(OptionReader& opts) {
  PackingParams p;
  opts.section("Packing");
  p.n_grains = opts.integer("packing_n", 2500, "number of grains", IntRange{1, 1000000000});
  p.distribution = opts.choice("packing_distribution", "uniform", {"uniform", "lognormal", "sieve"},
                               "grain radius distribution");
  p.radius_min =
      opts.real("packing_radius_min", 0.475, "length", "smallest grain radius", Range::positive());
  p.radius_max =
      opts.real("packing_radius_max", 0.525, "length", "largest grain radius", Range::positive());
  p.lognormal_median = opts.real("packing_lognormal_median", 0.5, "length",
                                 "median radius of the lognormal distribution", Range::positive());
  p.lognormal_sigma =
      opts.real("packing_lognormal_sigma", 0.2, "",
                "standard deviation of ln(radius), lognormal distribution", Range::positive());
  p.sieve_file = opts.text("packing_sieve_file", "",
                           "sieve curve CSV 'diameter,passing' (cumulative mass fraction)");
  p.porosity = opts.real("packing_porosity", 0.37, "", "target porosity 1 - V_grains/V_box",
                         Range::open_unit());
  auto aspect = opts.reals("packing_aspect", {2.0, 1.0, 8.3333}, "", "box shape x:y:z (z vertical)",
                           Range::positive());
  p.seed = static_cast<std::uint64_t>(
      opts.integer("seed", 1, "random seed of the packing",
                   IntRange{0, std::numeric_limits<std::int64_t>::max()}));
  p.import_file = opts.text("packing_file", "",
                            "import a packing (x,y,z,radius CSV with '# box LX LY LZ') "
                            "instead of generating one");
  p.insertion_solid_fraction = opts.real("packing_insertion_fraction", 0.24, "",
                                         "solid fraction of the random insertion before compaction",
                                         Range{0.0, 0.35, true, true});

  if (p.n_grains <= 0)
    throw InputError("option -packing_n must be positive (got " + std::to_string(p.n_grains) + ")");
  if (!(p.radius_min > 0.0))
    throw InputError("option -packing_radius_min must be positive");
  if (!(p.radius_max >= p.radius_min))
    throw InputError("option -packing_radius_max (" + std::to_string(p.radius_max) +
                     ") is below -packing_radius_min (" + std::to_string(p.radius_min) + ")");
  if (p.distribution == "sieve" && !p.sieve_file.empty() && !opts.was_set("packing_radius_min") &&
      !opts.was_set("packing_radius_max")) {
    // The curve gives the size range: radii from half its smallest to half its largest sieve.
    const auto curve = read_sieve_curve(p.sieve_file);
    p.radius_min = 0.5 * curve.front().first;
    p.radius_max = 0.5 * curve.back().first;
  }
  if (p.radius_max > 10.0 * p.radius_min * (1 + 1e-12))
    throw InputError(
        "options -packing_radius_min/-packing_radius_max: size ratio above 10 is not supported");
  if (aspect.size() != 3 || *std::min_element(aspect.begin(), aspect.end()) <= 0.0)
    throw InputError("option -packing_aspect needs three positive numbers x,y,z");
  p.aspect = {aspect[0], aspect[1], aspect[2]};
  if (p.distribution == "lognormal" && !(p.lognormal_sigma > 0.0 && p.lognormal_median > 0.0))
    throw InputError(
        "options -packing_lognormal_median and -packing_lognormal_sigma must be positive");
  if (p.distribution == "sieve" && p.sieve_file.empty())
    throw InputError("option -packing_distribution sieve needs -packing_sieve_file");
  // Nearly equal spheres cannot pack denser than random close packing, nor stay stable much
  // looser; wide distributions pack denser (small grains fill the voids).
  const double ratio = p.radius_max / p.radius_min;
  const double densest = ratio < 1.5 ? 0.355 : (ratio < 3.0 ? 0.30 : 0.22);
  if (p.import_file.empty() && !(p.porosity > densest && p.porosity < 0.6))
    throw InputError("option -packing_porosity " + std::to_string(p.porosity) +
                     " cannot be reached by this size distribution (needs " +
                     std::to_string(densest) + " < porosity < 0.6)");
  if (!(p.insertion_solid_fraction > 0.0 && p.insertion_solid_fraction < 0.35))
    throw InputError("option -packing_insertion_fraction must lie in (0, 0.35)");
  return p;
}

std::vector<std::pair<double, double>> read_sieve_curve(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw InputError(path + ": cannot open sieve curve (option -packing_sieve_file)");
  std::vector<std::pair<double, double>> table;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#' || std::isalpha(static_cast<unsigned char>(line[0])))
      continue;
    double d = 0, f = 0;
    char comma = 0;
    std::istringstream row(line);
    if (!(row >> d >> comma >> f) || comma != ',' || d <= 0 || f < 0 || f > 1 ||
        (!table.empty() && (d <= table.back().first || f < table.back().second)))
      throw InputError(path + ":" + std::to_string(lineno) +
                       ": expected 'diameter,passing' with both rising and passing in [0,1]");
    table.emplace_back(d, f);
  }
  if (table.size() < 2 || table.front().second > 0.0 || table.back().second < 1.0)
    throw InputError(path + ": a sieve curve needs at least two rows, passing from 0 to 1");
  return table;
}

double grain_radius(const PackingParams& p, std::int64_t id,
                    const std::vector<std::pair<double, double>>& sieve) {
  return radius_from_hash(p, splitmix64(p.seed * 0x100000001b3ULL ^ static_cast<std::uint64_t>(id)),
                          sieve);
}

double radius_from_hash(const PackingParams& p, std::uint64_t h1,
                        const std::vector<std::pair<double, double>>& sieve) {
  const double u = unit_real(h1);
  if (p.distribution == "uniform")
    return p.radius_min + u * (p.radius_max - p.radius_min);
  if (p.distribution == "lognormal") {
    // Box–Muller with a second independent draw; clipped to [radius_min, radius_max].
    const double u2 = unit_real(splitmix64(h1));
    const double z = std::sqrt(-2.0 * std::log(1.0 - u)) * std::cos(2.0 * std::numbers::pi * u2);
    return std::clamp(p.lognormal_median * std::exp(p.lognormal_sigma * z), p.radius_min,
                      p.radius_max);
  }
  // Sieve: the curve is a cumulative mass fraction; a grain of diameter d weighs ∝ d³, so the
  // number distribution has density ∝ (dF/dd)/d³. Draw a mass fraction, invert piecewise-linear,
  // then correct to number frequency by rejection on 1/d³ (deterministic: hash chain).
  const double d_min = sieve.front().first;
  std::uint64_t h = h1;
  for (int attempt = 0; attempt < 10000; ++attempt) {
    const double f = unit_real(h);
    h = splitmix64(h);
    std::size_t k = 1;
    while (k + 1 < sieve.size() && sieve[k].second < f)
      ++k;
    const auto [d0, f0] = sieve[k - 1];
    const auto [d1, f1] = sieve[k];
    const double d = f1 > f0 ? d0 + (f - f0) / (f1 - f0) * (d1 - d0) : d1;
    const double accept = std::pow(d_min / d, 3.0);
    if (unit_real(h) < accept)
      return std::clamp(0.5 * d, p.radius_min, p.radius_max);
    h = splitmix64(h);
  }
  return std::clamp(0.5 * d_min, p.radius_min, p.radius_max);
}

Box box_for_porosity(double solid_volume, double porosity, const Vec3& aspect) {
  const double volume = solid_volume / (1.0 - porosity);
  const double scale = std::cbrt(volume / (aspect.x * aspect.y * aspect.z));
  Box box;
  box.length = scale * aspect;
  return box;
}

void check_box_size(const Box& box, double mean_diameter, const std::string& what) {
  const double smallest = std::min({box.length.x, box.length.y, box.length.z});
  if (smallest < 4.0 * mean_diameter)
    throw InputError(what + ": box side " + std::to_string(smallest) +
                     " is under 4 mean diameters (" + std::to_string(4.0 * mean_diameter) +
                     "); a cell would meet its own periodic image");
}

namespace {

/// The comment lines, the `# box` line and the `x,y,z,radius` header at the start of a packing
/// CSV: the box, the byte offset where the data rows begin and the header's line number.
struct CsvHead {
  Box box;
  std::uint64_t data_begin = 0;
  std::int64_t header_line = 0;
};

CsvHead read_csv_head(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path + ": cannot open packing file (option -packing_file)");
  CsvHead h;
  bool have_box = false;
  std::string line;
  while (std::getline(in, line)) {
    ++h.header_line;
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    if (line.empty())
      continue;
    const std::string where = path + ":" + std::to_string(h.header_line) + ": ";
    if (line[0] == '#') {
      std::istringstream row(line.substr(1));
      std::string word;
      if (row >> word && word == "box") {
        if (!(row >> h.box.length.x >> h.box.length.y >> h.box.length.z) || h.box.length.x <= 0 ||
            h.box.length.y <= 0 || h.box.length.z <= 0)
          throw InputError(where + "expected '# box LX LY LZ' with positive lengths");
        have_box = true;
      }
      continue;
    }
    if (line.rfind("x,y,z,radius", 0) != 0)
      throw InputError(where + "expected the header 'x,y,z,radius'");
    if (!have_box)
      throw InputError(where + "the box line '# box LX LY LZ' must come first");
    h.data_begin = static_cast<std::uint64_t>(in.tellg());
    if (in.eof()) // the header was the last line, without a newline
      h.data_begin = std::filesystem::file_size(path);
    return h;
  }
  throw InputError(path + ": no grains found");
}

/// One data row "x,y,z,radius" (its line without the newline): "" and the values, or the
/// problem (without the "path:line: " prefix).
std::string parse_csv_row(const char* s, const Box& box, double v[4]) {
  static const char* column[4] = {"x", "y", "z", "radius"};
  const char* const row = s;
  char* end = nullptr;
  for (int k = 0; k < 4; ++k) {
    v[k] = std::strtod(s, &end);
    if (end == s || (k < 3 && *end != ','))
      return "expected four numbers 'x,y,z,radius'";
    if (!std::isfinite(v[k]))
      return std::string(column[k]) + " is not a finite number (" +
             std::string(s, static_cast<const char*>(end)) + ")";
    s = end + (k < 3 ? 1 : 0);
  }
  while (*s == ' ' || *s == '\t')
    ++s;
  if (*s != '\0')
    return "expected four numbers 'x,y,z,radius'";
  if (v[3] <= 0) {
    const std::string text(row);
    return "radius " + text.substr(text.rfind(',') + 1) + " is not positive";
  }
  for (int k = 0; k < 3; ++k)
    if (v[k] < 0.0 || v[k] > box.length[k])
      return "grain outside the box";
  return {};
}

} // namespace

/// This rank's whole lines of the data bytes [begin, size): those that start in its
/// 1/P share of the bytes. Returns the text and sets `first` to its offset in the file.
std::string read_my_lines(const std::string& path, std::uint64_t begin, std::uint64_t size,
                          int rank, int ranks, std::uint64_t& first) {
  std::ifstream in(path, std::ios::binary);
  const std::uint64_t span = size - begin;
  // A line belongs to the share its first byte lies in; the share of rank r starts at the
  // first line start at or after its nominal start.
  auto line_start_at_or_after = [&](std::uint64_t at) -> std::uint64_t {
    if (at <= begin)
      return begin;
    if (at >= size)
      return size;
    in.clear();
    in.seekg(static_cast<std::streamoff>(at - 1));
    std::string rest;
    std::getline(in, rest); // up to the end of the line holding byte at - 1
    if (!in || in.eof())
      return size;
    return static_cast<std::uint64_t>(in.tellg());
  };
  const auto nominal = [&](int r) {
    return begin + static_cast<std::uint64_t>(
                       (static_cast<unsigned __int128>(span) * static_cast<unsigned>(r)) /
                       static_cast<unsigned>(ranks));
  };
  first = line_start_at_or_after(nominal(rank));
  const std::uint64_t last = line_start_at_or_after(nominal(rank + 1));
  std::string text(last > first ? last - first : 0, '\0');
  in.clear();
  in.seekg(static_cast<std::streamoff>(first));
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  return text;
}

std::vector<ImportedGrain> read_rows_parallel(MPI_Comm comm, const std::string& path,
                                              std::uint64_t data_begin, std::int64_t header_lines,
                                              const RowParser& parse, std::int64_t& n_total,
                                              const std::function<int(double)>& owner) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  // Each rank reads its share of the rows; line numbers and grain ids follow from scans of the
  // counts before it.
  std::uint64_t first = 0;
  const std::string text =
      read_my_lines(path, data_begin, std::filesystem::file_size(path), rank, size, first);
  std::int64_t counts[2] = {0, 0}, before[2] = {0, 0}; // lines, rows
  for (char c : text)
    counts[0] += c == '\n';
  if (!text.empty() && text.back() != '\n')
    ++counts[0];
  struct Row {
    Vec3 x;
    double radius;
    std::int64_t line;
  };
  std::vector<Row> rows;
  std::string problem;
  {
    std::int64_t lines_before = 0;
    MPI_Exscan(&counts[0], &lines_before, 1, MPI_INT64_T, MPI_SUM, comm);
    std::int64_t lineno = header_lines + (rank == 0 ? 0 : lines_before);
    std::string line;
    for (std::size_t at = 0; at < text.size() && problem.empty();) {
      std::size_t end = text.find('\n', at);
      if (end == std::string::npos)
        end = text.size();
      line.assign(text, at, end - at);
      at = end + 1;
      ++lineno;
      if (!line.empty() && line.back() == '\r')
        line.pop_back();
      Row row{};
      bool skip = false;
      if (std::string e = parse(line, skip, row.x, row.radius); !e.empty()) {
        problem = path + ":" + std::to_string(lineno) + ": " + e;
        break;
      }
      if (skip)
        continue;
      row.line = lineno;
      rows.push_back(row);
    }
  }
  // The first problem in the file is on the lowest rank that has one.
  if (const std::string e = collective_failure(comm, problem.empty(), problem); !e.empty())
    throw InputError(e);
  counts[1] = static_cast<std::int64_t>(rows.size());
  MPI_Exscan(&counts[1], &before[1], 1, MPI_INT64_T, MPI_SUM, comm);
  if (rank == 0)
    before[1] = 0;
  MPI_Allreduce(&counts[1], &n_total, 1, MPI_INT64_T, MPI_SUM, comm);
  if (n_total == 0)
    throw InputError(path + ": no grains found");
  // Each grain to the rank that keeps it, in row (id) order there.
  std::vector<std::vector<char>> out(static_cast<std::size_t>(size));
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const int q = owner(rows[k].x.z);
    if (q < 0 || q >= size)
      continue; // nobody keeps it
    const ImportedGrain g{before[1] + static_cast<std::int64_t>(k), rows[k].x, rows[k].radius,
                          rows[k].line};
    const char* b = reinterpret_cast<const char*>(&g);
    out[static_cast<std::size_t>(q)].insert(out[static_cast<std::size_t>(q)].end(), b,
                                            b + sizeof g);
  }
  std::vector<ImportedGrain> grains;
  for (const std::vector<char>& in : exchange_bytes(comm, out)) { // in rank, so in row order
    const std::size_t n = in.size() / sizeof(ImportedGrain);
    const std::size_t at = grains.size();
    grains.resize(at + n);
    if (n > 0) // memcpy wants non-null pointers, even for no bytes
      std::memcpy(static_cast<void*>(grains.data() + at), in.data(), n * sizeof(ImportedGrain));
  }
  return grains;
}

std::vector<ImportedGrain> read_packing_csv(MPI_Comm comm, const std::string& path, Box& box,
                                            std::int64_t& n_total,
                                            const std::function<int(double)>& owner) {
  // Every rank reads the head (the same few lines, so the same error), then its rows.
  const CsvHead head = read_csv_head(path);
  box = head.box;
  const RowParser row = [&box](const std::string& line, bool& skip, Vec3& x, double& radius) {
    skip = line.empty() || line[0] == '#';
    if (skip)
      return std::string();
    double v[4];
    if (std::string e = parse_csv_row(line.c_str(), box, v); !e.empty())
      return e;
    x = box.wrap({v[0], v[1], v[2]});
    radius = v[3];
    return std::string();
  };
  return read_rows_parallel(comm, path, head.data_begin, head.header_line, row, n_total, owner);
}

std::vector<ImportedGrain> read_packing_csv(const std::string& path, Box& box,
                                            std::int64_t& n_total,
                                            const std::function<bool(double)>& keep) {
  return read_packing_csv(MPI_COMM_SELF, path, box, n_total,
                          [&](double z) { return keep(z) ? 0 : -1; });
}

namespace {

/// Appends this rank's rows (and, on rank 0, the header) to `target`; "" or errno's text.
std::string append_rows(const std::string& target, bool first, const Box& box, long long total,
                        const std::vector<ImportedGrain>& owned) {
  errno = 0;
  std::FILE* f = std::fopen(target.c_str(), first ? "w" : "a");
  if (!f)
    return target + ": cannot write: " + std::strerror(errno);
  bool ok = true;
  if (first)
    ok = std::fprintf(
             f, "# box %.17g %.17g %.17g periodic xyz; z vertical; %lld grains\nx,y,z,radius\n",
             box.length.x, box.length.y, box.length.z, total) > 0;
  for (std::size_t k = 0; ok && k < owned.size(); ++k)
    ok = std::fprintf(f, "%.17g,%.17g,%.17g,%.17g\n", owned[k].x.x, owned[k].x.y, owned[k].x.z,
                      owned[k].radius) > 0;
  ok = std::fflush(f) == 0 && ok;
  const int saved = errno;
  ok = std::fclose(f) == 0 && ok;
  if (ok)
    return {};
  return target + ": cannot write: " + std::strerror(saved ? saved : errno);
}

} // namespace

void write_packing_csv(MPI_Comm comm, const std::string& path, const Box& box,
                       const std::vector<ImportedGrain>& owned, bool overwrite) {
  namespace fs = std::filesystem;
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  long long n = static_cast<long long>(owned.size()), total = 0;
  MPI_Allreduce(&n, &total, 1, MPI_LONG_LONG, MPI_SUM, comm);
  std::error_code ec;
  const auto status = fs::status(path, ec);
  // A device or FIFO (/dev/null, /dev/full, a pipe) is written in place: never renamed over.
  const bool special =
      fs::exists(status) && !fs::is_regular_file(status) && !fs::is_directory(status);
  require_collective(comm, overwrite || special || !fs::exists(status),
                     path + ": exists; refusing to overwrite it");
  const std::string target = special ? path : path + ".tmp";
  // Every rank takes its turn and reaches every barrier even after a failure, so a rank that
  // cannot write stops the others with its message instead of leaving them waiting.
  std::string problem;
  for (int r = 0; r < size; ++r) {
    if (r == rank && problem.empty())
      problem = append_rows(target, r == 0, box, total, owned);
    problem = collective_failure(comm, problem.empty(), problem);
  }
  if (problem.empty() && rank == 0 && !special) {
    fs::rename(target, path, ec);
    if (ec)
      problem = path + ": cannot rename " + target + " onto it: " + ec.message();
  }
  problem = collective_failure(comm, problem.empty(), problem);
  if (!problem.empty()) {
    if (rank == 0 && !special)
      fs::remove(target, ec);
    throw OutputError(problem);
  }
}

} // namespace wetpack::geometry
