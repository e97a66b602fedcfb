// materials/tensor.h helpers: the fast cube root used by the neo-Hookean law and the FE F-bar factor.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "materials/tensor.h"

TEST(Tensor, CubeRootMatchesStdCbrt)
{
  // Halley's iteration converges cubically from the 5 % bit guess: after three steps only rounding
  // is left: the iteration's own roundings, a few ulp (1e-15 relative = 4.5 ulp, the bound documented
  // with cube_root; measured 3 ulp). The domain is that of cube_root: positive normal doubles (the
  // solvers take it of det F > 0 only). A NaN error counts as a failure (std::max would drop it).
  double worst = 0.0;
  const auto check = [&worst](double x) {
    const double err = std::abs(sphfem::materials::cube_root(x) / std::cbrt(x) - 1.0);
    worst = std::isnan(err) ? std::numeric_limits<double>::infinity() : std::max(worst, err);
  };
  for (int i = 0; i <= 4000; ++i) check(std::pow(10.0, -12.0 + 24.0 * i / 4000.0));
  // Volume ratios in (0, 2], where the solvers spend their time. J = (1000 + i) / 1000 rather than
  // 1 + 1e-3 i: the latter is exactly 0 at i = -1000 without FMA contraction (the -O1 sanitizer
  // build) and -2e-20 with it (-march=native), both outside the domain.
  for (int i = -999; i <= 1000; ++i) check((1000.0 + i) / 1000.0);
  EXPECT_LT(worst, 1e-15);
}
