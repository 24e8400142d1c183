// Sets PETSc options for the lifetime of a test scope and removes them afterwards.
#pragma once
#include <petscsys.h>

#include <string>
#include <utility>
#include <vector>

namespace wetpack::test {

class ScopedOptions {
public:
  ScopedOptions(std::initializer_list<std::pair<std::string, std::string>> opts) {
    for (const auto& [k, v] : opts) {
      PetscOptionsSetValue(nullptr, k.c_str(), v.empty() ? nullptr : v.c_str());
      keys_.push_back(k);
    }
  }
  ~ScopedOptions() {
    for (const auto& k : keys_)
      PetscOptionsClearValue(nullptr, k.c_str());
  }
  ScopedOptions(const ScopedOptions&) = delete;
  ScopedOptions& operator=(const ScopedOptions&) = delete;

private:
  std::vector<std::string> keys_;
};

} // namespace wetpack::test
