// Fixed-point reproducible sums (see the header for the error bound).
#include "wetpack/parallel/reproducible_sum.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace wetpack::parallel {

std::vector<double> reproducible_sums(MPI_Comm comm, std::span<const double> terms,
                                      std::size_t n_sums) {
  // Global largest magnitude per sum and global number of terms.
  std::vector<double> local_max(n_sums + 1, 0.0), global_max(n_sums + 1, 0.0);
  for (std::size_t i = 0; i < terms.size(); ++i)
    local_max[i % n_sums] = std::max(local_max[i % n_sums], std::abs(terms[i]));
  local_max[n_sums] = static_cast<double>(terms.size() / std::max<std::size_t>(n_sums, 1));
  MPI_Allreduce(local_max.data(), global_max.data(), static_cast<int>(n_sums), MPI_DOUBLE, MPI_MAX,
                comm);
  double n_global = 0.0;
  MPI_Allreduce(&local_max[n_sums], &n_global, 1, MPI_DOUBLE, MPI_SUM, comm); // exact integer
  // Scale 2^k with n · max · 2^k ≤ 2^62.
  std::vector<int> exponent(n_sums, 0);
  std::vector<std::int64_t> local_fixed(n_sums, 0), global_fixed(n_sums, 0);
  for (std::size_t c = 0; c < n_sums; ++c) {
    if (global_max[c] == 0.0)
      continue;
    const double bound = global_max[c] * std::max(n_global, 1.0);
    exponent[c] = 61 - static_cast<int>(std::ceil(std::log2(bound)));
  }
  for (std::size_t i = 0; i < terms.size(); ++i) {
    const std::size_t c = i % n_sums;
    local_fixed[c] += static_cast<std::int64_t>(std::llround(std::ldexp(terms[i], exponent[c])));
  }
  MPI_Allreduce(local_fixed.data(), global_fixed.data(), static_cast<int>(n_sums), MPI_INT64_T,
                MPI_SUM, comm);
  std::vector<double> sums(n_sums);
  for (std::size_t c = 0; c < n_sums; ++c)
    sums[c] = std::ldexp(static_cast<double>(global_fixed[c]), -exponent[c]);
  return sums;
}

double reproducible_sum(MPI_Comm comm, std::span<const double> terms) {
  return reproducible_sums(comm, terms, 1)[0];
}

} // namespace wetpack::parallel
