// Numbers in messages, formatted once for all layers (no PETSc, no MPI).
#pragma once
#include <cstdio>
#include <string>

namespace wetpack {

/// `v` as printf's %.{digits}g (6 significant digits by default, as iostreams print).
inline std::string format_g(double v, int digits = 6) {
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

} // namespace wetpack
