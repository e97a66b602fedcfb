// materials/tensor.h helpers: the fast cube root used by the neo-Hookean law and the FE F-bar factor.
#include <gtest/gtest.h>

#include <cmath>

#include "materials/tensor.h"

TEST(Tensor, CubeRootMatchesStdCbrt)
{
  // Halley's iteration converges cubically from the 5 % bit guess: after three steps only rounding
  // is left: the iteration's own roundings, a few ulp (1e-15 relative = 4.5 ulp, the bound documented
  // with cube_root; measured 3 ulp).
  double worst = 0.0;
  for (int i = 0; i <= 4000; ++i) {
    const double x = std::pow(10.0, -12.0 + 24.0 * i / 4000.0);
    worst = std::max(worst, std::abs(sphfem::materials::cube_root(x) / std::cbrt(x) - 1.0));
  }
  for (int i = -1000; i <= 1000; ++i) {  // volume ratios near 1, where the solvers spend their time
    const double J = 1.0 + 1e-3 * i;
    worst = std::max(worst, std::abs(sphfem::materials::cube_root(J) / std::cbrt(J) - 1.0));
  }
  EXPECT_LT(worst, 1e-15);
}
