// Parsing of the test-only WETPACK_TEST_FAULT variable (see test_fault.hpp).
#include "wetpack/core/test_fault.hpp"

#include <cstdlib>
#include <sstream>

namespace wetpack {

TestFault parse_test_fault(const std::string& text) {
  TestFault f;
  std::istringstream in(text);
  std::string kind, step, count;
  if (!std::getline(in, kind, ':') || !std::getline(in, step, ':'))
    return f;
  std::getline(in, count, ':');
  const TestFault::Kind k = kind == "nan_residual"     ? TestFault::Kind::Residual
                            : kind == "nan_jacobian"   ? TestFault::Kind::Jacobian
                            : kind == "nan_bridge"     ? TestFault::Kind::Bridge
                            : kind == "nan_state"      ? TestFault::Kind::State
                            : kind == "throw_residual" ? TestFault::Kind::Throw
                                                       : TestFault::Kind::None;
  char* end = nullptr;
  const long long s = std::strtoll(step.c_str(), &end, 10);
  if (k == TestFault::Kind::None || end == step.c_str() || *end != '\0' || s < 1)
    return f;
  f.step = s;
  if (count == "all") {
    f.count = -1;
  } else if (!count.empty()) {
    const long long c = std::strtoll(count.c_str(), &end, 10);
    if (end == count.c_str() || *end != '\0' || c < 1)
      return f;
    f.count = c;
  }
  f.kind = k;
  return f;
}

const TestFault& test_fault() {
  static const TestFault fault = [] {
    const char* v = std::getenv("WETPACK_TEST_FAULT");
    return parse_test_fault(v ? v : "");
  }();
  return fault;
}

} // namespace wetpack
