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
// Stored form (the memory/recompute trade-off of issue 7): per pair the plain gradient ghat_ab
// (dim doubles), per particle L_a and s_a. Eq. (16) and Eq. (17) become row gathers with the
// correction applied once per particle instead of once per pair:
//   F_a = [ sum_{b != a} (x_b - x_a) (x) ghat_ab ] L_a^T,                                  (16)
//   T_a = sum_b V_b P_b g_a(X_b) = -V_a [ Q_a s_a + sum_{b != a} Q_b ghat_ab ],             (17)
// with Q_b = P_b L_b, using g_a(X_b) = L_b ghat_ba, ghat_ba = V_a w'(r) (X_b - X_a) for b != a
// and g_a(X_a) = -L_a s_a (w' = 1/r dW/dr, so V_b V_a w' = V_a w_ab).
// 28 bytes per pair in 3-D (index + ghat) instead of 52 for the two corrected gradients g_b(X_a)
// and g_a(X_b); storing only the scalar w_ab (12 bytes) and regathering X_b costs more time than
// the bandwidth it saves (bench/, issue 7 note).
#pragma once

#include <vector>

#include <Eigen/Dense>

#include "sph/kernels.h"
#include "sph/neighbour_search.h"

namespace sphfem::sph {

/// Storage precision of the per-pair reference kernel gradients (ReferenceGradients::kernel_gradient).
using GradientScalar = float;

template <int dim>
struct ReferenceGradients {
  using Vec = Eigen::Matrix<double, dim, 1>;
  using Mat = Eigen::Matrix<double, dim, dim>;

  NeighbourRows rows;                ///< fixed reference neighbour lists (self included, sorted)
  /// dim per pair (a, b): w_ab = grad W(X_a - X_b) (0 for b = a) in single precision
  /// (GradientScalar); the plain SPH gradient is ghat_ab = V_b w_ab. w is stored without the
  /// volume so that w_ba = -w_ab holds exactly after rounding (the force pass relies on it for
  /// momentum conservation, Eq. 17), and L_a, s_a are computed from the stored values, so linear
  /// completeness sum_b (X_b - X_a) (x) ghat_ab L_a^T = I (Eq. 4) holds to double rounding too.
  /// The rounding perturbs the discretisation itself by 6e-8 relative, far below its truncation
  /// error, and cuts the bytes the two neighbour passes stream per pair from 28 to 16 (with the
  /// index): 30 % off the step at 27k particles (bench BM_TL_Step, issue 7).
  std::vector<GradientScalar> kernel_gradient;
  std::vector<double> volume;        ///< V_b, the reference volumes the gradients were built with
  std::vector<Mat> correction;       ///< L_a = M_a^{-T} (Eq. 4; identity when uncorrected)
  std::vector<Vec> self_sum;         ///< s_a = sum_{b != a} ghat_ab (the self term is -s_a)

  /// g_b(X_a) for the k-th entry of row a, materialised (tests, diagnostics).
  Vec gradient(std::size_t a, std::int64_t k, const std::vector<Vec>& X) const
  {
    const std::int32_t b = rows.index[k];
    const Vec ghat = (b == static_cast<std::int32_t>(a)) ? Vec(-self_sum[a]) : plain_gradient(k);
    return correction[a] * ghat;
  }

  /// ghat_ab = V_b w_ab of entry k (b = rows.index[k]), in double, as the step computes it.
  Vec plain_gradient(std::int64_t k) const
  {
    return volume[rows.index[k]] *
           Eigen::Map<const Eigen::Matrix<GradientScalar, dim, 1>>(&kernel_gradient[dim * k]).template cast<double>();
  }

  std::size_t bytes() const
  {
    return rows.offset.size() * sizeof(std::int64_t) + rows.index.size() * sizeof(std::int32_t) +
           kernel_gradient.size() * sizeof(GradientScalar) + volume.size() * sizeof(double) +
           correction.size() * sizeof(Mat) +
           self_sum.size() * sizeof(Vec);
  }
};

/// Throws std::runtime_error naming the particle when M_a is singular (too few neighbours).
template <int dim>
ReferenceGradients<dim> compute_reference_gradients(const std::vector<Eigen::Matrix<double, dim, 1>>& X,
                                                    const std::vector<double>& volume, const Kernel<dim>& kernel,
                                                    bool corrected);

}  // namespace sphfem::sph
