// How water enters or leaves the sample (MODEL.md §5): the phase of the scan (wetting or
// drainage) and the loading mode chosen by the scene controller. Wetting feeds the top
// boundary set, drainage empties the bottom one; a homogeneous source adds or removes water in
// every cell in proportion to its void volume.
#pragma once
#include <string>

namespace wetpack::transport {

/// The phase of a scan: water goes in (wetting) or out (drainage).
enum class Phase { Wetting, Drainage };

/// The other phase (at a turning point).
constexpr Phase opposite(Phase p) {
  return p == Phase::Wetting ? Phase::Drainage : Phase::Wetting;
}
/// +1 wetting, −1 drainage: the sign of the water change (checkpoint attribute, rates).
constexpr int sign(Phase p) {
  return p == Phase::Wetting ? +1 : -1;
}
/// The phase of a stored sign (+1 wetting, anything else drainage; callers check the value).
constexpr Phase phase_of_sign(long long s) {
  return s > 0 ? Phase::Wetting : Phase::Drainage;
}
/// "wetting" or "drainage" (retention.csv's phase column).
constexpr const char* phase_name(Phase p) {
  return p == Phase::Wetting ? "wetting" : "drainage";
}

/// The loading of the transport in the current phase.
struct Loading {
  enum class Mode { Closed, FixedFlux, Reservoir, Homogeneous };
  Mode mode = Mode::Closed;
  Phase phase = Phase::Wetting; ///< wetting: top inflow; drainage: bottom outflow
  double delta_p = 0.01;        ///< fixed-flux driving: K0 A Δp per boundary bridge
  double psi_reservoir = 0.0;   ///< reservoir suction (wetting: top, drainage: bottom)
  double rate = 0.0; ///< homogeneous: total water rate, split by void volume [volume/time]
};

} // namespace wetpack::transport
