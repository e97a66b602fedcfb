// Reference gradients of the total-Lagrangian solid, Eqs. (2)-(4) and (16)-(17).
//
// For particle a and each neighbour b (a itself included) in the initial configuration,
//   g_b(X_a) = L_a ghat_ab,   ghat_ab = V_b grad W_b(X_a) = w_ab (X_a - X_b)  (b != a),
//   ghat_aa = - sum_{b != a} ghat_ab = - s_a,
//   L_a = M_a^{-T},   M_a = sum_b V_b (X_b - X_a) (x) grad W_b(X_a),
// with w_ab = V_b (1/r dW/dr)(|X_a - X_b|). This satisfies both conditions of Eq. (2),
// sum_b g_b = 0 and sum_b X_b (x) g_b = I (the form of L is settled by the linear-field test in
// tests/unit/test_corrected_gradient.cpp). Correction "none" sets L_a = I.
//
// Stored form (the memory/recompute trade-off of issue 7): per pair only the scalar kernel factor
// f_ab = (1/r dW/dr)(|X_a - X_b|) in single precision (4 bytes, with the 4-byte index 8 bytes per
// pair), per particle L_a and s_a. The pair gradient is recomputed where it is used,
// w_ab = f_ab (X_a - X_b) (two packet operations on padded positions), and Eq. (16) and Eq. (17)
// become row gathers with the correction applied once per particle instead of once per pair:
//   F_a = [ sum_{b != a} (x_b - x_a) (x) ghat_ab ] L_a^T,      ghat_ab = V_b w_ab,            (16)
//   T_a = sum_b V_b P_b g_a(X_b) = -V_a [ Q_a s_a + sum_{b != a} Q_b w_ab ],  Q_b = V_b P_b L_b, (17)
// using g_a(X_b) = L_b ghat_ba, ghat_ba = V_a w_ba = -V_a w_ab for b != a and g_a(X_a) = -L_a s_a.
// Storing both corrected gradients g_b(X_a) and g_a(X_b) in double would take 52 bytes per pair
// (4 kB per particle at 75 neighbours); the plain gradient as dim floats 16 bytes. The two
// neighbour passes stream the pair arrays once each per step and are bound by that stream at 27k
// particles and more, so 8 bytes per pair is also the fastest (bench BM_TL_Step, issue 7 note).
#pragma once

#include <vector>

#include <Eigen/Dense>

#include "sph/kernels.h"
#include "sph/neighbour_search.h"

namespace sphfem::sph {

/// Storage precision of the per-pair reference kernel factor (ReferenceGradients::kernel_factor).
using GradientScalar = float;

template <int dim>
struct ReferenceGradients {
  using Vec = Eigen::Matrix<double, dim, 1>;
  using Mat = Eigen::Matrix<double, dim, dim>;

  NeighbourRows rows;                ///< fixed reference neighbour lists (self included, sorted)
  /// One per pair (a, b): f_ab = (1/r dW/dr)(|X_a - X_b|) in single precision (GradientScalar),
  /// 0 for b = a. The kernel gradient is w_ab = f_ab (X_a - X_b), evaluated in double where it
  /// is used (kernel_gradient()), so w_ba = -w_ab holds exactly (f_ba = f_ab is the same rounded
  /// number; the force pass relies on it for momentum conservation, Eq. 17); L_a and s_a are
  /// computed from the same values, so linear completeness
  /// sum_b (X_b - X_a) (x) ghat_ab L_a^T = I (Eq. 4) holds to double rounding too. The rounding
  /// of f perturbs the discretisation itself by 6e-8 relative, far below its truncation error.
  std::vector<GradientScalar> kernel_factor;
  std::vector<double> volume;        ///< V_b, the reference volumes the gradients were built with
  std::vector<Mat> correction;       ///< L_a = M_a^{-T} (Eq. 4; identity when uncorrected)
  std::vector<Vec> self_sum;         ///< s_a = sum_{b != a} ghat_ab (the self term is -s_a)
  /// rows.index again as 16-bit deltas b - a, what the two neighbour passes of the step read: their
  /// pair stream drops from 8 to 6 bytes (index + kernel_factor). Empty when some |b - a| exceeds
  /// 32767 (a node ordering with far neighbours): the passes then read rows.index.
  std::vector<std::int16_t> index_delta;

  /// g_b(X_a) for the k-th entry of row a, materialised (tests, diagnostics).
  Vec gradient(std::size_t a, std::int64_t k, const std::vector<Vec>& X) const
  {
    const std::int32_t b = rows.index[k];
    const Vec ghat = (b == static_cast<std::int32_t>(a)) ? Vec(-self_sum[a]) : plain_gradient(a, k, X);
    return correction[a] * ghat;
  }

  /// w_ab = f_ab (X_a - X_b) of entry k of row a, in the arithmetic the step uses.
  Vec kernel_gradient(std::size_t a, std::int64_t k, const std::vector<Vec>& X) const
  {
    return static_cast<double>(kernel_factor[k]) * (X[a] - X[rows.index[k]]);
  }

  /// ghat_ab = V_b w_ab of entry k of row a (b = rows.index[k]).
  Vec plain_gradient(std::size_t a, std::int64_t k, const std::vector<Vec>& X) const
  {
    return volume[rows.index[k]] * kernel_gradient(a, k, X);
  }

  std::size_t bytes() const
  {
    return rows.offset.size() * sizeof(std::int64_t) + rows.index.size() * sizeof(std::int32_t) +
           kernel_factor.size() * sizeof(GradientScalar) + volume.size() * sizeof(double) +
           correction.size() * sizeof(Mat) +
           self_sum.size() * sizeof(Vec) + index_delta.size() * sizeof(std::int16_t);
  }
};

/// Throws std::runtime_error naming the particle when M_a is singular (too few neighbours).
template <int dim>
ReferenceGradients<dim> compute_reference_gradients(const std::vector<Eigen::Matrix<double, dim, 1>>& X,
                                                    const std::vector<double>& volume, const Kernel<dim>& kernel,
                                                    bool corrected);

}  // namespace sphfem::sph
