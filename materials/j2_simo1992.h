// Finite-strain von Mises (J2) plasticity with linear isotropic hardening: multiplicative split
// F = F^e F^p, isochoric plastic flow, and the neo-Hookean law of neo_hookean.h as the elastic part.
//
// Model (Simo 1988, CMAME 66:199 and 68:1; Simo & Hughes 1998, "Computational Inelasticity", Ch. 9):
//   b̄e = J^{-2/3} F C_p^{-1} F^T               isochoric elastic left Cauchy-Green tensor
//   W  = mu/2 (tr b̄e - 3) + U(J),  U(J) = kappa/4 (J^2 - 1 - 2 ln J)     (the same W as neo_hookean.h)
//   tau = J U'(J) I + s,  s = mu dev b̄e,  J U'(J) = kappa/2 (J^2 - 1)      (Kirchhoff stress)
//   f  = |s| - sqrt(2/3) (sigma_y0 + H alpha) <= 0,   alpha = equivalent plastic strain
//
// Return map: Simo & Hughes Box 9.1 (Simo 1988), written total-Lagrangian. The history is the
// plastic metric C_p^{-1} (and alpha) at t_n, so the trial state is a function of F_{n+1} alone:
//   b̄e_tr = J^{-2/3} F_{n+1} C_p^{-1} F_{n+1}^T,  s_tr = mu dev b̄e_tr,  f_tr = |s_tr| - sqrt(2/3) sigma_y(alpha_n)
//   f_tr > 0:  mu_bar = mu tr(b̄e_tr) / 3,  dgamma = f_tr / (2 mu_bar + 2/3 H)   (closed form, linear hardening)
//              s = s_tr - 2 mu_bar dgamma s_tr/|s_tr|,  alpha += sqrt(2/3) dgamma   (so f = 0 after the step)
//              b̄e = s/mu + beta I,  beta such that det b̄e = 1
//              C_p^{-1} = J^{2/3} F^{-1} b̄e F^{-T}                                  (det C_p^{-1} = 1)
// Box 9.1 as printed sets beta = tr(b̄e_tr)/3, which keeps the trace but not det b̄e = 1; solving the
// cubic det(I + s/mu + beta I) = 1 instead (the volume-preserving modification Simo & Hughes discuss
// with the algorithm) makes the plastic flow exactly isochoric.
//
// Why this map and not the principal logarithmic-stretch one (Simo 1992, de Souza Neto Box 14.3):
//  - its elastic part is exactly neo_hookean.h (same W, same stress to rounding when the bar never
//    yields), so the elastic response of every case and both solvers shares one law;
//  - it is closed form: no 3x3 spectral decomposition per particle and step (an explicit run evaluates
//    the law ~1e9 times at R/10) and, being explicit, the solvers need no consistent tangent, which is
//    where the log map's advantage (the small-strain algorithm and tangent in log strains) lies.
//
// Plastic dissipation of an update (per reference volume): D = int sigma_y(alpha) dalpha
// = (sigma_y0 + H (alpha_n + alpha_{n+1}) / 2) (alpha_{n+1} - alpha_n), exact for linear hardening:
// for the flow L_v b_e = -2 gamma n b_e on the yield surface the plastic power is
// -1/2 mu tr(L_v b̄e) = gamma |s| = sqrt(2/3) gamma sigma_y = sigma_y dalpha/dt at any strain. Box 9.1's
// discrete flow (mu_bar, then det b̄e = 1) releases this to second order in the elastic strain,
// ~(sigma_y/mu)^2 = 1e-4 of the plastic work for copper (tests/unit/test_j2_plasticity.cpp). All
// plastic work counts as dissipated, none is stored in the hardening (issue 4: K + W + D = K0).
// Not chosen: W(F, C_p,n) - W(F, C_p,n+1), the energy the return removes at fixed F. It exceeds the
// plastic work by mu |de^p|^2 per step, and an explicit impact step carries strain increments
// comparable to the elastic range (Taylor bar: v/c = 5 % times the Courant number, against
// sigma_y/mu ~ 1 %), which made that excess O(1) of the dissipation (K + W + D grew 8 % per us).
//
// Precision: the law works with deviations from the identity (H = F - I, the stored C_p^{-1} - I,
// b̄e - I, J - 1 via log1p/expm1), so stresses keep full relative precision at strains of 1e-10; a
// small-strain limit can then be checked to 1e-8 (tests/unit/test_j2_plasticity.cpp). Forming b̄e
// from F directly would cost 1e-16/strain of relative accuracy.
#pragma once

#include <cmath>
#include <limits>

#include "materials/neo_hookean.h"
#include "materials/tensor.h"
#include "materials/wave_speed.h"

namespace sphfem::materials {

class J2Plasticity {
 public:
  struct History {
    /// C_p^{-1} - I (symmetric, det C_p^{-1} = 1): the plastic metric, stored as its deviation
    /// from the identity to keep small plastic strains at full precision.
    Mat3 inverse_plastic_metric_deviation = Mat3::Zero();
    double equivalent_plastic_strain = 0.0;  ///< alpha = sqrt(2/3) sum dgamma [-]

    Mat3 inverse_plastic_metric() const { return Mat3::Identity() + inverse_plastic_metric_deviation; }
  };
  static constexpr bool has_history = true;
  static constexpr bool has_lanes = false;  ///< the return map branches per point: evaluate() only

  /// E [Pa], nu [-], initial yield stress sigma_y0 [Pa], linear hardening modulus H [Pa]
  /// (sigma_y = sigma_y0 + H alpha).
  J2Plasticity(double youngs_modulus, double poisson_ratio, double yield_stress, double hardening_modulus)
      : mu_(youngs_modulus / (2.0 * (1.0 + poisson_ratio))),
        kappa_(youngs_modulus / (3.0 * (1.0 - 2.0 * poisson_ratio))),
        sigma_y0_(yield_stress),
        H_(hardening_modulus)
  {
  }

  double shear_modulus() const { return mu_; }
  double bulk_modulus() const { return kappa_; }
  double yield_stress() const { return sigma_y0_; }
  double hardening_modulus() const { return H_; }
  double p_wave_modulus() const { return kappa_ + 4.0 / 3.0 * mu_; }
  double flow_stress(double alpha) const { return sigma_y0_ + H_ * alpha; }

  /// Stress, energy and dissipation at F from the history at t_n; writes the history at t_{n+1}.
  /// `updated` may alias `old`.
  /// Always inlined (as neo_hookean.h): an out-of-line copy is compiled in whichever translation
  /// unit the linker keeps, with that unit's inlining and FMA-contraction choices, so its rounding
  /// changed with unrelated edits to its callers; inlined, the stress stays in registers too.
  SPHFEM_ALWAYS_INLINE StressResponse evaluate(const Mat3& F, const History& old, History& updated) const
  {
    const Mat3 I = Mat3::Identity();
    const Mat3 Hd = F - I;
    const double jm1 = det_minus_one(Hd);
    if (!(jm1 > -1.0) || !std::isfinite(jm1)) return failed(updated);
    const double lnJ = std::log1p(jm1);
    const double Jm23m1 = isochoric_factor_minus_one(lnJ);
    const Mat3 Bt = trial_deviation(F, Hd, 1.0 + Jm23m1, Jm23m1, old);  // b̄e_tr - I
    const Mat3 s_tr = mu_ * deviator(Bt);
    const double norm_tr = s_tr.norm();
    const double alpha_n = old.equivalent_plastic_strain;
    const double f_tr = norm_tr - kSqrt23 * flow_stress(alpha_n);
    const double JUp = 0.5 * kappa_ * jm1 * (2.0 + jm1);                 // J U'(J) = kappa/2 (J^2 - 1)
    const double U = 0.25 * kappa_ * (jm1 * (2.0 + jm1) - 2.0 * lnJ);    // U(J)
    const Mat3 FinvT = F.inverse().transpose();

    StressResponse r;
    if (!(f_tr > 0.0)) {
      if (&updated != &old) updated = old;
      Mat3 tau = s_tr;
      tau.diagonal().array() += JUp;
      r.P = tau * FinvT;
      r.energy_density = 0.5 * mu_ * Bt.trace() + U;
      r.dissipation_density = 0.0;
      r.wave_modulus = kirchhoff_wave_modulus(kappa_, mu_ * (1.0 + Bt.trace() / 3.0), norm_tr, JUp);  // wave_speed.h
      return r;
    }
    const double mu_bar = mu_ * (1.0 + Bt.trace() / 3.0);
    const double dgamma = f_tr / (2.0 * mu_bar + 2.0 / 3.0 * H_);
    const Mat3 s = (1.0 - 2.0 * mu_bar * dgamma / norm_tr) * s_tr;
    Mat3 B = s / mu_;  // b̄e - I = s/mu + beta I, det b̄e = 1
    B.diagonal().array() += unimodular_shift(B);
    // C_p^{-1} - I = J^{2/3} F^{-1} (I + B) F^{-T} - I, with F^{-1} = I + K, K = -F^{-1} H.
    const Mat3 Finv = FinvT.transpose();
    const Mat3 K = -Finv * Hd;
    const Mat3 X = K + K.transpose() + K * K.transpose() + Finv * B * FinvT;
    const double J23m1 = -Jm23m1 / (1.0 + Jm23m1);  // J^{2/3} - 1 = 1 / J^{-2/3} - 1, no cancellation
    Mat3 G = (1.0 + J23m1) * X;
    G.diagonal().array() += J23m1;
    updated.inverse_plastic_metric_deviation = 0.5 * (G + G.transpose());
    updated.equivalent_plastic_strain = alpha_n + kSqrt23 * dgamma;

    Mat3 tau = s;
    tau.diagonal().array() += JUp;
    r.P = tau * FinvT;
    r.energy_density = 0.5 * mu_ * B.trace() + U;
    // int sigma_y(alpha) dalpha over the update, exact for linear hardening (banner).
    r.dissipation_density = (sigma_y0_ + 0.5 * H_ * (2.0 * alpha_n + kSqrt23 * dgamma)) * (kSqrt23 * dgamma);
    // The elastic bound at the returned state (b̄e = I + B, s): the return only softens the
    // deviatoric tangent (materials/wave_speed.h).
    r.wave_modulus = kirchhoff_wave_modulus(kappa_, mu_ * (1.0 + B.trace() / 3.0), s.norm(), JUp);
    return r;
  }

  /// M_tau of the state (F, history at t_n) after its update (StressResponse::wave_modulus).
  double wave_modulus(const Mat3& F, const History& old) const
  {
    History tmp;
    return evaluate(F, old, tmp).wave_modulus;
  }

  /// f = |s| - sqrt(2/3) sigma_y(alpha) of the state (F, history): <= 0 (to rounding) after every
  /// committed update.
  double yield_function(const Mat3& F, const History& h) const
  {
    const Mat3 Hd = F - Mat3::Identity();
    const double lnJ = std::log1p(det_minus_one(Hd));
    const double Jm23m1 = isochoric_factor_minus_one(lnJ);
    const Mat3 B = trial_deviation(F, Hd, 1.0 + Jm23m1, Jm23m1, h);
    return (mu_ * deviator(B)).norm() - kSqrt23 * flow_stress(h.equivalent_plastic_strain);
  }

  /// Isochoric elastic left Cauchy-Green tensor b̄e of the state (F, history).
  Mat3 elastic_left_cauchy_green(const Mat3& F, const History& h) const
  {
    const Mat3 Hd = F - Mat3::Identity();
    const double lnJ = std::log1p(det_minus_one(Hd));
    const double Jm23m1 = isochoric_factor_minus_one(lnJ);
    return Mat3::Identity() + trial_deviation(F, Hd, 1.0 + Jm23m1, Jm23m1, h);
  }

 private:
  static constexpr double kSqrt23 = 0.81649658092772603273;  // sqrt(2/3)

  /// det(I + A) - 1 = tr A + I2(A) + det A, without the cancellation of det(I + A) - 1.
  static double det_minus_one(const Mat3& A)
  {
    const double i2 = A(0, 0) * A(1, 1) + A(1, 1) * A(2, 2) + A(0, 0) * A(2, 2) - A(0, 1) * A(1, 0) -
                      A(1, 2) * A(2, 1) - A(0, 2) * A(2, 0);
    return A.trace() + i2 + A.determinant();
  }

  /// J^{-2/3} - 1 from ln J at full relative precision; the law then takes J^{-2/3} as 1 plus it
  /// and J^{2/3} - 1 as -(J^{-2/3} - 1) / J^{-2/3} (no cancellation either), so the law calls one
  /// transcendental besides log1p instead of three (exp, expm1, expm1: 4-5 % of a J2 Taylor-bar step).
  SPHFEM_ALWAYS_INLINE static double isochoric_factor_minus_one(double lnJ) { return std::expm1(-2.0 / 3.0 * lnJ); }

  /// b̄e_tr - I = J^{-2/3} (b - I) + (J^{-2/3} - 1) I with b - I = H + H^T + H H^T + F (C_p^{-1} - I) F^T.
  /// A particle that never yielded has C_p^{-1} - I = 0 exactly: its F G F^T (two 3x3 products,
  /// most of this function) is skipped, which leaves b - I bitwise the same (adding a zero).
  SPHFEM_ALWAYS_INLINE static Mat3 trial_deviation(const Mat3& F, const Mat3& Hd, double Jm23, double Jm23m1,
                                                   const History& h)
  {
    const Mat3& G = h.inverse_plastic_metric_deviation;
    Mat3 b = Hd + Hd.transpose() + Hd * Hd.transpose();
    if (!(G.array() == 0.0).all()) b += F * G * F.transpose();
    Mat3 B = Jm23 * b;
    B.diagonal().array() += Jm23m1;
    return B;
  }

  /// beta with det((1 + beta) I + A) = 1 for a (nearly) traceless symmetric A, by Newton on
  /// beta (3 + 3 beta + beta^2) + a1 (1+beta)^2 + a2 (1+beta) + a3 = 0 (a1, a2, a3 the invariants of A).
  static double unimodular_shift(const Mat3& A)
  {
    const double a1 = A.trace();
    const double a2 = A(0, 0) * A(1, 1) + A(1, 1) * A(2, 2) + A(0, 0) * A(2, 2) - A(0, 1) * A(1, 0) -
                      A(1, 2) * A(2, 1) - A(0, 2) * A(2, 0);
    const double a3 = A.determinant();
    double beta = -(a1 + a2 + a3) / 3.0;
    for (int it = 0; it < 20; ++it) {
      const double l = 1.0 + beta;
      const double g = beta * (3.0 + 3.0 * beta + beta * beta) + a1 * l * l + a2 * l + a3;
      const double dg = 3.0 * l * l + 2.0 * a1 * l + a2;
      const double step = g / dg;
      beta -= step;
      if (std::abs(step) <= 1e-17 * (1.0 + std::abs(beta))) break;
    }
    return beta;
  }

  static StressResponse failed(History&)
  {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {Mat3::Constant(nan), nan, 0.0};
  }

  double mu_, kappa_, sigma_y0_, H_;
};

}  // namespace sphfem::materials
