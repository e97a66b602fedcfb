// Wave-speed bounds of the solid laws from the current state: the c of the stable-step rules of
// both solid solvers (docs/method.md, "Time step"; issue 13).
//
// Acoustic tensor. A plane wave u = U f(N.X - c_L t) in the reference configuration propagates
// with rho0 c_L^2 an eigenvalue of Q_ik(N) = A_iJkL N_J N_L, A = dP/dF the first elasticity tensor
// (Marsden & Hughes 1983, Sec. 6.2). For a law written in the Kirchhoff stress tau(F) = P F^T,
// P = tau F^-T, differentiating (dF^-1 = -F^-1 dF F^-1) and collecting the spatial tangent c of the
// Oldroyd rate of tau (Simo & Hughes 1998, Sec. 7.1) gives, with n = F^-T N (|n| != 1),
//   Q_ik(N) = c_ijkl n_j n_l + delta_ik (n . tau n) = |n|^2 q_ik(n / |n|),
// q the spatial (Kirchhoff) acoustic tensor: the current-configuration speed c_s with
// rho0 c_s^2 = lambda_max(q) (independent of the direction's stretch), and the Lagrangian speed
//   rho0 c_L^2 = max_N |F^-T N|^2 lambda_max(q)  <=  lambda_max(C^-1) max_n lambda_max(q(n)),
// i.e. c_L ~ c_s / lambda across a direction compressed to a stretch lambda (C = F^T F).
//
// The laws (neo_hookean.h, j2_simo1992.h) return M_tau >= max_n lambda_max(q(n)) as
// StressResponse::wave_modulus, from quantities their stress update has anyway. For
// tau = p I + s, p = J U'(J) = kappa/2 (J^2 - 1), s = mu dev b̄, mu_bar = mu tr(b̄)/3, the tangent is
// (Simo & Hughes 1998, Eq. 9.2.11 with U of neo_hookean.h)
//   c = kappa J^2 1(x)1 - 2 p I4 + 2 mu_bar (I4 - 1/3 1(x)1) - 2/3 (s(x)1 + 1(x)s),
// so, with n a unit vector,
//   q(n) = kappa n(x)n + kappa (1 - J^2)/2 (I - n(x)n)          eigenvalues kappa, kappa (1-J^2)/2 <= kappa
//        + mu_bar (4/3 n(x)n + (I - n(x)n))                     eigenvalues 4/3 mu_bar, mu_bar
//        - 2/3 ((s n)(x)n + n(x)(s n))                          largest eigenvalue <= 4/3 |s|_2
//        + (n . tau n) I                                        <= lambda_max(tau) <= p + sqrt(2/3) |s|_F
// and lambda_max of a sum is at most the sum of the lambda_max:
//   M_tau = kappa + 4/3 mu_bar + (4/3 + sqrt(2/3)) |s|_F + p.
// At F = I this is kappa + 4/3 mu, the P-wave modulus of Eq. (13), exactly. J2 plasticity
// (j2_simo1992.h) evaluates the same expression with b̄ = b̄e and the returned s: its tangent is the
// elastic one in the elastic range, and the radial return only softens the deviatoric part
// (dev c_alg = 2 mu_bar theta (I4 - 1/3 1(x)1 - ...) - ..., theta <= 1; Simo & Hughes Box 9.2), so
// the elastic M_tau bounds it too. The softening is real (a flowing copper particle's
// longitudinal modulus along the flow direction falls from K + 4/3 mu to about K, c by 17 %), but
// its transverse (shear) waves keep mu theta ~ mu, and a direction-resolved bound needs the full
// consistent tangent per particle and step; not taken (docs/method.md).
//
// lambda_max(C^-1) needs no eigen-solver: for a symmetric positive 3x3 S with m = tr S / 3 and
// s^2 = tr(S^2)/3 - m^2, lambda_max <= m + sqrt(2) s (Wolkowicz & Styan 1980, Linear Algebra
// Appl. 29:471, Thm. 2.1 with n = 3), with equality when the two smaller eigenvalues are equal:
// exact at F = I and for axisymmetric states (uniaxial compression, the Taylor bar's axis).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "materials/tensor.h"

namespace sphfem::materials {

/// (4/3 + sqrt(2/3)): the factor of |s|_F in M_tau (banner).
constexpr double kDeviatorWaveFactor = 4.0 / 3.0 + 0.81649658092772603273;

/// M_tau of the banner from the state's Kirchhoff pressure p, mu_bar = mu tr(b̄)/3 and |s|_F.
inline double kirchhoff_wave_modulus(double kappa, double mu_bar, double s_norm, double p)
{
  return kappa + 4.0 / 3.0 * mu_bar + kDeviatorWaveFactor * s_norm + p;
}

/// The bound below from the cofactor matrix c[i][K] = cof(F)_iK = dJ/dF_iK and J = det F > 0, in
/// plain scalars (the laws' SIMD lanes call it: NeoHookean::evaluate_lanes). C^-1 = cof(F)^T cof(F)
/// / J^2, so S_IJ = (c_I . c_J) / J^2 with c_I the columns of the cofactor matrix.
SPHFEM_ALWAYS_INLINE double inverse_stretch_squared_bound(const double (&c)[3][3], double J)
{
  double S[3][3];
  for (int I = 0; I < 3; ++I)
    for (int K = 0; K < 3; ++K) S[I][K] = c[0][I] * c[0][K] + c[1][I] * c[1][K] + c[2][I] * c[2][K];
  const double m = (S[0][0] + S[1][1] + S[2][2]) / 3.0;
  const double tr_s2 = S[0][0] * S[0][0] + S[1][1] * S[1][1] + S[2][2] * S[2][2] +
                       2.0 * (S[0][1] * S[0][1] + S[0][2] * S[0][2] + S[1][2] * S[1][2]);
  const double var = std::max(0.0, tr_s2 / 3.0 - m * m);
  return (m + std::sqrt(2.0 * var)) / (J * J);
}

/// Upper bound of lambda_max(C^-1) = 1 / lambda_min^2 (lambda_min the smallest principal stretch)
/// by the trace bound of the banner. Exact for axisymmetric F^T F. Returns +inf for det F <= 0 or
/// a non-finite F.
inline double inverse_stretch_squared_bound(const Mat3& F)
{
  double f[3][3], c[3][3];
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) f[i][k] = F(i, k);
  cofactor(f, c);
  const double J = f[0][0] * c[0][0] + f[0][1] * c[0][1] + f[0][2] * c[0][2];
  if (!(J > 0.0) || !std::isfinite(J)) return std::numeric_limits<double>::infinity();
  return inverse_stretch_squared_bound(c, J);
}

/// rho0 c_L^2 bound: lambda_max(C^-1) M_tau (banner), for any law's response at F.
inline double lagrangian_wave_modulus(const Mat3& F, double kirchhoff_modulus)
{
  return inverse_stretch_squared_bound(F) * kirchhoff_modulus;
}

}  // namespace sphfem::materials
