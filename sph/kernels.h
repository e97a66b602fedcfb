// SPH kernels with compact support 2h, in 2-D and 3-D. W(r, h) = sigma_d / h^d f(q), q = r / h.
//
//   Wendland C2 (Wendland 1995; Dehnen & Aly 2012):  f(q) = (1 - q/2)^4 (2q + 1),  0 <= q < 2,
//       sigma_2 = 7 / (4 pi),  sigma_3 = 21 / (16 pi).
//   Cubic spline (Monaghan & Lattanzio 1985):  f(q) = 1 - 3/2 q^2 + 3/4 q^3 (q < 1),  1/4 (2 - q)^3 (q < 2),
//       sigma_2 = 10 / (7 pi),  sigma_3 = 1 / pi.
//
//   Wendland C4 (the example extension of docs/extending.md; the case key accepts it when built
//   with SPHFEM_EXAMPLE_EXTENSION, cases/CMakeLists.txt):
//       with u = q/2, f = (1 - u)^6 (1 + 6u + 35/3 u^2), 0 <= u < 1 (Wendland 1995; Dehnen & Aly 2012,
//       Table 1: 9/pi and 495/(32 pi) for the support radius H = 2h), so sigma_2 = 9 / (4 pi),
//       sigma_3 = 495 / (256 pi); df/du = -56/3 u (1 - u)^5 (1 + 5u).
//
// The gradient with respect to the evaluation point x of W(x - x_b) is dW/dr (x - x_b) / r.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

namespace sphfem::sph {

enum class KernelType {
  wendland_c2,
  cubic_spline,
  wendland_c4,
};

inline KernelType parse_kernel(const std::string& name)
{
  if (name == "wendland_c2") return KernelType::wendland_c2;
  if (name == "cubic_spline") return KernelType::cubic_spline;
  if (name == "wendland_c4") return KernelType::wendland_c4;
  throw std::invalid_argument("unknown kernel '" + name + "'");
}

template <int dim>
class Kernel {
 public:
  static constexpr double support_factor = 2.0;  ///< support radius / h

  Kernel(KernelType type, double h) : type_(type), h_(h), inv_h_(1.0 / h)
  {
    constexpr double pi = 3.14159265358979323846;
    double sigma;
    if (type == KernelType::wendland_c2)
      sigma = (dim == 2) ? 7.0 / (4.0 * pi) : 21.0 / (16.0 * pi);
    else if (type == KernelType::wendland_c4)
      sigma = (dim == 2) ? 9.0 / (4.0 * pi) : 495.0 / (256.0 * pi);
    else
      sigma = (dim == 2) ? 10.0 / (7.0 * pi) : 1.0 / pi;
    norm_ = sigma * std::pow(inv_h_, dim);
  }

  KernelType type() const { return type_; }
  double h() const { return h_; }
  double support() const { return support_factor * h_; }

  double value(double r) const
  {
    const double q = r * inv_h_;
    if (q >= 2.0) return 0.0;
    if (type_ == KernelType::wendland_c2) {
      const double t = 1.0 - 0.5 * q;
      const double t2 = t * t;
      return norm_ * t2 * t2 * (2.0 * q + 1.0);
    }
    if (type_ == KernelType::wendland_c4) {
      const double u = 0.5 * q, t = 1.0 - u, t2 = t * t;
      return norm_ * t2 * t2 * t2 * (1.0 + 6.0 * u + 35.0 / 3.0 * u * u);
    }
    if (q < 1.0) return norm_ * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
    const double t = 2.0 - q;
    return norm_ * 0.25 * t * t * t;
  }

  /// (1/r) dW/dr, so that grad W = gradient_factor(r) * (x - x_b); finite at r = 0.
  double gradient_factor(double r) const
  {
    const double q = r * inv_h_;
    if (q >= 2.0) return 0.0;
    const double c = norm_ * inv_h_ * inv_h_;
    if (type_ == KernelType::wendland_c2) {
      // d/dq [(1 - q/2)^4 (2q + 1)] = -5 q (1 - q/2)^3
      const double t = 1.0 - 0.5 * q;
      return -5.0 * c * t * t * t;
    }
    if (type_ == KernelType::wendland_c4) {
      // (1/r) dW/dr = c (1/q) (1/2) df/du = -(14/3) c (1 - u)^5 (1 + 5u), u = q/2
      const double u = 0.5 * q, t = 1.0 - u, t2 = t * t;
      return -14.0 / 3.0 * c * t2 * t2 * t * (1.0 + 5.0 * u);
    }
    if (q < 1.0) return c * (-3.0 + 2.25 * q);
    const double t = 2.0 - q;
    return -0.75 * c * t * t / q;
  }

  /// dW/dr.
  double derivative(double r) const { return gradient_factor(r) * r; }

 private:
  KernelType type_;
  double h_, inv_h_, norm_;
};

}  // namespace sphfem::sph
