// Reads the water-model parameters (Table 1, MODEL.md §2–§3) from the options database. It sits
// in scene/, not water/, so that the water laws need neither PETSc nor the options reader.
#pragma once
#include "wetpack/core/options.hpp"
#include "wetpack/water/water_params.hpp"

namespace wetpack::scene {

/// Reads -water_* and -bridge_* options (angles in degrees) and validates them.
water::WaterParams read_water_params(OptionReader& opts);

} // namespace wetpack::scene
