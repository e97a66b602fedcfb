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
// b̄e - I, J - 1, J^{-2/3} - 1 from the cube root of J, ln J by log1p), so stresses keep full
// relative precision at strains of 1e-10; a small-strain limit can then be checked to 1e-8
// (tests/unit/test_j2_plasticity.cpp). Forming b̄e from F directly would cost 1e-16/strain of
// relative accuracy.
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
  /// `updated` may alias `old`. The trial state is trial()'s, the arithmetic evaluate_lanes() runs
  /// lane by lane; a yielding point then takes the return map of the banner.
  /// Always inlined (as neo_hookean.h): an out-of-line copy is compiled in whichever translation
  /// unit the linker keeps, with that unit's inlining and FMA-contraction choices, so its rounding
  /// changed with unrelated edits to its callers; inlined, the stress stays in registers too.
  SPHFEM_ALWAYS_INLINE StressResponse evaluate(const Mat3& F, const History& old, History& updated) const
  {
    const Trial t = trial(F, old);
    if (!t.ok) return failed(updated);
    if (!(t.f_tr > 0.0)) {
      if (&updated != &old) updated = old;
      StressResponse r;
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) r.P(i, k) = t.P[i][k];
      r.energy_density = elastic_energy_density(t.trB, t.jm1);
      r.dissipation_density = 0.0;
      r.wave_modulus = t.wave;
      return r;
    }
    // The return map (return_start, the Newton solve, return_finish: the lanes' arithmetic).
    double f[3][3], sr[3][3], dgamma, a1, a2, a3, beta;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) f[i][k] = F(i, k);
    return_start(t.s, t.trB, t.norm_s, t.f_tr, sr, dgamma, a1, a2, a3, beta);
    for (int it = 0; it < kShiftIterations; ++it)
      if (shift_step(beta, a1, a2, a3)) break;
    const Returned ret = return_finish(f, t.finvT, sr, beta, dgamma, t.Jm23m1, t.JUp, old.equivalent_plastic_strain);
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) updated.inverse_plastic_metric_deviation(i, k) = ret.G[i][k];
    updated.equivalent_plastic_strain = ret.alpha;
    StressResponse r;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) r.P(i, k) = ret.P[i][k];
    r.energy_density = elastic_energy_density(ret.trB, t.jm1);
    r.dissipation_density = ret.dissipation;
    r.wave_modulus = ret.wave;
    return r;
  }

  /// evaluate() at N points at once, one point per lane l: F[i][k][l], the history at t_n
  /// `*old[l]` -> P[i][k][l], wave[l] (StressResponse::wave_modulus), `*updated[l]` (may alias
  /// `old[l]`) and, when not null, energy[l], dissipation[l] and inverse_stretch2[l]
  /// (materials::inverse_stretch_squared_bound, from the cofactors the stress has anyway).
  /// The trial state and the elastic response run in SIMD lanes (trial(): cube root, no log or
  /// exp); when a lane's trial state yields (f_tr > 0), the return map runs in lanes too and is
  /// selected on the yielding ones (its Newton loop runs until every yielding lane has converged,
  /// each lane frozen at its own convergence, so a lane's iterations are those of evaluate()).
  /// A lane's bits depend on its own F and history only. The energy's log1p runs after the lanes,
  /// only when asked for (outputs). One compiled copy per binary (NeoHookean::evaluate_lanes).
  template <int N>
  SPHFEM_ONE_COPY void evaluate_lanes(const double (&F)[3][3][N], const History* const (&old)[N],
                                      History* const (&updated)[N], double (&P)[3][3][N], double (&wave)[N],
                                      double* energy, double* dissipation, double* inverse_stretch2 = nullptr) const
  {
    alignas(64) double G[3][3][N], alpha[N];
    for (int l = 0; l < N; ++l) {
      const Mat3& Gl = old[l]->inverse_plastic_metric_deviation;
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) G[i][k][l] = Gl(i, k);
      alpha[l] = old[l]->equivalent_plastic_strain;
    }
    // What the return map of a yielding lane takes from its trial state (Trial, less B and P).
    alignas(64) double s[3][3][N], finvT[3][3][N], trB[N], norm_s[N], f_tr[N], jm1[N], Jm23m1[N], JUp[N];
    alignas(64) double ok[N];  // 1: det F > 0 and finite (a double: a bool store kept the loop scalar)
#pragma omp simd
    for (int l = 0; l < N; ++l) {
      double f[3][3], g[3][3];
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) {
          f[i][k] = F[i][k][l];
          g[i][k] = G[i][k][l];
        }
      const Trial t = trial(f, g, alpha[l]);
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) {
          P[i][k][l] = t.P[i][k];
          s[i][k][l] = t.s[i][k];
          finvT[i][k][l] = t.finvT[i][k];
        }
      wave[l] = t.wave;
      if (inverse_stretch2) inverse_stretch2[l] = t.inverse_stretch2;
      trB[l] = t.trB;
      norm_s[l] = t.norm_s;
      f_tr[l] = t.f_tr;
      jm1[l] = t.jm1;
      Jm23m1[l] = t.Jm23m1;
      JUp[l] = t.JUp;
      ok[l] = t.ok ? 1.0 : 0.0;
    }
    alignas(64) double yields[N];
    int n_yielding = 0;
    for (int l = 0; l < N; ++l) {
      yields[l] = ok[l] != 0.0 && f_tr[l] > 0.0 ? 1.0 : 0.0;
      n_yielding += yields[l] != 0.0;
    }
    alignas(64) double trB_returned[N];
    if (n_yielding > 0) {
      // The return map in lanes too, selected on the yielding lanes (the others run it on a
      // harmless state: f_tr = 0, |s| = 1).
      alignas(64) double sr[3][3][N], dgamma[N], a1[N], a2[N], a3[N], beta[N], done[N];
#pragma omp simd
      for (int l = 0; l < N; ++l) {
        double st[3][3], sl[3][3];
        for (int i = 0; i < 3; ++i)
          for (int k = 0; k < 3; ++k) st[i][k] = s[i][k][l];
        const bool y = yields[l] != 0.0;
        return_start(st, trB[l], y ? norm_s[l] : 1.0, y ? f_tr[l] : 0.0, sl, dgamma[l], a1[l], a2[l], a3[l], beta[l]);
        for (int i = 0; i < 3; ++i)
          for (int k = 0; k < 3; ++k) sr[i][k][l] = sl[i][k];
        done[l] = y ? 0.0 : 1.0;
      }
      // Newton, every lane frozen from its own convergence on: the iterations evaluate() takes.
      for (int it = 0; it < kShiftIterations; ++it) {
        double all_done = 1.0;
#pragma omp simd reduction(min : all_done)
        for (int l = 0; l < N; ++l) {
          double b = beta[l];
          const bool converged = shift_step(b, a1[l], a2[l], a3[l]);
          beta[l] = done[l] != 0.0 ? beta[l] : b;
          done[l] = done[l] != 0.0 || converged ? 1.0 : 0.0;
          all_done = std::min(all_done, done[l]);
        }
        if (all_done != 0.0) break;
      }
      // Written unconditionally (a select into P kept the loop scalar), picked per lane below.
      alignas(64) double Pr[3][3][N], Gn[3][3][N], wave_returned[N], alpha_n1[N], dissipation_returned[N];
#pragma omp simd
      for (int l = 0; l < N; ++l) {
        double f[3][3], fi[3][3], sl[3][3];
        for (int i = 0; i < 3; ++i)
          for (int k = 0; k < 3; ++k) {
            f[i][k] = F[i][k][l];
            fi[i][k] = finvT[i][k][l];
            sl[i][k] = sr[i][k][l];
          }
        const Returned r = return_finish(f, fi, sl, beta[l], dgamma[l], Jm23m1[l], JUp[l], alpha[l]);
        for (int i = 0; i < 3; ++i)
          for (int k = 0; k < 3; ++k) {
            Pr[i][k][l] = r.P[i][k];
            Gn[i][k][l] = r.G[i][k];
          }
        wave_returned[l] = r.wave;
        trB_returned[l] = r.trB;
        alpha_n1[l] = r.alpha;
        dissipation_returned[l] = yields[l] != 0.0 ? r.dissipation : 0.0;
      }
      if (dissipation)
        for (int l = 0; l < N; ++l) dissipation[l] = dissipation_returned[l];
      for (int l = 0; l < N; ++l)
        if (yields[l] != 0.0) {
          Mat3& G_new = updated[l]->inverse_plastic_metric_deviation;
          for (int i = 0; i < 3; ++i)
            for (int k = 0; k < 3; ++k) {
              P[i][k][l] = Pr[i][k][l];
              G_new(i, k) = Gn[i][k][l];
            }
          wave[l] = wave_returned[l];
          updated[l]->equivalent_plastic_strain = alpha_n1[l];
        }
    } else if (dissipation) {
      for (int l = 0; l < N; ++l) dissipation[l] = 0.0;
    }
    for (int l = 0; l < N; ++l) {
      if (yields[l] == 0.0 && ok[l] != 0.0 && updated[l] != old[l]) *updated[l] = *old[l];
      if (energy)
        energy[l] = ok[l] == 0.0   ? std::numeric_limits<double>::quiet_NaN()
                    : yields[l] != 0.0 ? elastic_energy_density(trB_returned[l], jm1[l])
                                       : elastic_energy_density(trB[l], jm1[l]);
    }
  }

  /// M_tau of the state (F, history at t_n) after its update (StressResponse::wave_modulus).
  double wave_modulus(const Mat3& F, const History& old) const
  {
    History tmp;
    return evaluate(F, old, tmp).wave_modulus;
  }

  /// f = |s| - sqrt(2/3) sigma_y(alpha) of the state (F, history): <= 0 (to rounding) after every
  /// committed update.
  double yield_function(const Mat3& F, const History& h) const { return trial(F, h).f_tr; }

  /// Isochoric elastic left Cauchy-Green tensor b̄e of the state (F, history).
  Mat3 elastic_left_cauchy_green(const Mat3& F, const History& h) const
  {
    const Trial t = trial(F, h);
    Mat3 b;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) b(i, k) = (i == k ? 1.0 : 0.0) + t.B[i][k];
    return b;
  }

 private:
  static constexpr double kSqrt23 = 0.81649658092772603273;  // sqrt(2/3)

  /// The trial state of the banner at one point in plain scalars, branch-free (selects for a
  /// failed point), so that a loop over points vectorises (evaluate_lanes) and evaluate() runs the
  /// same arithmetic. With H = F - I and G = C_p^{-1} - I:
  ///   b - I = H + H^T + H H^T + F G F^T,  b̄e_tr - I = J^{-2/3} (b - I) + (J^{-2/3} - 1) I,
  ///   J^{-2/3} - 1 = -(c - 1)(c + 1) / c^2 with c = J^{1/3} and c - 1 = (J - 1) / (c^2 + c + 1),
  /// all at full relative precision at small strain (banner, "Precision") and without a
  /// transcendental (cube_root is Newton-Halley arithmetic). A point that never yielded has G = 0
  /// exactly, and F G F^T adds exact zeros. F^{-T} = cof F / J.
  struct Trial {
    double B[3][3];      ///< b̄e_tr - I
    double s[3][3];      ///< s_tr = mu dev b̄e_tr
    double finvT[3][3];  ///< F^{-T}
    double P[3][3];      ///< the elastic response (J U' I + s_tr) F^{-T} (NaN for a failed point)
    double trB, norm_s, f_tr, jm1, Jm23m1, JUp, wave, inverse_stretch2;
    bool ok;  ///< det F > 0 and finite
  };
  SPHFEM_ALWAYS_INLINE Trial trial(const double (&f)[3][3], const double (&g)[3][3], double alpha_n) const
  {
    double h[3][3], c[3][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) h[i][k] = f[i][k] - (i == k ? 1.0 : 0.0);
    cofactor(f, c);  // F^-T = cof F / J
    Trial t;
    // det(I + H) - 1 = tr H + I2(H) + det H, without the cancellation of det F - 1.
    const double i2 = h[0][0] * h[1][1] + h[1][1] * h[2][2] + h[0][0] * h[2][2] - h[0][1] * h[1][0] -
                      h[1][2] * h[2][1] - h[0][2] * h[2][0];
    const double deth = h[0][0] * (h[1][1] * h[2][2] - h[1][2] * h[2][1]) -
                        h[0][1] * (h[1][0] * h[2][2] - h[1][2] * h[2][0]) +
                        h[0][2] * (h[1][0] * h[2][1] - h[1][1] * h[2][0]);
    const double jm1_raw = h[0][0] + h[1][1] + h[2][2] + i2 + deth;
    t.ok = jm1_raw > -1.0 && jm1_raw < std::numeric_limits<double>::infinity();
    const double jm1 = t.ok ? jm1_raw : 0.0;  // keeps the masked lanes' arithmetic finite
    t.jm1 = jm1;
    const double J = 1.0 + jm1;
    const double cr = cube_root(J);
    const double cm1 = jm1 / (cr * cr + cr + 1.0);
    t.Jm23m1 = -cm1 * (cr + 1.0) / (cr * cr);
    const double Jm23 = 1.0 + t.Jm23m1;
    // F G F^T
    double fg[3][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) fg[i][k] = f[i][0] * g[0][k] + f[i][1] * g[1][k] + f[i][2] * g[2][k];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) {
        const double b = h[i][k] + h[k][i] + (h[i][0] * h[k][0] + h[i][1] * h[k][1] + h[i][2] * h[k][2]) +
                         (fg[i][0] * f[k][0] + fg[i][1] * f[k][1] + fg[i][2] * f[k][2]);
        t.B[i][k] = Jm23 * b + (i == k ? t.Jm23m1 : 0.0);
      }
    t.trB = t.B[0][0] + t.B[1][1] + t.B[2][2];
    double s2 = 0.0;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) {
        t.s[i][k] = mu_ * (t.B[i][k] - (i == k ? t.trB / 3.0 : 0.0));
        s2 += t.s[i][k] * t.s[i][k];
      }
    t.norm_s = std::sqrt(s2);
    t.f_tr = t.ok ? t.norm_s - kSqrt23 * flow_stress(alpha_n) : -1.0;
    t.JUp = 0.5 * kappa_ * jm1 * (2.0 + jm1);  // J U'(J) = kappa/2 (J^2 - 1)
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) t.finvT[i][k] = c[i][k] / J;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) {
        const double Pik = (t.s[i][0] + (i == 0 ? t.JUp : 0.0)) * t.finvT[0][k] +
                           (t.s[i][1] + (i == 1 ? t.JUp : 0.0)) * t.finvT[1][k] +
                           (t.s[i][2] + (i == 2 ? t.JUp : 0.0)) * t.finvT[2][k];
        t.P[i][k] = t.ok ? Pik : nan;
      }
    t.wave = t.ok ? kirchhoff_wave_modulus(kappa_, mu_ * (1.0 + t.trB / 3.0), t.norm_s, t.JUp) : 0.0;  // wave_speed.h
    t.inverse_stretch2 = t.ok ? inverse_stretch_squared_bound(c, J) : std::numeric_limits<double>::infinity();
    return t;
  }
  SPHFEM_ALWAYS_INLINE Trial trial(const Mat3& F, const History& h) const
  {
    double f[3][3], g[3][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) {
        f[i][k] = F(i, k);
        g[i][k] = h.inverse_plastic_metric_deviation(i, k);
      }
    return trial(f, g, h.equivalent_plastic_strain);
  }

  /// The return map of a yielding trial state (f_tr > 0; banner: Box 9.1 with det b̄e = 1) in plain
  /// scalars, in three parts that the lanes run as three SIMD loops and evaluate() one after the
  /// other: return_start (the radial return of s, the invariants of A = s/mu and Newton's first
  /// guess for the shift beta of b̄e - I = A + beta I), shift_step (Newton on det(I + A + beta I) = 1:
  ///   beta (3 + 3 beta + beta^2) + a1 (1 + beta)^2 + a2 (1 + beta) + a3 = 0,
  /// a point stops when its own step is below 1e-17 (1 + |beta|)), and return_finish (C_p^{-1},
  /// alpha, the stress, the dissipation and the wave bound).
  static constexpr int kShiftIterations = 20;
  struct Returned {
    double P[3][3];
    double G[3][3];  ///< C_p^{-1} - I at t_{n+1} (symmetric)
    double alpha, trB, dissipation, wave;
  };
  SPHFEM_ALWAYS_INLINE void return_start(const double (&s_tr)[3][3], double trB, double norm_s, double f_tr,
                                         double (&s)[3][3], double& dgamma, double& a1, double& a2, double& a3,
                                         double& beta) const
  {
    const double mu_bar = mu_ * (1.0 + trB / 3.0);
    dgamma = f_tr / (2.0 * mu_bar + 2.0 / 3.0 * H_);
    const double factor = 1.0 - 2.0 * mu_bar * dgamma / norm_s;
    double A[3][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) {
        s[i][k] = factor * s_tr[i][k];
        A[i][k] = s[i][k] / mu_;
      }
    a1 = A[0][0] + A[1][1] + A[2][2];
    a2 = A[0][0] * A[1][1] + A[1][1] * A[2][2] + A[0][0] * A[2][2] - A[0][1] * A[1][0] - A[1][2] * A[2][1] -
         A[0][2] * A[2][0];
    a3 = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
         A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    beta = -(a1 + a2 + a3) / 3.0;
  }
  SPHFEM_ALWAYS_INLINE static bool shift_step(double& beta, double a1, double a2, double a3)
  {
    const double l = 1.0 + beta;
    const double g = beta * (3.0 + 3.0 * beta + beta * beta) + a1 * l * l + a2 * l + a3;
    const double dg = 3.0 * l * l + 2.0 * a1 * l + a2;
    const double step = g / dg;
    beta -= step;
    return std::abs(step) <= 1e-17 * (1.0 + std::abs(beta));
  }
  SPHFEM_ALWAYS_INLINE Returned return_finish(const double (&f)[3][3], const double (&finvT)[3][3],
                                              const double (&s)[3][3], double beta, double dgamma, double Jm23m1,
                                              double JUp, double alpha_n) const
  {
    Returned r;
    double B[3][3];  // b̄e - I = s/mu + beta I
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) B[i][k] = s[i][k] / mu_ + (i == k ? beta : 0.0);
    // C_p^{-1} - I = J^{2/3} F^{-1} (I + B) F^{-T} - I, with F^{-1} = I + K, K = -F^{-1} H:
    // X = K + K^T + K K^T + F^{-1} B F^{-T}, C_p^{-1} - I = J^{2/3} X + (J^{2/3} - 1) I.
    double K[3][3], BF[3][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) {
        K[i][k] = -(finvT[0][i] * (f[0][k] - (k == 0 ? 1.0 : 0.0)) + finvT[1][i] * (f[1][k] - (k == 1 ? 1.0 : 0.0)) +
                    finvT[2][i] * (f[2][k] - (k == 2 ? 1.0 : 0.0)));
        BF[i][k] = B[i][0] * finvT[0][k] + B[i][1] * finvT[1][k] + B[i][2] * finvT[2][k];  // B F^{-T}
      }
    const double J23m1 = -Jm23m1 / (1.0 + Jm23m1);  // J^{2/3} - 1 = 1 / J^{-2/3} - 1, no cancellation
    double G[3][3];
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) {
        const double X = K[i][k] + K[k][i] + (K[i][0] * K[k][0] + K[i][1] * K[k][1] + K[i][2] * K[k][2]) +
                         (finvT[0][i] * BF[0][k] + finvT[1][i] * BF[1][k] + finvT[2][i] * BF[2][k]);
        G[i][k] = (1.0 + J23m1) * X + (i == k ? J23m1 : 0.0);
      }
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) r.G[i][k] = 0.5 * (G[i][k] + G[k][i]);
    r.alpha = alpha_n + kSqrt23 * dgamma;
    // P = (s + J U' I) F^{-T}
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k)
        r.P[i][k] = (s[i][0] + (i == 0 ? JUp : 0.0)) * finvT[0][k] + (s[i][1] + (i == 1 ? JUp : 0.0)) * finvT[1][k] +
                    (s[i][2] + (i == 2 ? JUp : 0.0)) * finvT[2][k];
    r.trB = B[0][0] + B[1][1] + B[2][2];
    // int sigma_y(alpha) dalpha over the update, exact for linear hardening (banner).
    r.dissipation = (sigma_y0_ + 0.5 * H_ * (2.0 * alpha_n + kSqrt23 * dgamma)) * (kSqrt23 * dgamma);
    // The elastic bound at the returned state (b̄e = I + B, s): the return only softens the
    // deviatoric tangent (materials/wave_speed.h).
    double s2 = 0.0;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) s2 += s[i][k] * s[i][k];
    r.wave = kirchhoff_wave_modulus(kappa_, mu_ * (1.0 + r.trB / 3.0), std::sqrt(s2), JUp);
    return r;
  }

  /// W = mu/2 tr(b̄e - I) + U(J), U = kappa/4 (J^2 - 1 - 2 ln J), from tr(b̄e - I) and J - 1.
  double elastic_energy_density(double trB, double jm1) const
  {
    return 0.5 * mu_ * trB + 0.25 * kappa_ * (jm1 * (2.0 + jm1) - 2.0 * std::log1p(jm1));
  }

  static StressResponse failed(History&)
  {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {Mat3::Constant(nan), nan, 0.0};
  }

  double mu_, kappa_, sigma_y0_, H_;
};

}  // namespace sphfem::materials
