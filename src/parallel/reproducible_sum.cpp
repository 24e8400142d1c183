// Fixed-point reproducible sums (see the header for the error bound).
#include "wetpack/parallel/reproducible_sum.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace wetpack::parallel {

std::vector<double> reproducible_sums(MPI_Comm comm, std::span<const double> terms,
                                      std::size_t n_sums) {
  // Global largest magnitude per sum.
  std::vector<double> local_max(n_sums, 0.0), global_max(n_sums, 0.0);
  for (std::size_t i = 0; i < terms.size(); ++i)
    local_max[i % n_sums] = std::max(local_max[i % n_sums], std::abs(terms[i]));
  MPI_Allreduce(local_max.data(), global_max.data(), static_cast<int>(n_sums), MPI_DOUBLE, MPI_MAX,
                comm);
  // A non-finite term makes its sum non-finite; the fixed-point grid has no place for it.
  if (!std::all_of(global_max.begin(), global_max.end(),
                   [](double m) { return std::isfinite(m); })) {
    std::vector<double> plain(n_sums, 0.0), sums(n_sums, 0.0);
    for (std::size_t i = 0; i < terms.size(); ++i)
      plain[i % n_sums] += terms[i];
    MPI_Allreduce(plain.data(), sums.data(), static_cast<int>(n_sums), MPI_DOUBLE, MPI_SUM, comm);
    return sums;
  }
  // Scale 2^k with max · 2^k ≤ 2^61: every scaled term is an int64 below 2^61 in magnitude.
  std::vector<int> exponent(n_sums, 0);
  for (std::size_t c = 0; c < n_sums; ++c)
    if (global_max[c] > 0.0)
      exponent[c] = 61 - static_cast<int>(std::ceil(std::log2(global_max[c])));
  // High and low parts (fixed = hi · 2^31 + lo, 0 ≤ lo < 2^31, |hi| < 2^30), summed apart.
  constexpr int split = 31;
  std::vector<std::int64_t> local_fixed(2 * n_sums, 0), global_fixed(2 * n_sums, 0);
  for (std::size_t i = 0; i < terms.size(); ++i) {
    const std::size_t c = i % n_sums;
    const std::int64_t fixed = std::llround(std::ldexp(terms[i], exponent[c]));
    local_fixed[2 * c] += fixed >> split; // arithmetic shift: floor
    local_fixed[2 * c + 1] += fixed & ((std::int64_t{1} << split) - 1);
  }
  MPI_Allreduce(local_fixed.data(), global_fixed.data(), static_cast<int>(2 * n_sums), MPI_INT64_T,
                MPI_SUM, comm);
  std::vector<double> sums(n_sums);
  for (std::size_t c = 0; c < n_sums; ++c) {
    const __int128 total = static_cast<__int128>(global_fixed[2 * c]) * (__int128{1} << split) +
                           global_fixed[2 * c + 1];
    sums[c] = std::ldexp(static_cast<double>(total), -exponent[c]); // one rounding
  }
  return sums;
}

double reproducible_sum(MPI_Comm comm, std::span<const double> terms) {
  return reproducible_sums(comm, terms, 1)[0];
}

} // namespace wetpack::parallel
