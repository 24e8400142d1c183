// Capillary and entrapped-air stress tensors, paper eq. (6) with the signs of MODEL.md §3
// (F_b > 0 attraction, n_b unit centre-to-centre vector, compression negative):
//
//   σ_cap = −(1/V) Σ_b F_b ℓ_b n_b ⊗ n_b,    σ_air = (1/V) Σ_i Δu_i V_cell,i I,
//
// so that tr(σ_cap + σ_air) = −3 S_r ψ (paper, after eq. 6). For the whole sample V = V_box and
// every bridge counts fully; for cell i, V = V_cell,i and bridge b counts with its share s_bi
// (σ_air,i = Δu_i I), so that tr(σ_cap,i + σ_air,i) = −3 S_i ψ_i.
#pragma once
#include <Eigen/Core>
#include <span>

#include "wetpack/core/vec3.hpp"

namespace wetpack::water {

/// A 3x3 stress tensor (symmetric; row-major storage, as the outputs' 9 values per cell).
using StressTensor = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

/// One bridge's contribution to a capillary stress.
struct StressBridge {
  double F = 0.0;     ///< capillary force (> 0 attractive)
  double ell = 0.0;   ///< centre distance ℓ_b
  Vec3 n{};           ///< unit centre-to-centre vector (sign irrelevant: n ⊗ n)
  double share = 1.0; ///< 1 for the sample; s_bi for cell i's stress
};

/// σ_cap = −(1/V) Σ_b share_b F_b ℓ_b n_b ⊗ n_b (row-major, symmetric).
/// @param V  averaging volume: V_box for the sample, V_cell,i for cell i
StressTensor capillary_stress(double V, std::span<const StressBridge> bridges);

/// σ_air = (sum_du_V_cell / V) I. Sample: sum over cells of Δu_i V_cell,i with V = V_box;
/// cell i: pass Δu_i V_cell,i and V_cell,i (gives Δu_i I).
StressTensor air_stress(double sum_du_V_cell, double V);

/// Trace of a tensor.
inline double trace(const StressTensor& s) {
  return s.trace();
}

/// Mean stress −tr(σ)/3: positive for σ_cap (attractive bridges), negative for σ_air; the
/// scalar of the per-cell histograms (paper Fig. 7).
inline double mean_stress(const StressTensor& s) {
  return -s.trace() / 3.0;
}

/// Writes the 9 values of `s` row by row to out[0..8].
inline void copy_row_major(const StressTensor& s, double* out) {
  Eigen::Map<StressTensor> m(out);
  m = s;
}

} // namespace wetpack::water
