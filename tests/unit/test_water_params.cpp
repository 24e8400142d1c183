// Unit tests of the water parameter validation and option-value parsing (MODEL.md §2–§3).
#include <catch2/catch.hpp>

#include <functional>
#include <string>

#include "wetpack/core/error.hpp"
#include "wetpack/water/water_params.hpp"

using namespace wetpack::water;

namespace {

/// Requires validate(p) to throw InputError whose message names `option`.
void require_rejected(const WaterParams& p, const std::string& option) {
  try {
    validate(p);
  } catch (const wetpack::InputError& e) {
    const std::string msg = e.what();
    INFO("message: " << msg);
    CHECK(msg.find(option) != std::string::npos);
    CHECK(msg.find('\n') == std::string::npos);
    return;
  }
  FAIL("validate accepted a bad " << option);
}

WaterParams with(const std::function<void(WaterParams&)>& change) {
  WaterParams p;
  change(p);
  return p;
}

} // namespace

TEST_CASE("water: Water parameters: defaults are Table 1 and valid", "[water][unit]") {
  const WaterParams p;
  CHECK(p.gamma == 0.01);
  CHECK(p.alpha == 10.0);
  CHECK(rad_to_deg(p.theta_min) == Approx(5.0));
  CHECK(rad_to_deg(p.theta_max) == Approx(60.0));
  CHECK(p.u_a == 0.01);
  CHECK(p.s_rc == 0.98);
  CHECK(p.formation_gap == 0.2);
  CHECK(p.formation_water == 0.1);
  CHECK(p.rupture == RuptureRule::Paper);
  CHECK(p.area == AreaRule::Authors);
  CHECK(p.angle_driver == AngleDriver::Bridge);
  CHECK_NOTHROW(validate(p));
  CHECK_FALSE(should_warn_angles(p));
  // Fixed angle and α = 0 are valid.
  CHECK_NOTHROW(validate(with([](WaterParams& q) {
    q.theta_min = q.theta_max;
    q.alpha = 0;
  })));
}

TEST_CASE("water: Water parameters: validate rejects each bad input naming the option",
          "[water][unit]") {
  require_rejected(with([](WaterParams& q) { q.theta_min = deg_to_rad(70); }), "-water_theta_min");
  require_rejected(with([](WaterParams& q) { q.theta_min = deg_to_rad(70); }), "-water_theta_max");
  require_rejected(with([](WaterParams& q) { q.theta_min = deg_to_rad(-1); }), "-water_theta_min");
  require_rejected(with([](WaterParams& q) { q.theta_max = deg_to_rad(180); }), "-water_theta_max");
  require_rejected(with([](WaterParams& q) { q.gamma = 0.0; }), "-water_gamma");
  require_rejected(with([](WaterParams& q) { q.gamma = -1.0; }), "-water_gamma");
  require_rejected(with([](WaterParams& q) { q.alpha = -0.1; }), "-water_alpha");
  require_rejected(with([](WaterParams& q) { q.s_rc = 0.0; }), "-water_s_rc");
  require_rejected(with([](WaterParams& q) { q.s_rc = 1.0; }), "-water_s_rc");
  require_rejected(with([](WaterParams& q) { q.u_a = -0.01; }), "-water_air_pressure");
  require_rejected(with([](WaterParams& q) { q.formation_gap = -0.1; }), "-bridge_formation_gap");
  require_rejected(with([](WaterParams& q) { q.formation_water = -1; }), "-bridge_formation_water");
  require_rejected(with([](WaterParams& q) { q.gamma = std::nan(""); }), "-water_gamma");
}

TEST_CASE("water: Water parameters: theta message in degrees", "[water][unit]") {
  WaterParams p;
  p.theta_min = deg_to_rad(70);
  try {
    validate(p);
    FAIL("accepted theta_min > theta_max");
  } catch (const wetpack::InputError& e) {
    CHECK(std::string(e.what()) == "-water_theta_min (70 deg) > -water_theta_max (60 deg)");
  }
}

TEST_CASE("water: Water parameters: warning above 90 degrees", "[water][unit]") {
  const WaterParams oil = with([](WaterParams& q) {
    q.theta_min = deg_to_rad(70);
    q.theta_max = deg_to_rad(100);
  });
  CHECK_NOTHROW(validate(oil));
  CHECK(should_warn_angles(oil));
}

TEST_CASE("water: Water parameters: option values parse and print", "[water][unit]") {
  CHECK(parse_rupture_rule("paper") == RuptureRule::Paper);
  CHECK(parse_rupture_rule("authors") == RuptureRule::Authors);
  CHECK(parse_area_rule("toroidal") == AreaRule::Toroidal);
  CHECK(parse_area_rule("authors") == AreaRule::Authors);
  CHECK(parse_angle_driver("pair") == AngleDriver::Pair);
  CHECK(parse_angle_driver("bridge") == AngleDriver::Bridge);
  CHECK_THROWS_AS(parse_rupture_rule("lian"), wetpack::InputError);
  CHECK_THROWS_WITH(parse_area_rule("exact"), Catch::Matchers::Contains("-water_area"));
  CHECK_THROWS_WITH(parse_angle_driver("cell"), Catch::Matchers::Contains("-water_angle_driver"));
  CHECK_THROWS_WITH(parse_rupture_rule("x"), Catch::Matchers::Contains("-bridge_rupture"));
  for (auto r : {RuptureRule::Paper, RuptureRule::Authors})
    CHECK(parse_rupture_rule(to_string(r)) == r);
  for (auto r : {AreaRule::Authors, AreaRule::Toroidal})
    CHECK(parse_area_rule(to_string(r)) == r);
  for (auto d : {AngleDriver::Bridge, AngleDriver::Pair})
    CHECK(parse_angle_driver(to_string(d)) == d);
}
