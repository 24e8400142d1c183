// Unit tests of the restart helpers: the test-only fault specification (core/test_fault.hpp)
// and the rank-independence of the sample hashes (scene/state_check.hpp: order-free sums, so
// splitting the grains over ranks or reordering them gives the same hash).
#include <catch2/catch.hpp>

#include <cmath>
#include <csignal>

#include "wetpack/core/stop_signal.hpp"
#include "wetpack/core/test_fault.hpp"
#include "wetpack/scene/state_check.hpp"

using wetpack::parse_test_fault;
using wetpack::TestFault;

TEST_CASE("WETPACK_TEST_FAULT specifications parse or are ignored", "[unit][restart]") {
  const TestFault once = parse_test_fault("nan_residual:5");
  CHECK(once.kind == TestFault::Kind::Residual);
  CHECK(once.step == 5);
  CHECK(once.count == 1);
  const TestFault all = parse_test_fault("nan_jacobian:12:all");
  CHECK(all.kind == TestFault::Kind::Jacobian);
  CHECK(all.count < 0);
  CHECK(parse_test_fault("nan_bridge:3:2").count == 2);
  CHECK(parse_test_fault("nan_state:1").kind == TestFault::Kind::State);
  for (const char* bad : {"", "nan_residual", "nan_residual:0", "nan_residual:x", "bogus:3",
                          "nan_state:3:0", "nan_state:3:two"})
    CHECK(parse_test_fault(bad).kind == TestFault::Kind::None);
}

TEST_CASE("sample hashes do not depend on the order of the grains", "[unit][restart]") {
  wetpack::geometry::CellGraph a, b;
  for (int k = 0; k < 4; ++k) {
    a.gid.push_back(k);
    a.radius.push_back(0.5 + 0.01 * k);
    a.centre.push_back({1.0 * k, 2.0, 3.0});
  }
  for (int k = 3; k >= 0; --k) {
    b.gid.push_back(a.gid[k]);
    b.radius.push_back(a.radius[k]);
    b.centre.push_back(a.centre[k]);
  }
  a.n_owned = b.n_owned = 4;
  const auto ha = wetpack::scene::sample_hashes(MPI_COMM_SELF, a);
  const auto hb = wetpack::scene::sample_hashes(MPI_COMM_SELF, b);
  CHECK(ha.grains == hb.grains);
  CHECK(ha.positions == hb.positions);
  b.radius[0] = std::nextafter(b.radius[0], 1.0); // one ulp in one radius
  CHECK(wetpack::scene::sample_hashes(MPI_COMM_SELF, b).grains != ha.grains);
  b.centre[1].z += 1e-12;
  CHECK(wetpack::scene::sample_hashes(MPI_COMM_SELF, b).positions != ha.positions);
}

TEST_CASE("a stop signal is only recorded by the handler", "[unit][restart]") {
  wetpack::install_stop_handlers();
  wetpack::clear_stop_signal();
  std::raise(SIGUSR1);
  CHECK(wetpack::pending_stop_signal() == SIGUSR1);
  CHECK(wetpack::signal_name(SIGUSR1) == "SIGUSR1");
  wetpack::clear_stop_signal();
  CHECK(wetpack::pending_stop_signal() == 0);
  for (int sig : {SIGTERM, SIGINT, SIGUSR1})
    std::signal(sig, SIG_DFL); // leave the process as found
}

TEST_CASE("a restart names the options that change the numbers, not output or run length",
          "[unit][restart]") {
  using wetpack::scene::differing_options;
  const std::string file =
      "-seed 1\n-dt_max 50\n-output_dir out/a\n-scan_cycles 1\n-packing_sieve_file \"\"\n";
  CHECK(differing_options(file, file).empty());
  CHECK(differing_options(file, "-seed 1\n-dt_max 50\n-output_dir out/b\n-scan_cycles 3\n"
                                "-packing_sieve_file \"\"\n-output_snapshot_seconds 60\n")
            .empty());
  CHECK(differing_options(file, "-seed 1\n-dt_max 5\n") == "-dt_max 50 there, 5 here");
  CHECK(differing_options(file, "-seed 1\n-dt_max 50\n-water_alpha 12\n") ==
        "-water_alpha (unset) there, 12 here");
}
