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

  /// Uniform interface with history-dependent laws (history unused).
  SPHFEM_ALWAYS_INLINE StressResponse evaluate(const Mat3& F, const History&, History&) const
  {
    const double J = F.determinant();
    if (!(J > 0.0)) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      return {Mat3::Constant(nan), nan, 0.0};
    }
    const Mat3 FinvT = F.inverse().transpose();
    const double I1 = F.squaredNorm();
    const double Jm23 = j_minus_two_thirds(J);
    StressResponse r;
    r.P = mu_ * Jm23 * (F - (I1 / 3.0) * FinvT) + 0.5 * kappa_ * (J * J - 1.0) * FinvT;
    r.energy_density = 0.5 * mu_ * (Jm23 * I1 - 3.0) + 0.25 * kappa_ * (J * J - 1.0 - 2.0 * std::log(J));
    r.dissipation_density = 0.0;
    // materials/wave_speed.h with b̄ = J^-2/3 F F^T: mu_bar = mu J^-2/3 I1 / 3,
    // |s|_F = mu J^-2/3 |b - I1 / 3 I|, p = kappa/2 (J^2 - 1).
    // |dev b| from the deviator itself: tr(b^2) - I1^2 / 3 cancels to 1e-16 / 1e-8 at F = I.
    Mat3 dev_b = F * F.transpose();
    dev_b.diagonal().array() -= I1 / 3.0;
    const double s_norm = mu_ * Jm23 * dev_b.norm();
    r.wave_modulus = kirchhoff_wave_modulus(kappa_, mu_ * Jm23 * I1 / 3.0, s_norm, 0.5 * kappa_ * (J * J - 1.0));
    return r;
  }

  /// M_tau of the state (StressResponse::wave_modulus; materials/wave_speed.h).
  double wave_modulus(const Mat3& F, const History& h) const
  {
    History tmp;
    return evaluate(F, h, tmp).wave_modulus;
  }

 private:
  /// J^(-2/3) through cube_root (std::pow took 10 % of an FE step, std::cbrt 9 %).
  static double j_minus_two_thirds(double J)
  {
    const double c = cube_root(J);
    return 1.0 / (c * c);
  }

  double mu_;
  double kappa_;
};

}  // namespace sphfem::materials
