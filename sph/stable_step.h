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
// of the node set (the old rule's length, 0.41 h0 at R/5 of the Taylor bar) does not enter. A free
// surface makes some modes stiffer than the bulk: the linearised limit of finite bodies at X is
// 0.63-0.64 beta (Lanczos, courant_sweep.json: 2-D cantilever 1.475 / 2.292, 3-D cylinder
// 1.926 / 3.063), so alpha = 0.5 keeps a 20 % margin there; the Taylor bar's compressed face
// takes more (docs/method.md, "Time step").
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Dense>

#include "sph/kernels.h"

namespace sphfem::sph {

/// Default safety factor alpha of the TL-SPH solid's stable step (time.courant overrides it),
/// a fraction of the discrete operator's linear bulk limit (measured: docs/method.md).
constexpr double kSphCourant = 0.5;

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
  using Mat = Eigen::Matrix<double, dim, dim>;
  const Kernel<dim> kernel(type, smoothing_ratio);  // dx = 1, h = smoothing_ratio
  const int reach = static_cast<int>(std::ceil(kernel.support())) + 1;
  std::vector<Vec> r;  // X_b - X_a
  std::vector<Vec> g;  // V_b grad W_b(X_a), V_b = 1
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

}  // namespace sphfem::sph
