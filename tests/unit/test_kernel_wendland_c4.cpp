// The example extension of docs/extending.md: the Wendland C4 kernel (sph/kernels.h; the case key
// sph.kernel = "wendland_c4" is accepted in builds with SPHFEM_EXAMPLE_EXTENSION, default ON). Checked against its definition, not against the code:
//   normalisation  int W dV = 1 by Gauss-Legendre quadrature in r (64 points on [0, 2h]: the
//                  integrand r^(d-1) f(r/2h) is a polynomial of degree at most 10, integrated exactly, so
//                  1e-13 is round-off);
//   derivative     dW/dr against central differences with step 1e-5 h (truncation error
//                  ~ (1e-5)^2 |W'''| h^2, relative ~1e-9; we require 1e-7 of max |dW/dr|);
//   support        W = dW/dr = 0 for r >= 2h, W > 0 inside, and W, dW/dr -> 0 continuously at 2h
//                  (C4: (1 - u)^5 makes the derivative vanish to O((2h - r)^5));
//   the case key   sph.kernel = "wendland_c4" is accepted by parse_kernel.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "sph/kernels.h"

using namespace sphfem::sph;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// Gauss-Legendre nodes/weights on [a, b] (Newton on P_n; n = 64).
double integrate(double a, double b, const std::function<double(double)>& f)
{
  const int n = 64;
  double sum = 0.0;
  for (int i = 1; i <= n; ++i) {
    double x = std::cos(kPi * (i - 0.25) / (n + 0.5)), dp = 0.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1.0);
      const double dx = p1 / dp;
      x -= dx;
      if (std::abs(dx) < 1e-16) break;
    }
    const double w = 2.0 / ((1.0 - x * x) * dp * dp);
    sum += w * f(0.5 * (b - a) * x + 0.5 * (b + a));
  }
  return 0.5 * (b - a) * sum;
}

TEST(KernelWendlandC4, ParsesFromTheCaseKey) { EXPECT_EQ(parse_kernel("wendland_c4"), KernelType::wendland_c4); }

TEST(KernelWendlandC4, IntegratesToOneIn2dAnd3d)
{
  for (double h : {1.0, 0.013}) {
    const Kernel<2> k2(KernelType::wendland_c4, h);
    const Kernel<3> k3(KernelType::wendland_c4, h);
    EXPECT_NEAR(integrate(0, 2 * h, [&](double r) { return 2 * kPi * r * k2.value(r); }), 1.0, 1e-13) << h;
    EXPECT_NEAR(integrate(0, 2 * h, [&](double r) { return 4 * kPi * r * r * k3.value(r); }), 1.0, 1e-13) << h;
  }
}

TEST(KernelWendlandC4, DerivativeMatchesCentralDifferences)
{
  const double h = 0.7, step = 1e-5 * h;
  const Kernel<3> k(KernelType::wendland_c4, h);
  double scale = 0.0;
  for (int i = 1; i < 200; ++i) scale = std::max(scale, std::abs(k.derivative(i * 0.01 * h)));
  for (int i = 1; i < 200; ++i) {
    const double r = i * 0.01 * h;
    const double fd = (k.value(r + step) - k.value(r - step)) / (2 * step);
    EXPECT_NEAR(k.derivative(r), fd, 1e-7 * scale) << "r/h = " << r / h;
    EXPECT_NEAR(k.gradient_factor(r) * r, k.derivative(r), 1e-14 * scale);
  }
}

TEST(KernelWendlandC4, CompactSupportOfRadius2h)
{
  const double h = 0.5;
  const Kernel<2> k(KernelType::wendland_c4, h);
  EXPECT_EQ(k.support(), 2 * h);
  for (double r : {2 * h, 2 * h * (1 + 1e-12), 3 * h, 10 * h}) {
    EXPECT_EQ(k.value(r), 0.0) << r;
    EXPECT_EQ(k.gradient_factor(r), 0.0) << r;
  }
  for (int i = 0; i < 200; ++i) EXPECT_GT(k.value(i * 0.01 * h), 0.0);
  // Continuity at 2h: W ~ (1 - u)^6 and dW/dr ~ (1 - u)^5.
  const double e = 1e-3;
  EXPECT_LT(k.value(2 * h * (1 - e)), 1e-15 * k.value(0) * 1e3);
  EXPECT_LT(std::abs(k.derivative(2 * h * (1 - e))), 1e-12 * std::abs(k.derivative(h)) * 1e3);
}

}  // namespace

