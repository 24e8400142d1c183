// Reads the water-model parameters (Table 1, MODEL.md §2–§3) from the options database.
#pragma once
#include "wetpack/core/options.hpp"
#include "wetpack/water/water_params.hpp"

namespace wetpack::water {

/// Reads -water_* and -bridge_* options (angles in degrees) and validates them.
WaterParams read_water_params(OptionReader& opts);

}  // namespace wetpack::water
