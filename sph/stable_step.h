// The stable step of the corrected TL-SPH solid from its current state (docs/method.md, "Time
// step"; issue 13): Eq. (13), dt <= alpha h0 / c, with
//   h0   the reference smoothing length (the TL operator's gradients are the reference ones, Eq. 16-17),
//   c    the largest Lagrangian wave speed c_L over the particles (materials/wave_speed.h: about
//        c / lambda across a direction compressed to a stretch lambda, from the current F, stress
//        and history), and
//   beta h0 / c_L the linear limit of the discrete operator: dt <= alpha beta h0 / c_L, alpha the
//        safety factor (time.courant, default kSphCourant).
// beta comes from the dispersion relation of the corrected gradient on the regular lattice
// (bulk_courant_limit below): linearised about a state, u_b = U exp(i k.X_b) gives
// rho0 omega^2 U = Q(s(k)) U, s(k) = sum_b ghat_ab sin(k.(X_b - X_a)), whose largest root is at most
// c_L |s(k)| (Q(N) = A N N, rho0 c_L^2 >= lambda_max(Q(N)) / |N|^2), and leap-frog (Eq. 12) is stable
// for dt omega_max <= 2, so dt <= 2 / (c_L max_k |s(k)|) = beta h0 / c_L, beta = 2 / (h0 max_k |s|).
// For the Wendland C2 kernel beta = 1.72 at h / dx = 1.3 and 1.76 at h / dx = 1.0: the corrected
// operator's eigenvalue scale is 1 / h0 (as Eq. 13 writes it), not 1 / dx, so the smallest cell edge
// of the node set (the old rule's length, 0.41 h0 at R/5 of the Taylor bar) does not enter.
//
// Per-particle operator weights (operator_row_weights below). A free surface makes some modes
// stiffer than the bulk (linearised limit of the oscillating cylinder at X, h / dx = 1.0: 0.62-0.64
// beta by Lanczos), so one alpha of the bulk rule had to stay under that everywhere. Gershgorin's
// theorem on each particle's row of the linearised operator, normalised by its lattice value,
// gives w_a >= 1 (1 in the bulk, 1.4-2.2 on faces, edges and corners), and the step is
//   dt = alpha beta h0 / sqrt(max_a w_a c_L,a^2),
// one multiply per particle in the same max-reduction. The cylinder's runs are then stable to
// alpha ~0.95 (1.0: the energy error jumps 8x), the Taylor bar's beyond 1.0; default alpha = 0.8
// (kSphCourant). Measured: docs/method.md, "Time step".
//
// Strain increment (an accuracy bound beside the stability one; issue 13 item 2). A state-based
// step sees a deformation only once it has happened: a bar touching a wall at 227 m/s takes its
// first step at the undeformed body's c (1.4e-7 s at R/5 of the Taylor bar), in which the wall
// stops the contact layer and the next layer runs 0.05 of a spacing into it, a 5 % compression in
// one step; the impact radius was then 0.5 % off at alpha 1.0 (docs/method.md). Two rate bounds
// keep the compression a step makes at most epsilon = time.strain_increment (default
// kSphStrainIncrement, 0.01), min'ed with the stability bound:
//   - the material's: dt <= epsilon dt_last / max_a |Delta ln lambda_min,a| of the last step (a
//     rate measured over the last step, lambda_min from the stable step's own bound of C^-1, one
//     stored double per particle, materials/wave_speed.h), and
//   - the wall's, which sees an impact before it happens: dt <= 1 / max_a u_a / (g_a + epsilon dx)
//     for a particle at gap g_a approaching the wall at u_a (sph/rigid_wall.h, contact_rate).
// Both are max-reductions in the passes that already run (no extra sweep in the fused step).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Dense>

#include "sph/corrected_gradient.h"
#include "sph/kernels.h"

namespace sphfem::sph {

/// Default safety factor alpha of the TL-SPH solid's stable step (time.courant overrides it),
/// a fraction of the discrete operator's linear limit with the per-particle weights (banner;
/// measured: docs/method.md).
constexpr double kSphCourant = 0.8;

/// Default largest strain increment per step, |Delta ln lambda_min| (time.strain_increment
/// overrides it; banner, "strain increment").
constexpr double kSphStrainIncrement = 0.01;

template <int dim>
struct LatticeRow {
  std::vector<Eigen::Matrix<double, dim, 1>> r;  ///< X_b - X_a
  std::vector<Eigen::Matrix<double, dim, 1>> g;  ///< corrected gradients L ghat_ab, V_b = 1
};

/// The corrected-gradient row of a particle of the infinite regular lattice (dx = 1, h = smoothing_ratio).
template <int dim>
LatticeRow<dim> lattice_row(KernelType type, double smoothing_ratio)
{
  using Vec = Eigen::Matrix<double, dim, 1>;
  using Mat = Eigen::Matrix<double, dim, dim>;
  const Kernel<dim> kernel(type, smoothing_ratio);  // dx = 1, h = smoothing_ratio
  const int reach = static_cast<int>(std::ceil(kernel.support())) + 1;
  LatticeRow<dim> row;
  std::vector<Vec>& r = row.r;
  std::vector<Vec>& g = row.g;
  Eigen::Matrix<int, dim, 1> i = Eigen::Matrix<int, dim, 1>::Constant(-reach);
  while (true) {
    const Vec d = i.template cast<double>();
    const double dn = d.norm();
    if (dn > 0.0 && dn < kernel.support()) {
      r.push_back(d);
      g.push_back(-kernel.gradient_factor(dn) * d);  // grad W_b(X_a) = w'(r)/r (X_a - X_b)
    }
    int k = 0;
    while (k < dim && ++i[k] > reach) i[k++] = -reach;
    if (k == dim) break;
  }
  Mat M = Mat::Zero();  // Eq. (4): M = sum_b (X_b - X_a) (x) ghat_ab, L = M^-T
  for (std::size_t b = 0; b < r.size(); ++b) M += r[b] * g[b].transpose();
  const Mat L = M.inverse().transpose();
  for (auto& gb : g) gb = L * gb;
  return row;
}

/// Courant limit of the corrected TL-SPH force on the infinite regular lattice (the bulk), by its
/// dispersion relation: 2 / (dx max_k |s(k)|) in units of the lattice spacing dx (k scanned over
/// [0, pi/dx]^dim with `samples` points per axis, which covers the Brillouin zone by the lattice
/// symmetries). Linearised about X, u_b = U exp(i k.X_b) gives F - I = i U (x) s(k) (the cosine
/// part vanishes: g_ab is odd in X_b - X_a), and rho omega^2 U = [(lambda + mu) s (x) s + mu |s|^2 I] U,
/// whose largest root is omega = c |s(k)|. The checkerboard k = (pi/dx, ...) has s = 0: the
/// zero-energy mode of sph/hourglass.h.
template <int dim>
double bulk_courant_limit(KernelType type, double smoothing_ratio, int samples = 61)
{
  using Vec = Eigen::Matrix<double, dim, 1>;
  const LatticeRow<dim> row = lattice_row<dim>(type, smoothing_ratio);
  const std::vector<Vec>& r = row.r;
  const std::vector<Vec>& g = row.g;
  double best = 0.0;
  const double pi = 3.14159265358979323846;
  Eigen::Matrix<int, dim, 1> j = Eigen::Matrix<int, dim, 1>::Zero();
  while (true) {
    const Vec k = (pi / (samples - 1)) * j.template cast<double>();
    Vec sk = Vec::Zero();
    for (std::size_t b = 0; b < r.size(); ++b) sk += std::sin(k.dot(r[b])) * g[b];
    best = std::max(best, sk.norm());
    int d = 0;
    while (d < dim && ++j[d] >= samples) j[d++] = 0;
    if (d == dim) break;
  }
  return 2.0 / best;
}

/// beta = 2 / (h0 max_k |s(k)|): the linear bulk limit of dt c_L / h0 (banner). 25 samples per
/// axis resolve the maximum of the smooth |s(k)| to 0.1 % (against 61: tests/unit/test_stable_step.cpp)
/// at ~10 ms per run in 3-D.
template <int dim>
double operator_step_factor(KernelType type, double smoothing_ratio)
{
  return bulk_courant_limit<dim>(type, smoothing_ratio, 25) / smoothing_ratio;
}

/// Gershgorin row bound of the particle's corrected-gradient row, rho_a = sum_b |g_b(X_a)| (self
/// term -L_a s_a included), on the lattice of `lattice_row` in units of 1 / dx.
template <int dim>
double lattice_row_norm(KernelType type, double smoothing_ratio)
{
  double rho = 0.0;
  for (const auto& gb : lattice_row<dim>(type, smoothing_ratio).g) rho += gb.norm();
  return rho;
}

/// Per-particle operator weights w_a >= 1 of the stable step (banner, "per-particle operator
/// factor"): dt = alpha beta h0 / sqrt(max_a w_a c_L,a^2). Linearised with a local modulus M the
/// TL-SPH force is K = G^T V M G (Eq. 16-17: f = -G^T V P, P = M G u), G the corrected-gradient
/// operator, (G u)_c = sum_b (u_b - u_c) g_b(X_c); with the lumped mass rho0 V, Gershgorin's theorem
/// on row a of (rho0 V)^-1 K bounds omega_max^2 by max_a (M / rho0) R_a,
///   R_a = (1 / V_a) sum_c V_c |G_ca| rho_c,   rho_c = sum_b |G_cb|  (the row norm of c),
/// G_ca = g_a(X_c) = L_c V_a w_ca (c != a), G_aa = -L_a s_a: a one-time pass over the reference rows
/// (the row of a lists its neighbours c, f_ca = f_ac). On the regular lattice R = rho^2 everywhere,
/// and Gershgorin overestimates the dispersion limit by a constant (rho^2 against max_k |s(k)|^2):
/// w_a = R_a / R_bulk removes that constant, so w = 1 in the bulk (dt = the dispersion limit) and
/// w_a > 1 where a truncated support makes L_a and s_a large (free surfaces, edges, corners).
/// Clamped at 1: no particle runs past the lattice's exact limit (jittered clouds). `h0` and
/// `smoothing_ratio` give the lattice spacing dx = h0 / smoothing_ratio of R_bulk.
template <int dim>
std::vector<double> operator_row_weights(const ReferenceGradients<dim>& grad,
                                         const std::vector<Eigen::Matrix<double, dim, 1>>& X, KernelType type,
                                         double h0, double smoothing_ratio)
{
  const std::size_t n = X.size();
  const auto& rows = grad.rows;
  std::vector<double> rho(n, 0.0);
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < n; ++c) {
    double sum = (grad.correction[c] * grad.self_sum[c]).norm();  // |G_cc|
    for (std::int64_t k = rows.offset[c]; k < rows.offset[c + 1]; ++k)
      if (rows.index[k] != static_cast<std::int32_t>(c)) sum += (grad.correction[c] * grad.plain_gradient(c, k, X)).norm();
    rho[c] = sum;
  }
  const double rho_bulk = lattice_row_norm<dim>(type, smoothing_ratio) * smoothing_ratio / h0;
  const double r_bulk = rho_bulk * rho_bulk;
  std::vector<double> w(n, 1.0);
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    double r = (grad.correction[a] * grad.self_sum[a]).norm() * rho[a];  // c = a
    for (std::int64_t k = rows.offset[a]; k < rows.offset[a + 1]; ++k) {
      const std::int32_t c = rows.index[k];
      if (c == static_cast<std::int32_t>(a)) continue;
      // V_c |G_ca| / V_a = V_c |L_c w_ca|, w_ca = -w_ac (the same f_ac)
      r += grad.volume[c] * (grad.correction[c] * grad.kernel_gradient(a, k, X)).norm() * rho[c];
    }
    w[a] = std::max(1.0, r / r_bulk);
  }
  return w;
}

}  // namespace sphfem::sph
