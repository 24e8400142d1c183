// Options of the grain-scale water model; defaults from Table 1 and MODEL.md.
#include "wetpack/scene/water_options.hpp"

#include "wetpack/core/error.hpp"

namespace wetpack::scene {

using water::deg_to_rad;
using water::FormationRule;
using water::parse_angle_driver;
using water::parse_area_rule;
using water::parse_rupture_rule;
using water::WaterParams;

WaterParams read_water_params(OptionReader& opts) {
  WaterParams p;
  const WaterParams d; // the defaults, defined once (water_params.hpp)
  opts.section("Water model");
  p.gamma = opts.real("water_gamma", d.gamma, "force/length", "surface tension gamma (Table 1)",
                      Range::positive());
  p.alpha =
      opts.real("water_alpha", d.alpha, "",
                "contact-angle coefficient alpha of eq. 3 (theta in rad)", Range::non_negative());
  p.theta_min =
      deg_to_rad(opts.real("water_theta_min", water::kDefaultThetaMinDeg, "deg",
                           "receding contact angle theta_min", Range{0.0, 180.0, false, true}));
  p.theta_max =
      deg_to_rad(opts.real("water_theta_max", water::kDefaultThetaMaxDeg, "deg",
                           "advancing contact angle theta_max", Range{0.0, 180.0, false, true}));
  // Default θ_min (what the paper's bridges start at); only a given value is kept, so that
  // a changed -water_theta_min moves the default with it.
  const double theta_initial = opts.real(
      "water_theta_initial", water::rad_to_deg(p.theta_min), "deg",
      "contact angle of the bridges present at the start (default: -water_theta_min; bridges "
      "formed later start at theta_min)",
      Range{0.0, 180.0, false, true});
  if (opts.was_set("water_theta_initial"))
    p.theta_initial = deg_to_rad(theta_initial);
  p.u_a = opts.real("water_air_pressure", d.u_a, "pressure", "air pressure u_a of eq. 4",
                    Range::non_negative());
  p.s_rc = opts.real("water_s_rc", d.s_rc, "",
                     "saturation of air entrapment S_rc (authors' code: 0.95)", Range::open_unit());
  p.formation_gap = opts.real("bridge_formation_gap", d.formation_gap, "",
                              "bridges form at gap <= this * min(R_i,R_j) (0: strict contact)",
                              Range::non_negative());
  p.formation_water =
      opts.real("bridge_formation_water", d.formation_water, "volume",
                "bridges form when V_w,i + V_w,j reaches this", Range::non_negative());
  p.formation = p.formation_gap == 0.0 ? FormationRule::StrictContact : FormationRule::AuthorsGap;
  p.law = water::parse_bridge_law(opts.choice(
      "bridge_law", "soulie", {"soulie", "exact"},
      "capillary force: Soulie's fit (paper) or the tabulated exact Young-Laplace bridge"));
  const bool exact = p.law == water::BridgeLaw::Exact;
  p.force_at_contact =
      opts.choice("bridge_force_gap", "gap", {"gap", "contact"},
                  "gap D of Soulie's force: the bridge's gap (paper) or 0 for every bridge "
                  "(the authors' code)") == "contact";
  p.rupture = parse_rupture_rule(opts.choice(
      "bridge_rupture", exact ? "exact" : "paper", {"paper", "authors", "exact"},
      "rupture: (1+theta/2) V^(1/3), authors' min(V^(1/3),0.5), or the exact table's gap "
      "(default exact with -bridge_law exact)"));
  p.area = parse_area_rule(opts.choice("water_area", "authors", {"authors", "toroidal"},
                                       "conduction area: min(V^(2/3),A_face) or toroidal neck"));
  if (p.area == water::AreaRule::Toroidal &&
      opts.choice("water_area_neck", exact ? "exact" : "closed_form", {"exact", "closed_form"},
                  "neck of -water_area toroidal: the exact table's neck or the closed-form toroid "
                  "(default exact with -bridge_law exact)") == "exact")
    p.area = water::AreaRule::ExactNeck;
  p.angle_driver =
      parse_angle_driver(opts.choice("water_angle_driver", "bridge", {"bridge", "pair"},
                                     "eq. 3 driven by the bridge volume or the pair's cell water"));
  validate(p);
  return p;
}

} // namespace wetpack::scene
