// Fluid internal forces (issue 6, items 1-2):
//  - Eqs. (24) and (26) are -dP_int/dx_a: checked against central differences of the internal energy
//    sum_a m_a pi(rho_a) (with rho_a h_a^d held at its initial value for variable h, Eq. 25), which
//    also settles the sign convention of Eqs. (26)-(27);
//  - pair forces cancel (linear momentum), pressure and viscous alike;
//  - the velocity gradient of Eq. (32) is exact for a linear field, free surface included;
//  - the viscous forces of Eq. (33) dissipate exactly sum_a V_a sigma_a : grad v_a.
#include <gtest/gtest.h>

#include <cmath>

#include "cases/case_reader.h"
#include "cases/scene.h"
#include "sph/fluid/fluid_solver.h"
#include "sph/fluid/kernel_shape.h"

using namespace sphfem;
using sph::fluid::FluidSolver;

namespace {

/// A jittered block of fluid, free (no walls) or periodic, no gravity.
Scene make_scene(int dim, const std::string& smoothing, bool periodic, double viscosity, const std::string& kernel,
                 const std::vector<std::string>& extra = {})
{
  std::string text = "[case]\nphysics = \"fluid\"\ndimension = " + std::to_string(dim) +
                     "\n[domain]\nsize = [1.0, 1.0, 1.0]\nwalls = \"none\"\n" +
                     (periodic ? (dim == 2 ? "periodic = [\"x\", \"y\"]\n" : "periodic = [\"x\", \"y\", \"z\"]\n") : "") +
                     "[fluid]\ndensity = 1000.0\nsound_speed = 10.0\nviscosity = " + std::to_string(viscosity) +
                     "\n[discretisation]\nspacing = " + (dim == 2 ? "0.0625" : "0.125") +
                     "\n[initial]\nposition_jitter = 0.2\nrandom_velocity = 0.5\nseed = 4\n"
                     "[time]\nend = 1.0\ncourant = 0.25\n[output]\ninterval = 0.1\n"
                     "[sph]\nsmoothing = \"" +
                     smoothing + "\"\nkernel = \"" + kernel + "\"\n";
  CaseReader r = CaseReader::from_string(text, "test_fluid_forces.toml", extra);
  return load_scene(r);
}

template <int dim>
void check_variational(const std::string& smoothing, const std::string& kernel)
{
  const Scene scene = make_scene(dim, smoothing, false, 0.0, kernel);
  FluidSolver<dim> s(scene);
  const std::size_t n = s.size();
  double fmax = 0.0;
  for (std::size_t a = 0; a < n; ++a) fmax = std::max(fmax, s.mass[a] * s.acc[a].norm());
  ASSERT_GT(fmax, 0.0);
  const std::vector<Eigen::Matrix<double, dim, 1>> acc0 = s.acc;
  const std::vector<Eigen::Matrix<double, dim, 1>> x0 = s.x;
  const double eps = 1e-6 * s.spacing();
  double worst = 0.0;
  for (std::size_t a = 0; a < n; a += std::max<std::size_t>(1, n / 10)) {
    for (int d = 0; d < dim; ++d) {
      s.x = x0;
      s.x[a][d] += eps;
      s.initialise();
      const double up = s.internal_energy();
      s.x = x0;
      s.x[a][d] -= eps;
      s.initialise();
      const double down = s.internal_energy();
      const double T = (up - down) / (2.0 * eps);  // dP_int/dx_a, Eq. (11)
      worst = std::max(worst, std::abs(T + s.mass[a] * acc0[a][d]) / fmax);
    }
  }
  // Central differences at eps = 1e-6 spacing: truncation ~1e-12, round-off of the energy sum
  // ~1e-16 |U| / eps ~ 1e-9 of the largest force; 1e-6 leaves room and catches any sign or
  // factor error (which would be O(1)), and a Newton solve for h that is not converged.
  EXPECT_LT(worst, 1e-6) << smoothing << " " << kernel << " dim " << dim;
}

template <int dim>
void check_momentum(const std::string& smoothing, double viscosity)
{
  const Scene scene = make_scene(dim, smoothing, true, viscosity, "wendland_c2");
  FluidSolver<dim> s(scene);
  double scale = 0.0;
  for (std::size_t a = 0; a < s.size(); ++a) scale += s.mass[a] * s.acc[a].norm();
  // Pair terms are antisymmetric; only summation round-off remains (~1e-16 per term).
  EXPECT_LT(s.internal_force_sum().norm() / scale, 1e-13) << smoothing << " mu = " << viscosity;
}

}  // namespace

TEST(FluidForces, ConstantHIsMinusEnergyGradient)
{
  check_variational<2>("constant", "wendland_c2");
  check_variational<2>("constant", "cubic_spline");
  check_variational<3>("constant", "wendland_c2");
}

TEST(FluidForces, VariableHIsMinusEnergyGradient)
{
  check_variational<2>("variable", "wendland_c2");
  check_variational<2>("variable", "cubic_spline");
  check_variational<3>("variable", "wendland_c2");
}

TEST(FluidForces, PairForcesCancel)
{
  for (const char* sm : {"constant", "variable"}) {
    check_momentum<2>(sm, 0.0);
    check_momentum<2>(sm, 5.0);
    check_momentum<3>(sm, 0.0);
    check_momentum<3>(sm, 5.0);
  }
}

TEST(FluidViscosity, VelocityGradientExactForLinearField)
{
  // Eq. (32) with the corrected gradients of Eqs. (3)-(4) reproduces grad v = A for v = A x + b,
  // at every particle of a jittered block with free surfaces.
  const Scene scene = make_scene(2, "constant", false, 1.0, "wendland_c2");
  FluidSolver<2> s(scene);
  Eigen::Matrix2d A;
  A << 0.3, -1.2, 0.7, 0.1;
  const Eigen::Vector2d b(0.5, -0.25);
  for (std::size_t a = 0; a < s.size(); ++a) s.v[a] = A * s.x[a] + b;
  s.initialise();
  double worst = 0.0;
  for (std::size_t a = 0; a < s.size(); ++a) worst = std::max(worst, (s.velocity_gradient(a) - A).norm());
  EXPECT_LT(worst, 1e-10 * A.norm());  // exact up to round-off of the 2x2 solve
}

TEST(FluidViscosity, ForcesDissipateTheViscousPower)
{
  // sum_a m_a v_a . a_vis_a = - sum_a V_a sigma_a : grad v_a (periodic box, no boundaries): the
  // discrete identity behind Eq. (33). a_vis is the difference of a viscous and an inviscid run.
  const double mu = 3.0;
  for (const char* sm : {"constant", "variable"}) {
    const Scene visc = make_scene(2, sm, true, mu, "wendland_c2");
    const Scene invisc = make_scene(2, sm, true, 0.0, "wendland_c2");
    FluidSolver<2> s(visc), r(invisc);
    ASSERT_EQ(s.id, r.id);
    const materials::Newtonian law(mu);
    double power = 0.0, dissipation = 0.0, scale = 0.0;
    for (std::size_t a = 0; a < s.size(); ++a) {
      const Eigen::Vector2d avis = s.acc[a] - r.acc[a];
      power += s.mass[a] * s.v[a].dot(avis);
      scale += s.mass[a] * std::abs(s.v[a].dot(avis));
      dissipation += s.mass[a] / s.rho[a] * law.dissipation_rate<2>(s.velocity_gradient(a));
    }
    EXPECT_GT(dissipation, 0.0);
    EXPECT_NEAR(power, -dissipation, 1e-11 * scale) << sm;
  }
}

// Inviscid walls keep only their fluid neighbours in their rows and add the boundary-boundary part
// of Eq. (20) from a sum made once (the walls do not move): the boundary density must still be
// Eq. (20) over every particle within the support, here summed by brute force. Tolerance: the two
// are the same ~30 positive terms summed in another order, round-off 30 eps ~ 7e-15 relative; 1e-13.
TEST(FluidWalls, BoundaryDensityIsTheFullSummation)
{
  const std::string text =
      "[case]\nphysics = \"fluid\"\ndimension = 2\n[domain]\nsize = [1.0, 1.0, 0.0]\nwalls = \"open_top\"\n"
      "[fluid]\nblock_size = [0.4, 0.6, 0.0]\ndensity = 1000.0\nsound_speed = 20.0\ntension = \"cut\"\n"
      "[discretisation]\nspacing = 0.04\n[initial]\nposition_jitter = 0.2\nseed = 2\n"
      "[body]\ngravity = [0.0, -9.81, 0.0]\n[time]\nend = 1.0\ncourant = 0.25\n[output]\ninterval = 0.1\n"
      "[sph]\nkernel = \"wendland_c2\"\n";
  CaseReader r = CaseReader::from_string(text, "test_fluid_walls.toml");
  using sph::fluid::BoundaryRows;
  using Shape = sph::fluid::WendlandC2Shape<2>;
  const Scene scene = load_scene(r);
  FluidSolver<2> s(scene);
  ASSERT_EQ(s.neighbour_list().boundary_rows(), BoundaryRows::partners_only);
  const auto& rows = s.neighbour_list().rows();
  const double h = s.smoothing_length(), inv_h = 1.0 / h, norm = sph::fluid::kernel_norm<2, Shape>(inv_h);
  std::size_t checked = 0;
  for (std::size_t a = s.n_fluid(); a < s.size(); ++a) {
    if (rows.row_size(a) == 0) continue;  // no fluid neighbour: not updated
    for (std::int64_t k = rows.offset[a]; k < rows.offset[a + 1]; ++k)
      ASSERT_LT(static_cast<std::size_t>(rows.index[k]), s.n_fluid()) << "boundary row " << a << " lists a boundary particle";
    double rho = 0.0;
    for (std::size_t b = 0; b < s.size(); ++b)
      rho += s.mass[b] * Shape::value_q((s.x[a] - s.x[b]).norm() * inv_h, norm);
    EXPECT_NEAR(s.rho[a], rho, 1e-13 * rho) << a;
    ++checked;
  }
  EXPECT_GT(checked, 50u);  // the floor and the two side walls next to the column
}
