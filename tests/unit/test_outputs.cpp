// Unit tests of issue 14's output pieces: XDMF connectivity text and a series with unique,
// increasing times; the run summary's loop numbers on a loop whose area and values are known in
// closed form; the LAMMPS dump and x y z r readers (box from the header, shifted to the origin;
// refusals name the file and line); the user's own material options.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "support/scoped_options.hpp"
#include "wetpack/core/error.hpp"
#include "wetpack/geometry/packing_import.hpp"
#include "wetpack/io/xdmf.hpp"
#include "wetpack/scene/material_output.hpp"
#include "wetpack/scene/run_summary.hpp"

namespace fs = std::filesystem;
using namespace wetpack;

namespace {

std::string temp_path(const std::string& name) {
  return (fs::temp_directory_path() /
          ("wetpack_test_outputs_" + std::to_string(getpid()) + "_" + name))
      .string();
}

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = temp_path(name);
  std::ofstream(path) << text;
  return path;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string input_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

const geometry::KeepGrain keep_all = [](double, const geometry::Box&) { return true; };

/// Records of a scan in steps of 0.05: wetting 0.55→0.8 (cycle 0) and 0.25→0.8 (cycle 1) with
/// ψ̄ = 8 − 10 S, drainage 0.75→0.2 with ψ̄ = 10 − 10 S. Each branch starts at the turning
/// point (the previous branch's last record), so the loop area is 2 · 0.6 less the two first
/// segments' jumps of 2 · 0.05 / 2 each: 1.2 − 0.1 = 1.1.
std::vector<scene::StepRecord> synthetic_scan() {
  std::vector<scene::StepRecord> r;
  auto add = [&](int dir, int cycle, double S, double psi) {
    scene::StepRecord x;
    x.phase = dir > 0 ? transport::Phase::Wetting : transport::Phase::Drainage;
    x.cycle = cycle;
    x.Sr = S;
    x.psi_bar = psi;
    x.time = static_cast<double>(r.size());
    x.dt = r.empty() ? 0.0 : 1.0; // the first record is the starting state
    x.snes_its = 3;
    x.ksp_its = 10;
    r.push_back(x);
  };
  for (int k = 11; k <= 16; ++k)
    add(+1, 0, k / 20.0, 8 - 10 * (k / 20.0));
  for (int k = 15; k >= 4; --k)
    add(-1, 1, k / 20.0, 10 - 10 * (k / 20.0));
  for (int k = 5; k <= 16; ++k)
    add(+1, 1, k / 20.0, 8 - 10 * (k / 20.0));
  return r;
}

} // namespace

TEST_CASE("outputs: XDMF Polyvertex topology carries its connectivity", "[outputs][xdmf]") {
  io::XdmfSnapshot s;
  s.h5_reference = "state_0001.h5";
  s.n_points = 12;
  s.connectivity_dataset = io::connectivity_dataset_for("/grains/position");
  CHECK(s.connectivity_dataset == "/grains/vertex");
  const std::string text = io::xdmf_snapshot_text(s);
  CHECK(text.find("NodesPerElement=\"1\">\n") != std::string::npos);
  CHECK(text.find("Dimensions=\"12 1\" NumberType=\"Int\" "
                  "Precision=\"8\">state_0001.h5:/grains/vertex</DataItem>") != std::string::npos);
  CHECK(text.find("</Topology>") != std::string::npos);
  const auto rows = io::vertex_connectivity_rows(MPI_COMM_WORLD, 4);
  CHECK(rows == std::vector<std::int64_t>{0, 1, 2, 3}); // one rank: the rows are 0..n-1
}

TEST_CASE("outputs: an XDMF series keeps unique increasing times; equal time replaces the frame",
          "[outputs][xdmf]") {
  const std::string path = temp_path("series.xmf");
  io::XdmfSeries series(MPI_COMM_WORLD, path);
  auto frame = [](const std::string& h5, double t) {
    io::XdmfSnapshot s;
    s.h5_reference = h5;
    s.n_points = 3;
    s.time = t;
    return s;
  };
  series.add(frame("a.h5", 0.0));
  series.add(frame("b.h5", 2.0));
  series.add(frame("end.h5", 2.0)); // the end state at the time of the last turning point
  series.add(frame("c.h5", 1.0));   // out of order: goes before t = 2
  REQUIRE(series.snapshots().size() == 3);
  CHECK(series.snapshots()[0].h5_reference == "a.h5");
  CHECK(series.snapshots()[1].h5_reference == "c.h5");
  CHECK(series.snapshots()[2].h5_reference == "end.h5");
  const std::string text = slurp(path);
  CHECK(text.find("b.h5") == std::string::npos);
  CHECK(text.find("<Time Value=\"0\"/>") < text.find("<Time Value=\"1\"/>"));
  CHECK(text.find("<Time Value=\"1\"/>") < text.find("<Time Value=\"2\"/>"));
  fs::remove(path);
}

TEST_CASE("outputs: summary loop numbers of a loop known in closed form", "[outputs][summary]") {
  const auto records = synthetic_scan();
  const auto loop = scene::last_complete_loop(records);
  REQUIRE(loop);
  CHECK(loop->cycle == 1);
  CHECK(scene::polyline_loop_area(*loop) == Approx(1.1).epsilon(1e-12));
  CHECK(scene::psi_on_branch(loop->S_drain, loop->psi_drain, 0.5) == Approx(5.0).epsilon(1e-12));
  CHECK(scene::psi_on_branch(loop->S_wet, loop->psi_wet, 0.3) == Approx(5.0).epsilon(1e-12));
  CHECK(std::isnan(scene::psi_on_branch(loop->S_wet, loop->psi_wet, 0.9)));
  // Unfinished wetting (stops at 0.5): no complete loop.
  auto partial = records;
  while (partial.back().Sr > 0.5)
    partial.pop_back();
  CHECK_FALSE(scene::last_complete_loop(partial));
  scene::RunSummaryInfo info;
  info.stop_reason = "cycles";
  info.resolved_options = "-scan_cycles 1\n-packing_file \"\"\n";
  info.stage_seconds = {{"Solve", 1.5}, {"DEM", 0.0}};
  const std::string json = scene::run_summary_json(records, info);
  CHECK(json.find("\"steps\": " + std::to_string(records.size())) != std::string::npos);
  std::size_t accepted = 0;
  for (const auto& r : records)
    accepted += r.dt > 0.0 ? 1 : 0;
  CHECK(accepted + 1 == records.size()); // the records' first row is the starting state
  CHECK(json.find("\"accepted_steps\": " + std::to_string(accepted)) != std::string::npos);
  CHECK(json.find("\"newton_iterations\": " + std::to_string(3 * records.size())) !=
        std::string::npos);
  CHECK(json.find("\"scan_cycles\": \"1\"") != std::string::npos);
  CHECK(json.find("\"packing_file\": \"\"") != std::string::npos);
  CHECK(json.find("\"Solve\": 1.5") != std::string::npos);
  CHECK(json.find("\"DEM\"") == std::string::npos); // not entered during the run
}

TEST_CASE("outputs: the summary's loop is read off the curve when it holds the loop whole",
          "[outputs][summary]") {
  // psi_bar = 2/S draining and 1/S wetting over 0.2-0.8, each branch starting at the other's
  // turning point (as a run's do): the polyline area is 1.0928571 through rows every 0.1 and
  // 1.3707182 through a curve every 0.005, which tends to ln 4 = 1.3862944 as the points
  // close up (the turning segments shrink with them).
  const auto scan = [](double h) {
    std::vector<scene::StepRecord> r;
    auto add = [&](int dir, int cycle, double S) {
      scene::StepRecord x;
      x.phase = dir > 0 ? transport::Phase::Wetting : transport::Phase::Drainage;
      x.cycle = cycle;
      x.Sr = S;
      x.psi_bar = (dir > 0 ? 1.0 : 2.0) / S;
      x.dt = r.empty() ? 0.0 : 1.0;
      r.push_back(x);
    };
    const int n = static_cast<int>(std::lround(0.1 / h));
    for (int k = 5 * n; k <= 8 * n; ++k)
      add(+1, 0, k * h);
    for (int k = 8 * n - 1; k >= 2 * n; --k)
      add(-1, 1, k * h);
    for (int k = 2 * n + 1; k <= 8 * n; ++k)
      add(+1, 1, k * h);
    return r;
  };
  const auto area_of = [](const std::string& json) {
    const auto at = json.find("\"area\": ");
    REQUIRE(at != std::string::npos);
    return std::stod(json.substr(at + 8));
  };
  const auto rows = scan(0.1), curve = scan(0.005);
  scene::RunSummaryInfo info;
  const std::string plain = scene::run_summary_json(rows, info);
  CHECK(plain.find("\"from\": \"retention.csv\"") != std::string::npos);
  CHECK(area_of(plain) == Approx(1.0928571428571425).epsilon(1e-12));
  info.curve = &curve;
  const std::string fine = scene::run_summary_json(rows, info);
  CHECK(fine.find("\"from\": \"retention_curve.csv\"") != std::string::npos);
  CHECK(area_of(fine) == Approx(1.3707181860033655).epsilon(1e-12));
  CHECK(std::abs(area_of(fine) - std::log(4.0)) < 0.02);
  // A curve that starts inside the loop (a restarted run's) does not hold it whole: the rows.
  const std::vector<scene::StepRecord> part(curve.begin() + 100, curve.end());
  info.curve = &part;
  CHECK(scene::run_summary_json(rows, info).find("\"from\": \"retention.csv\"") !=
        std::string::npos);
}

TEST_CASE("outputs: LAMMPS dump import reads the box from its header and refuses what it cannot",
          "[outputs][import]") {
  const std::string head = "ITEM: UNITS\nlj\nITEM: TIMESTEP\n100\nITEM: NUMBER OF ATOMS\n2\n";
  const std::string box = "ITEM: BOX BOUNDS pp pp pp\n-5 5\n0 6\n10 20\n";
  const std::string atoms =
      "ITEM: ATOMS id type x y z radius\n2 1 4.5 1 19.5 0.5\n1 1 -4 2 10.25 0.4\n";
  const std::string good = write_temp("good.dump", head + box + atoms);
  const auto p = geometry::read_packing_lammps(good, keep_all);
  CHECK(geometry::detect_packing_format(good) == "lammps");
  CHECK(p.box.length.x == 10.0);
  CHECK(p.box.length.z == 10.0);
  REQUIRE(p.grains.size() == 2);
  CHECK(p.grains[0].id == 1); // LAMMPS id 2
  CHECK(p.grains[0].x.x == 9.5);
  CHECK(p.grains[0].x.z == 9.5);
  CHECK(p.grains[1].x.x == 1.0);
  CHECK(p.grains[1].x.z == 0.25);
  CHECK(p.grains[0].line == 12);
  CHECK(p.grains[1].line == 13);
  const std::string nobox = write_temp("nobox.dump", head + atoms);
  CHECK_THAT(input_error([&] { geometry::read_packing_lammps(nobox, keep_all); }),
             Catch::Contains(nobox + ":7:") && Catch::Contains("BOX BOUNDS"));
  const std::string walls =
      write_temp("walls.dump", head + "ITEM: BOX BOUNDS pp pp fm\n0 1\n0 1\n0 1\n" + atoms);
  CHECK_THAT(input_error([&] { geometry::read_packing_lammps(walls, keep_all); }),
             Catch::Contains(walls + ":7:"));
  const std::string dup = write_temp(
      "dup.dump", head + box + "ITEM: ATOMS id x y z radius\n1 0 1 11 0.5\n1 0 2 12 0.5\n");
  CHECK_THAT(input_error([&] { geometry::read_packing_lammps(dup, keep_all); }),
             Catch::Contains(dup + ":13:"));
  for (const auto& f : {good, nobox, walls, dup})
    fs::remove(f);
}

TEST_CASE("outputs: x y z r import uses the given box and names bad lines", "[outputs][import]") {
  const std::string path =
      write_temp("yade.txt", "#format x_y_z_r\n1 2 3 0.5\n\n-1 0.5 2.5 0.25\n");
  CHECK(geometry::detect_packing_format(path) == "xyzr");
  const auto p = geometry::read_packing_xyzr(path, {-2, 0, 0}, {2, 4, 4}, keep_all);
  REQUIRE(p.grains.size() == 2);
  CHECK(p.grains[0].x.x == 3.0);
  CHECK(p.grains[1].x.x == 1.0);
  CHECK(p.grains[0].line == 2);
  CHECK(p.grains[1].line == 4);
  CHECK_THAT(input_error([&] {
               geometry::read_packing_xyzr(path, {0, 0, 0}, {2, 4, 4}, keep_all);
             }),
             Catch::Contains(path + ":4:") && Catch::Contains("outside the box"));
  const std::string bad = write_temp("bad.txt", "1 2 3\n");
  CHECK_THAT(input_error([&] {
               geometry::read_packing_xyzr(bad, {0, 0, 0}, {4, 4, 4}, keep_all);
             }),
             Catch::Contains(bad + ":1:"));
  CHECK(geometry::export_format_for("a/b.dump", "auto") == "lammps");
  CHECK(geometry::export_format_for("a/b.xyzr", "auto") == "xyzr");
  CHECK(geometry::export_format_for("a/b.csv", "auto") == "csv");
  CHECK(geometry::export_format_for("a/b.csv", "lammps") == "lammps");
  fs::remove(path);
  fs::remove(bad);
}

TEST_CASE("outputs: a user's own material joins the Table 2 ones", "[outputs][material]") {
  {
    test::ScopedOptions o({{"-material_d_mean", "0.5e-3"},
                           {"-material_gamma", "0.072"},
                           {"-material_rho", "998"},
                           {"-material_name", "my_sand"},
                           {"-scene_materials", "heinse_mix"}});
    OptionReader opts(MPI_COMM_WORLD);
    const auto m = scene::read_material_options(opts);
    REQUIRE(m.materials.size() == 2);
    CHECK(m.materials[0].name == "heinse_mix");
    CHECK(m.materials[1].name == "my_sand");
    CHECK(m.materials[1].d_mean == 0.5e-3);
    CHECK(m.materials[1].gamma == 0.072);
    CHECK(m.materials[1].rho == 998.0);
  }
  {
    test::ScopedOptions o({{"-material_gamma", "0.072"}});
    OptionReader opts(MPI_COMM_WORLD);
    CHECK_THAT(input_error([&] { scene::read_material_options(opts); }),
               Catch::Contains("-material_d_mean"));
  }
  {
    test::ScopedOptions o({{"-material_d_mean", "0.5"}, {"-material_name", "heinse_mix"}});
    OptionReader opts(MPI_COMM_WORLD);
    CHECK_THAT(input_error([&] { scene::read_material_options(opts); }),
               Catch::Contains("-material_name"));
  }
}
