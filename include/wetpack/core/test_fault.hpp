// Test-only fault injection (not a user option): the environment variable
//   WETPACK_TEST_FAULT=KIND:STEP[:COUNT]
// read once per process poisons the water solve of step STEP (1-based count of accepted
// steps plus one) with a NaN, for COUNT consecutive trial solves (default 1; "all" for every
// trial from then on). KIND: nan_residual (the residual of grain 0's cell), nan_jacobian
// (its Jacobian row), nan_bridge (the forces of grain 0's bridges), nan_state (the solved
// water of grain 0), throw_residual (a C++ exception thrown inside the residual callback). The
// tests use it to check that a non-finite value cuts the step and, if it persists, stops the
// run with a diagnostic snapshot, and that an exception inside a PETSc callback ends the run
// with one line and balanced log stages.
#pragma once
#include <cstdint>
#include <string>

namespace wetpack {

struct TestFault {
  enum class Kind { None, Residual, Jacobian, Bridge, State, Throw };
  Kind kind = Kind::None;
  std::int64_t step = 0;  ///< the step whose trials are poisoned (1-based)
  std::int64_t count = 1; ///< number of poisoned trials (< 0: all)
};

/// Parses "KIND:STEP[:COUNT]"; Kind::None for an empty or malformed text. Pure function.
TestFault parse_test_fault(const std::string& text);

/// The fault of WETPACK_TEST_FAULT, parsed on the first call.
const TestFault& test_fault();

} // namespace wetpack
