// Reductions whose result does not depend on how the terms are split over ranks, so that a
// quantity driving control flow (kinetic-energy threshold, porosity) or entering the
// residual (the void total of the homogeneous source) has the same bits at any rank count.
// Each term is rounded to a common fixed-point grid 2^-k, k chosen from the global largest
// magnitude M so that every term fits 61 bits; each fixed-point term is split into a high and
// a low 31-bit part, summed as int64 (exact and order-free for up to 2^31 terms per sum) and
// recombined in 128 bits. Absolute error ≤ n · M · 2^-62 over n terms: relative to the sum of
// n terms of similar size about 2^-62, below double rounding, whatever n is.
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
