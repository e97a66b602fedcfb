// Nearly incompressible (compressible, decoupled) neo-Hookean solid.
//
//   W(F) = mu/2 (J^{-2/3} tr C - 3) + U(J),     C = F^T F,  J = det F,
//   U(J) = kappa/4 (J^2 - 1 - 2 ln J)           (Simo & Taylor 1982; Simo & Hughes 1998, Eq. 9.2.6)
//
// U was chosen over kappa/2 (J-1)^2 because it is a barrier (U -> inf as J -> 0+), so an
// explicit run that compresses a particle hard cannot invert it at finite energy; both have
// U''(1) = kappa, so the small-strain bulk modulus is kappa. Stress, Eq. (18):
//
//   P = dW/dF = mu J^{-2/3} (F - tr C / 3 F^{-T}) + J U'(J) F^{-T},   J U'(J) = kappa/2 (J^2 - 1).
//
// Bonet et al. (2004) Sec. 6.2 uses "a nearly incompressible neo-Hookean" law [28 = Bonet & Wood];
// the decoupled form above is that law with a specific volumetric function.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "materials/tensor.h"
#include "materials/wave_speed.h"

namespace sphfem::materials {

/// Per-point response of a hyperelastic or elasto-plastic law.
struct StressResponse {
  Mat3 P;                     ///< first Piola-Kirchhoff stress [Pa]
  double energy_density;      ///< stored (elastic) energy per unit reference volume [J/m^3]
  double dissipation_density; ///< plastic work of this update per unit reference volume [J/m^3]
  /// M_tau >= max_n lambda_max(q(n)), the spatial (Kirchhoff) acoustic tensor's largest eigenvalue
  /// over directions [Pa]: rho0 c_s^2 of the current state (materials/wave_speed.h; = K + 4/3 mu at
  /// F = I). The stable-step rules of both solid solvers read it; unused, it is optimised away.
  double wave_modulus = 0.0;
};

/// History for laws that carry none; an empty type so elastic runs store nothing (issue 7).
struct NoHistory {};

class NeoHookean {
 public:
  using History = NoHistory;
  static constexpr bool has_history = false;

  NeoHookean(double shear_modulus, double bulk_modulus) : mu_(shear_modulus), kappa_(bulk_modulus) {}

  double shear_modulus() const { return mu_; }
  double bulk_modulus() const { return kappa_; }

  /// Longitudinal (P-wave) modulus K + 4/3 mu, for the dilatational wave speed of Eq. (13).
  double p_wave_modulus() const { return kappa_ + 4.0 / 3.0 * mu_; }

  double strain_energy_density(const Mat3& F) const
  {
    const double J = F.determinant();
    if (!(J > 0.0)) return std::numeric_limits<double>::infinity();
    const double I1 = F.squaredNorm();  // tr C
    return 0.5 * mu_ * (j_minus_two_thirds(J) * I1 - 3.0) + 0.25 * kappa_ * (J * J - 1.0 - 2.0 * std::log(J));
  }

  Mat3 first_piola_kirchhoff(const Mat3& F) const
  {
    const double J = F.determinant();
    const Mat3 FinvT = F.inverse().transpose();
    const double I1 = F.squaredNorm();
    return mu_ * j_minus_two_thirds(J) * (F - (I1 / 3.0) * FinvT) + 0.5 * kappa_ * (J * J - 1.0) * FinvT;
  }

  /// Uniform interface with history-dependent laws (history unused). The arithmetic is point()'s,
  /// the same as evaluate_lanes() runs lane by lane.
  SPHFEM_ALWAYS_INLINE StressResponse evaluate(const Mat3& F, const History&, History&) const
  {
    double f[3][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) f[i][k] = F(i, k);
    const Point pt = point(f);
    StressResponse r;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) r.P(i, k) = pt.P[i][k];
    r.energy_density = pt.J > 0.0 ? energy_density(pt) : std::numeric_limits<double>::quiet_NaN();
    r.dissipation_density = 0.0;
    r.wave_modulus = pt.wave;
    return r;
  }

  /// evaluate() at N points at once, one point per lane l of the structure-of-arrays blocks
  /// F[i][k][l] -> P[i][k][l], wave[l] (StressResponse::wave_modulus) and, when `energy` is not
  /// null, energy[l]. The lane loop vectorises (an FE element's 8 Gauss points fill one AVX-512
  /// register; called point by point, the law ran as scalar code and took 80 % of an FE step:
  /// docs/method.md, "The neo-Hookean law in SIMD lanes"); the energy's log runs
  /// after it, only when asked for (outputs). det F <= 0 gives a NaN stress, as evaluate().
  /// `inverse_stretch2` (when not null): materials::inverse_stretch_squared_bound of each lane, from
  /// the cofactors the stress has anyway (the TL-SPH stable step's lambda_min^-2).
  /// One compiled copy (noinline, noclone) for every caller in a binary: inlined, each caller's
  /// loop was vectorised and contracted into FMAs in its own way, and the serial and the MPI
  /// passes of the TL-SPH solid, which must agree bit for bit, differed in the last bits.
  template <int N>
  SPHFEM_ONE_COPY void evaluate_lanes(const double (&F)[3][3][N], double (&P)[3][3][N],
                                                         double (&wave)[N], double* energy,
                                                         double* inverse_stretch2 = nullptr) const
  {
    alignas(64) double J[N], I1[N], Jm23[N];
#pragma omp simd
    for (int l = 0; l < N; ++l) {
      double f[3][3];
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) f[i][k] = F[i][k][l];
      const Point pt = point(f);
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) P[i][k][l] = pt.P[i][k];
      wave[l] = pt.wave;
      if (inverse_stretch2) inverse_stretch2[l] = pt.inverse_stretch2;
      J[l] = pt.J;
      I1[l] = pt.I1;
      Jm23[l] = pt.Jm23;
    }
    if (energy)
      for (int l = 0; l < N; ++l)
        energy[l] = J[l] > 0.0 ? energy_density(Point{{}, 0.0, J[l], I1[l], Jm23[l], 0.0})
                               : std::numeric_limits<double>::quiet_NaN();
  }

  /// M_tau of the state (StressResponse::wave_modulus; materials/wave_speed.h).
  double wave_modulus(const Mat3& F, const History& h) const
  {
    History tmp;
    return evaluate(F, h, tmp).wave_modulus;
  }

 private:
  /// J^(-2/3) through cube_root (std::pow took 10 % of an FE step, std::cbrt 9 %).
  SPHFEM_ALWAYS_INLINE static double j_minus_two_thirds(double J)
  {
    const double c = cube_root(J);
    return 1.0 / (c * c);
  }

  /// The response at one point in plain scalars, branch-free (a select for det F <= 0), so that a
  /// loop over points vectorises (evaluate_lanes) and evaluate() runs the same arithmetic.
  struct Point {
    double P[3][3];
    double wave, J, I1, Jm23;
    double inverse_stretch2;  ///< inverse_stretch_squared_bound(F) (+inf for det F <= 0)
  };
  SPHFEM_ALWAYS_INLINE Point point(const double (&f)[3][3]) const
  {
    // cof(F)_ik = dJ / dF_ik, F^-T = cof(F) / J.
    double c[3][3];
    cofactor(f, c);
    Point pt;
    pt.J = f[0][0] * c[0][0] + f[0][1] * c[0][1] + f[0][2] * c[0][2];
    double I1 = 0.0;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) I1 += f[i][k] * f[i][k];
    pt.I1 = I1;
    const bool ok = pt.J > 0.0;
    const double J = ok ? pt.J : 1.0;  // keeps the masked lanes' arithmetic finite
    pt.Jm23 = j_minus_two_thirds(J);
    // P = mu J^-2/3 (F - I1/3 F^-T) + kappa/2 (J^2 - 1) F^-T  (banner)
    const double a = mu_ * pt.Jm23, p = 0.5 * kappa_ * (J * J - 1.0);
    const double b = (p - a * (I1 / 3.0)) / J;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) pt.P[i][k] = ok ? a * f[i][k] + b * c[i][k] : nan;
    // materials/wave_speed.h with b̄ = J^-2/3 F F^T: mu_bar = mu J^-2/3 I1 / 3,
    // |s|_F = mu J^-2/3 |b - I1 / 3 I|, p = kappa/2 (J^2 - 1). |dev b| from the deviator itself:
    // tr(b^2) - I1^2 / 3 cancels to 1e-16 / 1e-8 at F = I.
    double bb[3][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) bb[i][k] = f[i][0] * f[k][0] + f[i][1] * f[k][1] + f[i][2] * f[k][2];
    const double d0 = bb[0][0] - I1 / 3.0, d1 = bb[1][1] - I1 / 3.0, d2 = bb[2][2] - I1 / 3.0;
    const double dev2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * (bb[0][1] * bb[0][1] + bb[0][2] * bb[0][2] + bb[1][2] * bb[1][2]);
    pt.wave = ok ? kirchhoff_wave_modulus(kappa_, a * I1 / 3.0, a * std::sqrt(dev2), p) : 0.0;
    pt.inverse_stretch2 = ok ? inverse_stretch_squared_bound(c, J) : std::numeric_limits<double>::infinity();
    return pt;
  }

  /// W of the banner at a point with J > 0.
  double energy_density(const Point& pt) const
  {
    return 0.5 * mu_ * (pt.Jm23 * pt.I1 - 3.0) + 0.25 * kappa_ * (pt.J * pt.J - 1.0 - 2.0 * std::log(pt.J));
  }

  double mu_;
  double kappa_;
};

}  // namespace sphfem::materials
