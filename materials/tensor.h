// Small fixed-size tensor aliases and helpers shared by every constitutive law.
// Laws are always written in 3-D; 2-D (plane strain) callers embed their 2x2 F with F33 = 1
// (see embed_plane_strain / restrict_plane_strain).
#pragma once

#include <cstdint>
#include <cstring>

#include <Eigen/Dense>

namespace sphfem::materials {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

/// Deviatoric part A - tr(A)/3 I.
/// Forces inlining of a constitutive update into the solvers' per-particle / per-Gauss-point
/// loops (GCC otherwise outlines the neo-Hookean update and spills the loop state around the call:
/// 8 % of a TL-SPH step).
#define SPHFEM_ALWAYS_INLINE inline __attribute__((always_inline))
/// One out-of-line copy per binary that no caller's inlining or interprocedural cloning changes
/// (NeoHookean::evaluate_lanes); Clang has no `noclone` (and does not clone such functions).
#if defined(__clang__)
#define SPHFEM_ONE_COPY __attribute__((noinline))
#else
#define SPHFEM_ONE_COPY __attribute__((noinline, noclone))
#endif

inline Mat3 deviator(const Mat3& A) { return A - (A.trace() / 3.0) * Mat3::Identity(); }

/// sqrt(3/2 s:s) of a stress tensor (von Mises equivalent stress).
inline double von_mises(const Mat3& sigma)
{
  const Mat3 s = deviator(sigma);
  return std::sqrt(1.5 * s.cwiseProduct(s).sum());
}

/// 2-D plane strain: the in-plane block of a 3x3 F, completed with F33 = 1.
template <int dim>
inline Mat3 embed_plane_strain(const Eigen::Matrix<double, dim, dim>& F)
{
  if constexpr (dim == 3) {
    return F;
  } else {
    Mat3 F3 = Mat3::Identity();
    F3.template topLeftCorner<2, 2>() = F;
    return F3;
  }
}

/// The in-plane block of a 3x3 tensor (identity map in 3-D).
template <int dim>
inline Eigen::Matrix<double, dim, dim> restrict_plane_strain(const Mat3& A)
{
  return A.template topLeftCorner<dim, dim>();
}

/// Cube root of a positive normal double: exponent/3 bit guess (within ~5 %), then three Halley
/// steps y <- y (y^3 + 2x) / (2y^3 + x) (cubic convergence: 5e-2 -> 1e-5 -> 1e-15 -> rounding);
/// within 1e-15 of std::cbrt, at less than half its cost (the FE F-bar factor runs it 8 times per
/// element and step, the neo-Hookean J^(-2/3) once per particle / Gauss point). The guess divides
/// the high 32 bits of x only (a 32-bit division by a constant is a multiply in SIMD lanes, a 64-bit
/// one has no vector form), so the loops that call it vectorise (NeoHookean::evaluate_lanes); the
/// dropped low word moves the guess by 2^-20 relative, which the first Halley step absorbs.
/// Non-positive or non-finite x give garbage, which only happens with det F <= 0 (flagged).
inline double cube_root(double x)
{
  std::uint64_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  const std::uint32_t hi = static_cast<std::uint32_t>(bits >> 32) / 3u + 0x2A9F7893u;
  bits = static_cast<std::uint64_t>(hi) << 32;
  double y;
  std::memcpy(&y, &bits, sizeof y);
  for (int k = 0; k < 3; ++k) {
    const double y3 = y * y * y;
    y *= (y3 + 2.0 * x) / (2.0 * y3 + x);
  }
  return y;
}

/// The cofactor matrix cof(F)_ik = dJ / dF_ik (F^-T = cof F / J, J = sum_k F_0k cof(F)_0k), in
/// plain scalars: the laws' SIMD lanes and the stretch bound share it (materials/wave_speed.h).
SPHFEM_ALWAYS_INLINE void cofactor(const double (&f)[3][3], double (&c)[3][3])
{
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int k = 0; k < 3; ++k) {
      const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
      c[i][k] = f[i1][k1] * f[i2][k2] - f[i1][k2] * f[i2][k1];
    }
  }
}

/// Cauchy stress from the first Piola-Kirchhoff stress, Eq. (19): J sigma = P F^T.
inline Mat3 cauchy_from_piola(const Mat3& P, const Mat3& F) { return P * F.transpose() / F.determinant(); }

}  // namespace sphfem::materials
