// Hourglass (zero-energy mode) control for the total-Lagrangian corrected-SPH solid, after
// G. C. Ganzenmueller, "An hourglass control algorithm for Lagrangian Smooth Particle
// Hydrodynamics", CMAME 286 (2015) 87-106, doi:10.1016/j.cma.2014.12.005 (also LAMMPS
// pair_smd_tlsph, whose amplitude is half of this one).
//
// Why: F_a of Eq. (16) is one evaluation per particle, so a displacement field that the gradient
// stencil does not see -- on a regular lattice the checkerboard u_b = (-1)^(i+j) U, whose
// differences u_b - u_a are even in X_b - X_a while the gradients are odd -- leaves F, hence P and
// the force of Eq. (17), unchanged: the mode costs no energy and is not resisted.
// What: F_a predicts where a neighbour should be; the hourglass error of the pair is the
// difference between that prediction and the actual separation (reference X_ab = X_b - X_a,
// current x_ab = x_b - x_a, r = |x_ab|),
//   eps^a_ab = F_a X_ab - x_ab,      delta^a_ab = eps^a_ab . x_ab / r,
// and a central penalty force, scaled with Young's modulus E and the kernel, restores it:
//   f_ab = -1/2 alpha E (V_a V_b W(|X_ab|) / |X_ab|^2) (delta^a_ab + delta^b_ab) x_ab / r,
//   delta^a + delta^b = [(F_a + F_b) X_ab - 2 x_ab] . x_ab / r,
// f_a = sum_b f_ab. f_ba = -f_ab (bitwise: every factor flips sign exactly), so linear momentum
// is conserved; the force is central, so angular momentum is too. For an affine motion x = F X + c
// every eps vanishes: the control leaves homogeneous deformations (and rigid motions) alone.
// The force is not the gradient of a potential (F_a depends on the neighbours, which the penalty
// ignores), so its work is not booked: with alpha > 0 the energy balance of io/solid_recorder.h
// includes it as an error, small for smooth motions (tests/verification/test_stability.cpp).
//
// Off by default (sph.hourglass_coefficient = 0: the pass is not built). On a regular lattice the
// checkerboard gets the frequency (interior, F = I; checkerboard_frequency() below)
//   omega_hg^2 = 2 alpha (E / rho0) V sum_{b odd} W(r_b) (n_b . e)^2 / r_b^2,
// with e the mode's direction and the sum over the neighbours of the other colour; it adds to the
// stiffness, so a large alpha lowers the stable Courant number.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Dense>

#include "sph/kernels.h"
#include "sph/neighbour_search.h"

namespace sphfem::sph {

template <int dim>
class HourglassControl {
 public:
  using Point = Eigen::Matrix<double, dim, 1>;
  using Mat = Eigen::Matrix<double, dim, dim>;

  /// `rows` are the fixed reference neighbour lists (self included, symmetric); the same X and rows
  /// are passed to every call (the object keeps only the per-pair stiffness, so it can be moved
  /// with the solver that owns the rows).
  HourglassControl(const std::vector<Point>& X, const std::vector<double>& volume, const NeighbourRows& rows,
                   const Kernel<dim>& kernel, double coefficient, double youngs_modulus)
      : coefficient_(coefficient)
  {
    stiffness_.assign(rows.index.size(), 0.0);
    const std::size_t n = X.size();
    for (std::size_t a = 0; a < n; ++a)
      for (std::int64_t k = rows.offset[a]; k < rows.offset[a + 1]; ++k) {
        const std::size_t b = static_cast<std::size_t>(rows.index[k]);
        if (b == a) continue;
        const double R2 = (X[b] - X[a]).squaredNorm();
        stiffness_[k] = 0.5 * coefficient * youngs_modulus * volume[a] * volume[b] * kernel.value(std::sqrt(R2)) / R2;
      }
  }

  double coefficient() const { return coefficient_; }

  /// f_a = sum_b f_ab (header formula) of row a: reads X, x and F of a and of its neighbours only
  /// (under MPI the solver receives x_b and F_b of the halo first: sph/total_lagrangian.cpp).
  Point force_at(std::size_t a, const std::vector<Point>& X, const NeighbourRows& rows, const std::vector<Point>& x,
                 const std::vector<Mat>& F) const
  {
    Point fa = Point::Zero();
    for (std::int64_t k = rows.offset[a]; k < rows.offset[a + 1]; ++k) {
      const std::size_t b = static_cast<std::size_t>(rows.index[k]);
      if (b == a) continue;
      const Point Xab = X[b] - X[a];
      const Point xab = x[b] - x[a];
      const Mat Fsum = F[a] + F[b];
      const Point err = Fsum * Xab - 2.0 * xab;  // eps^a + eps^b
      const double r2 = xab.squaredNorm();
      // f_ab = -c_ab (delta^a + delta^b) x_ab / r = -c_ab (err . x_ab) x_ab / r^2
      fa -= (stiffness_[k] * err.dot(xab) / r2) * xab;
    }
    return fa;
  }

  /// f_a = force_at(a) for every a, gathered over row a (no atomics).
  void forces(const std::vector<Point>& X, const NeighbourRows& rows, const std::vector<Point>& x,
              const std::vector<Mat>& F, std::vector<Point>& f) const
  {
    const std::size_t n = x.size();
    f.resize(n);
#pragma omp parallel for schedule(static)
    for (std::size_t a = 0; a < n; ++a) f[a] = force_at(a, X, rows, x, F);
  }

  /// acc_a += f_a / m_a.
  void add_accelerations(const std::vector<Point>& X, const NeighbourRows& rows, const std::vector<Point>& x,
                         const std::vector<Mat>& F, const std::vector<double>& mass, std::vector<Point>& acc) const
  {
    forces(X, rows, x, F, force_);
    const std::size_t n = x.size();
#pragma omp parallel for schedule(static)
    for (std::size_t a = 0; a < n; ++a) acc[a] += force_[a] / mass[a];
  }

  /// Penalty energy Phi = sum_pairs 1/4 c_ab (delta^a + delta^b)^2, of which f_ab is -dPhi/dx_a
  /// at frozen F_a, F_b (the part the force keeps); a diagnostic, not booked by the solver.
  double energy(const std::vector<Point>& X, const NeighbourRows& rows, const std::vector<Point>& x,
                const std::vector<Mat>& F) const
  {
    double e = 0.0;
    const std::size_t n = x.size();
#pragma omp parallel for schedule(static) reduction(+ : e)
    for (std::size_t a = 0; a < n; ++a)
      for (std::int64_t k = rows.offset[a]; k < rows.offset[a + 1]; ++k) {
        const std::size_t b = static_cast<std::size_t>(rows.index[k]);
        if (b == a) continue;
        const Point xab = x[b] - x[a];
        const double s = ((F[a] + F[b]) * (X[b] - X[a]) - 2.0 * xab).dot(xab);
        e += 0.125 * stiffness_[k] * s * s / xab.squaredNorm();  // 1/4 c s^2 / r^2, each pair seen twice
      }
    return e;
  }

  /// omega_hg of the checkerboard along the unit vector e for an interior particle of a regular
  /// lattice of spacing dx (header formula), E / rho0 = youngs_modulus / density.
  static double checkerboard_frequency(const Kernel<dim>& kernel, double dx, double coefficient,
                                       double youngs_modulus, double density, const Point& e)
  {
    const double V = std::pow(dx, dim);
    const int reach = static_cast<int>(std::ceil(kernel.support() / dx)) + 1;
    double sum = 0.0;
    Eigen::Matrix<int, dim, 1> i = Eigen::Matrix<int, dim, 1>::Constant(-reach);
    while (true) {
      const int parity = i.sum() & 1;
      if (parity) {
        const Point Xb = dx * i.template cast<double>();
        const double r = Xb.norm();
        if (r < kernel.support()) sum += kernel.value(r) * std::pow(Xb.dot(e) / r, 2) / (r * r);
      }
      int d = 0;
      while (d < dim && ++i[d] > reach) i[d++] = -reach;
      if (d == dim) break;
    }
    return std::sqrt(2.0 * coefficient * youngs_modulus / density * V * sum);
  }

 private:
  double coefficient_;
  std::vector<double> stiffness_;  ///< c_ab = 1/2 alpha E V_a V_b W(|X_ab|) / |X_ab|^2, per pair
  mutable std::vector<Point> force_;
};

}  // namespace sphfem::sph
