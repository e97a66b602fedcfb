#include "sph/corrected_gradient.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

namespace sphfem::sph {

template <int dim>
ReferenceGradients<dim> compute_reference_gradients(const std::vector<Eigen::Matrix<double, dim, 1>>& X,
                                                    const std::vector<double>& V, const Kernel<dim>& kernel,
                                                    bool corrected)
{
  using Vec = Eigen::Matrix<double, dim, 1>;
  using Mat = Eigen::Matrix<double, dim, dim>;
  ReferenceGradients<dim> rg;
  rg.rows = find_neighbours<dim>(X, kernel.support());
  const auto& rows = rg.rows;
  const std::size_t n = X.size();
  rg.kernel_factor.assign(rows.index.size(), GradientScalar(0));
  rg.volume = V;
  rg.correction.assign(n, Mat::Identity());
  rg.self_sum.assign(n, Vec::Zero());

  // Pass 1: f_ab = (1/r dW/dr)(|X_a - X_b|), rounded to the storage precision (f_ba = f_ab exactly:
  // |X_b - X_a| is computed from the negated difference, whose square is the same).
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a)
    for (std::int64_t k = rows.offset[a]; k < rows.offset[a + 1]; ++k) {
      const std::int32_t b = rows.index[k];
      if (b == static_cast<std::int32_t>(a)) continue;
      rg.kernel_factor[k] = static_cast<GradientScalar>(kernel.gradient_factor((X[a] - X[b]).norm()));
    }
  // Pass 2: M_a and s_a from exactly the values the step will use. (A separate loop on purpose: in
  // one loop GCC 12's SLP vectoriser reused the unrounded doubles for M_a and s_a, leaving L_a
  // inconsistent with the stored factors by 1e-8.)
  std::int64_t bad = -1;
#pragma omp parallel for schedule(static) reduction(max : bad)
  for (std::size_t a = 0; a < n; ++a) {
    Mat M = Mat::Zero();
    Vec s = Vec::Zero();
    for (std::int64_t k = rows.offset[a]; k < rows.offset[a + 1]; ++k) {
      const std::int32_t b = rows.index[k];
      if (b == static_cast<std::int32_t>(a)) continue;
      const Vec dX = X[a] - X[b];
      const Vec gw = rg.plain_gradient(a, k, X);  // V_b grad W_b(X_a)
      M -= dX * gw.transpose();      // (X_b - X_a) (x) V_b grad W_b(X_a)
      s += gw;
    }
    rg.self_sum[a] = s;
    if (corrected) {
      const double det = M.determinant();
      // M ~ I for an interior particle; a tiny determinant means a degenerate neighbourhood.
      if (!(std::abs(det) > 1e-8)) {
        bad = std::max<std::int64_t>(bad, static_cast<std::int64_t>(a));
        continue;
      }
      rg.correction[a] = M.inverse().transpose();  // Eq. (4), L_a = M_a^{-T}
    }
  }
  if (bad >= 0)
    throw std::runtime_error(fmt::format("corrected gradients: particle {} has a singular moment matrix "
                                         "(too few neighbours in its support; increase sph.smoothing_ratio)",
                                         bad));
  // The 16-bit neighbour deltas, when every row's neighbours lie within 32767 of it in node order.
  bool fits = true;
  for (std::size_t a = 0; a < n && fits; ++a)
    for (std::int64_t k = rows.offset[a]; k < rows.offset[a + 1]; ++k) {
      const std::int64_t d = static_cast<std::int64_t>(rows.index[k]) - static_cast<std::int64_t>(a);
      if (d < std::numeric_limits<std::int16_t>::min() || d > std::numeric_limits<std::int16_t>::max()) fits = false;
    }
  if (fits) {
    rg.index_delta.resize(rows.index.size());
    for (std::size_t a = 0; a < n; ++a)
      for (std::int64_t k = rows.offset[a]; k < rows.offset[a + 1]; ++k)
        rg.index_delta[k] = static_cast<std::int16_t>(rows.index[k] - static_cast<std::int32_t>(a));
  }
  return rg;
}

template ReferenceGradients<2> compute_reference_gradients<2>(const std::vector<Eigen::Vector2d>&,
                                                              const std::vector<double>&, const Kernel<2>&, bool);
template ReferenceGradients<3> compute_reference_gradients<3>(const std::vector<Eigen::Vector3d>&,
                                                              const std::vector<double>&, const Kernel<3>&, bool);

}  // namespace sphfem::sph
