// Reductions whose result does not depend on how the terms are split over ranks, so that a
// quantity driving control flow (kinetic-energy threshold, porosity) gives the same decision
// at any rank count. Each term is rounded to a common fixed-point grid, 2^-k with k chosen
// from the global maximum so that the int64 sum cannot overflow; integer addition is
// associative, so MPI_SUM is exact and order-free. Absolute error ≤ n · 2^-(k+1), i.e. a
// relative error of about n · 2^-62 of the largest term.
#pragma once
#include <mpi.h>

#include <span>
#include <vector>

namespace wetpack::parallel {

/// Sums the terms of every rank, bit-identically for any partition. Collective on `comm`.
double reproducible_sum(MPI_Comm comm, std::span<const double> terms);

/// Several independent sums at once: sums[c] = Σ over ranks and i of terms[i * n_sums + c].
/// One pair of allreduces for all of them. Collective on `comm`.
std::vector<double> reproducible_sums(MPI_Comm comm, std::span<const double> terms,
                                      std::size_t n_sums);

} // namespace wetpack::parallel
