// Element-level checks of the FE reference's internal force (issue 3):
//  - one element and a jittered patch under a homogeneous deformation x = F0 X + t: the Gauss-point
//    stress is the materials/ law's P(F0), the nodal forces balance (sum f = 0, sum x x f = 0),
//    interior nodes carry no force, and a single box element's forces are P(F0) int grad N_a dV;
//  - the F-bar (mean dilatation) force is the exact gradient of the discrete strain energy
//    (finite differences) and is invariant under rotations (sum x x f = 0) for a non-homogeneous
//    deformation;
//  - a history-dependent law (J2) runs through the same loops.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <random>

#include "common/test_scenes.h"
#include "fem_reference/explicit_solid.h"

using namespace sphfem;
using materials::Mat3;

namespace {

const char* kVolumetric[] = {"full", "mean_dilatation"};

template <int dim>
Scene box_scene(const std::string& volumetric, const std::string& extra = "")
{
  return test_support::scene_from_toml(test_support::elastic_box_toml(dim, 0.1, extra),
                                       {"fem.volumetric=\"" + volumetric + "\""});
}

template <int dim>
Eigen::Matrix<double, dim, dim> finite_strain()
{
  // A general F with det F ~ 1.1, stretch, shear and rotation: strains of tens of percent.
  Eigen::Matrix3d F;
  F << 1.12, 0.21, -0.07, -0.13, 0.94, 0.16, 0.05, -0.11, 1.03;
  return F.topLeftCorner<dim, dim>();
}

double max_abs(const Mat3& A) { return A.cwiseAbs().maxCoeff(); }

template <int dim, class Law>
void apply_homogeneous(fem::ExplicitSolid<dim, Law>& s, const Eigen::Matrix<double, dim, dim>& F0)
{
  Eigen::Matrix<double, dim, 1> t;
  for (int d = 0; d < dim; ++d) t[d] = 0.3 - 0.1 * d;
  for (std::size_t i = 0; i < s.x.size(); ++i) s.x[i] = F0 * s.nodes().X[i] + t;
}

template <int dim, class Law>
void check_homogeneous(fem::ExplicitSolid<dim, Law>& s, const Law& law, const Eigen::Matrix<double, dim, dim>& F0,
                       bool interior_zero)
{
  apply_homogeneous(s, F0);
  s.internal_forces(false);
  typename Law::History h0, h1;
  const Mat3 P_law = law.evaluate(materials::embed_plane_strain<dim>(F0), h0, h1).P;
  const fem::QuadratureFields qf = s.quadrature_fields();
  for (std::size_t k = 0; k < qf.first_piola.size(); ++k)
    // 1e-12 relative: F_q reproduces F0 to rounding (linear completeness of Q1), and the F-bar
    // factor (Jbar/J_q)^(1/dim) is 1 to rounding; nothing else differs from the law's call.
    ASSERT_LE(max_abs(qf.first_piola[k] - P_law), 1e-12 * max_abs(P_law)) << "Gauss point " << k;

  // Force scale |P| h^(dim-1): the size of one nodal force.
  const double h = s.nodes().mean_edge_length;
  const double f_scale = max_abs(P_law) * std::pow(h, dim - 1);
  Eigen::Matrix<double, dim, 1> sum = Eigen::Matrix<double, dim, 1>::Zero();
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  double abs_sum = 0.0, abs_moment = 0.0;
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const auto& f = s.f_int[i];
    sum += f;
    abs_sum += f.norm();
    Eigen::Vector3d x3 = Eigen::Vector3d::Zero(), f3 = Eigen::Vector3d::Zero();
    x3.head<dim>() = s.x[i];
    f3.head<dim>() = f;
    moment += x3.cross(f3);
    abs_moment += x3.norm() * f3.norm();
    // Interior nodes of a patch: a homogeneous stress is divergence-free, and Q1 integrates
    // sum_e int P grad N_i exactly, so f_i = 0 to rounding (1e-12 of one nodal force).
    if (interior_zero && s.nodes().tags[i] == 0) {
      EXPECT_LE(f.norm(), 1e-12 * f_scale) << "interior node " << i;
    }
  }
  // Balance: sum_i N_i = 1 and rotation invariance; 1e-12 relative to sum |f| (rounding only).
  EXPECT_LE(sum.norm(), 1e-12 * abs_sum);
  EXPECT_LE(moment.norm(), 1e-12 * abs_moment);
}

template <int dim>
void single_element(const std::string& volumetric)
{
  const Scene scene = box_scene<dim>(volumetric);
  Eigen::Matrix<double, dim, 1> size;
  std::array<int, dim> div;
  for (int d = 0; d < dim; ++d) {
    size[d] = 0.2 + 0.1 * d;
    div[d] = 1;
  }
  const NodeSet<dim> nodes = make_box_divisions<dim>(Eigen::Matrix<double, dim, 1>::Zero(), size, div);
  const materials::NeoHookean law(scene.material.shear_modulus, scene.material.bulk_modulus);
  fem::ExplicitSolid<dim, materials::NeoHookean> s(scene, nodes, law);
  const auto F0 = finite_strain<dim>();
  check_homogeneous(s, law, F0, false);

  // f_a = P(F0) int grad N_a dV, with (int grad N_a dV)_k = s_k(a) V / (h_k 2^(dim-1)), s_k = +-1
  // by the vertex's bit k: the analytic integral for a box.
  materials::NoHistory nh;
  const auto P = materials::restrict_plane_strain<dim>(law.evaluate(materials::embed_plane_strain<dim>(F0), nh, nh).P);
  double V = 1.0;
  for (int d = 0; d < dim; ++d) V *= size[d];
  for (int a = 0; a < (1 << dim); ++a) {
    Eigen::Matrix<double, dim, 1> g;
    for (int k = 0; k < dim; ++k) g[k] = (((a >> k) & 1) ? 1.0 : -1.0) * V / (size[k] * (1 << (dim - 1)));
    const Eigen::Matrix<double, dim, 1> expected = P * g;
    // 1e-12 relative: two exact evaluations of the same integral (Gauss is exact for a box).
    EXPECT_LE((s.f_int[a] - expected).norm(), 1e-12 * expected.norm()) << "vertex " << a << " " << volumetric;
  }
}

template <int dim>
void jittered_patch(const std::string& volumetric)
{
  // 3^dim elements, every node jittered by up to 25 % of the spacing (boundary nodes included).
  const Scene scene = test_support::scene_from_toml(
      test_support::elastic_box_toml(dim, 0.1, ""),
      {"geometry.size=[0.3, 0.3, 0.3]", "initial.position_jitter=0.25", "fem.volumetric=\"" + volumetric + "\""});
  const NodeSet<dim> nodes = build_node_set<dim>(scene);
  ASSERT_EQ(nodes.cells.size(), std::size_t(dim == 3 ? 27 : 9));
  const materials::NeoHookean law(scene.material.shear_modulus, scene.material.bulk_modulus);
  fem::ExplicitSolid<dim, materials::NeoHookean> s(scene, nodes, law);
  check_homogeneous(s, law, finite_strain<dim>(), true);
}

/// A smooth non-homogeneous deformation of a jittered mesh: x = X + a sin(k.X) + rotation.
template <int dim, class Law>
void deform_smoothly(fem::ExplicitSolid<dim, Law>& s)
{
  const auto F0 = finite_strain<dim>();
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const auto& X = s.nodes().X[i];
    Eigen::Matrix<double, dim, 1> u;
    for (int d = 0; d < dim; ++d) u[d] = 0.02 * std::sin(7.0 * X[(d + 1) % dim] + 3.0 * d) + 0.015 * std::cos(5.0 * X[d]);
    s.x[i] = F0 * (X + u);
  }
}

template <int dim>
void energy_gradient(const std::string& volumetric)
{
  const Scene scene = test_support::scene_from_toml(
      test_support::elastic_box_toml(dim, 0.1, ""),
      {"geometry.size=[0.2, 0.2, 0.2]", "initial.position_jitter=0.2", "fem.volumetric=\"" + volumetric + "\""});
  const NodeSet<dim> nodes = build_node_set<dim>(scene);
  const materials::NeoHookean law(scene.material.shear_modulus, scene.material.bulk_modulus);
  fem::ExplicitSolid<dim, materials::NeoHookean> s(scene, nodes, law);
  deform_smoothly(s);
  s.internal_forces(false);
  const auto f = s.f_int;
  double f_max = 0.0;
  for (const auto& fi : f) f_max = std::max(f_max, fi.cwiseAbs().maxCoeff());
  const double eps = 1e-6 * nodes.mean_edge_length;
  double err = 0.0;
  for (std::size_t i = 0; i < s.x.size(); ++i)
    for (int d = 0; d < dim; ++d) {
      const double x0 = s.x[i][d];
      s.x[i][d] = x0 + eps;
      const double Ep = s.internal_forces(false);
      s.x[i][d] = x0 - eps;
      const double Em = s.internal_forces(false);
      s.x[i][d] = x0;
      err = std::max(err, std::abs((Ep - Em) / (2 * eps) - f[i][d]));
    }
  // 1e-6 of the largest nodal force: central differences with eps = 1e-6 h have truncation error
  // ~ eps^2 |Pi'''| ~ 1e-12 and rounding ~ 1e-16 Pi / eps ~ 1e-10 of f; a wrong F-bar force (e.g.
  // alpha Pbar without the pressure correction) is off by O(1) of f.
  EXPECT_LE(err, 1e-6 * f_max) << volumetric;

  // Rotation invariance of Pi_e: sum_i x_i x f_i = 0 and sum_i f_i = 0 to rounding.
  s.internal_forces(false);
  Eigen::Matrix<double, dim, 1> sum = Eigen::Matrix<double, dim, 1>::Zero();
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  double abs_sum = 0.0, abs_moment = 0.0;
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    Eigen::Vector3d x3 = Eigen::Vector3d::Zero(), f3 = Eigen::Vector3d::Zero();
    x3.head<dim>() = s.x[i];
    f3.head<dim>() = s.f_int[i];
    sum += s.f_int[i];
    abs_sum += s.f_int[i].norm();
    moment += x3.cross(f3);
    abs_moment += x3.norm() * f3.norm();
  }
  EXPECT_LE(sum.norm(), 1e-13 * abs_sum);        // rounding of ~100 terms
  EXPECT_LE(moment.norm(), 1e-13 * abs_moment);  // idem
}

}  // namespace

TEST(FemPatch, SingleElementHomogeneous2D)
{
  for (const char* v : kVolumetric) single_element<2>(v);
}
TEST(FemPatch, SingleElementHomogeneous3D)
{
  for (const char* v : kVolumetric) single_element<3>(v);
}
TEST(FemPatch, JitteredPatchHomogeneous2D)
{
  for (const char* v : kVolumetric) jittered_patch<2>(v);
}
TEST(FemPatch, JitteredPatchHomogeneous3D)
{
  for (const char* v : kVolumetric) jittered_patch<3>(v);
}
TEST(FemPatch, ForceIsEnergyGradient2D)
{
  for (const char* v : kVolumetric) energy_gradient<2>(v);
}
TEST(FemPatch, ForceIsEnergyGradient3D)
{
  for (const char* v : kVolumetric) energy_gradient<3>(v);
}

TEST(FemPatch, MeanDilatationPressureIsElementConstant)
{
  // tau_q = dev tau(Fbar_q) + J_q pbar_e I: the Cauchy pressure -tr(sigma_q)/3 is the same at all
  // Gauss points of an element (Q1-P0), under a non-homogeneous deformation.
  const Scene scene = test_support::scene_from_toml(test_support::elastic_box_toml(3, 0.1, ""),
                                                    {"geometry.size=[0.2, 0.2, 0.2]", "initial.position_jitter=0.2"});
  const NodeSet<3> nodes = build_node_set<3>(scene);
  fem::ExplicitSolid<3, materials::NeoHookean> s(
      scene, nodes, materials::NeoHookean(scene.material.shear_modulus, scene.material.bulk_modulus));
  ASSERT_EQ(s.volumetric(), fem::Volumetric::mean_dilatation);
  deform_smoothly(s);
  const auto qf = s.quadrature_fields();
  for (std::size_t c = 0; c < nodes.cells.size(); ++c) {
    const double p0 = qf.cauchy_stress[c * 8].trace() / 3;
    double spread = 0.0, scale = 0.0;
    for (int q = 0; q < 8; ++q) {
      spread = std::max(spread, std::abs(qf.cauchy_stress[c * 8 + q].trace() / 3 - p0));
      scale = std::max(scale, max_abs(qf.cauchy_stress[c * 8 + q]));
    }
    // 1e-12 relative: equal by construction, up to rounding.
    EXPECT_LE(spread, 1e-12 * scale) << "cell " << c;
  }
}

TEST(FemPatch, HistoryLawRunsThroughTheSameLoops)
{
  // J2 plasticity (materials/j2_simo1992.h), homogeneous deformation far beyond yield: the committed
  // Gauss-point stress is the law's, and every point carries the same plastic strain.
  const std::string j2 =
      "[case]\nname = \"j2\"\n[geometry]\nshape = \"box\"\nsize = [0.3, 0.3, 0.3]\n[discretisation]\nspacing = 0.1\n"
      "[material]\nmodel = \"j2_plasticity\"\ndensity = 8930.0\nyoungs_modulus = 117e9\npoisson_ratio = 0.35\n"
      "yield_stress = 0.4e9\nhardening_modulus = 0.1e9\n[initial]\nposition_jitter = 0.2\n"
      "[time]\nend = 1e-5\ncourant = 0.3\n[output]\ninterval = 1e-6\nvtu = false\n";
  for (const char* v : kVolumetric) {
    const Scene scene = test_support::scene_from_toml(j2, {std::string("fem.volumetric=\"") + v + "\""});
    const NodeSet<3> nodes = build_node_set<3>(scene);
    const materials::J2Plasticity law(117e9, 0.35, 0.4e9, 0.1e9);
    fem::ExplicitSolid<3, materials::J2Plasticity> s(scene, nodes, law);
    const Eigen::Matrix3d F0 = finite_strain<3>();
    apply_homogeneous(s, F0);
    s.internal_forces(true);  // one committed update from the virgin state
    materials::J2Plasticity::History h0, h1;
    const Mat3 P_law = law.evaluate(F0, h0, h1).P;
    ASSERT_GT(h1.equivalent_plastic_strain, 0.01);
    const auto qf = s.quadrature_fields();
    double worst = 0.0;
    for (std::size_t k = 0; k < qf.first_piola.size(); ++k) {
      worst = std::max(worst, max_abs(qf.first_piola[k] - P_law) / max_abs(P_law));
      // 1e-12 relative as for the elastic law: the re-evaluation from the committed state is an
      // elastic trial step on the yield surface (f = 0 to rounding), which returns the same stress.
      ASSERT_LE(max_abs(qf.first_piola[k] - P_law), 1e-12 * max_abs(P_law)) << v << " Gauss point " << k;
      ASSERT_NEAR(qf.equivalent_plastic_strain[k], h1.equivalent_plastic_strain, 1e-12) << v;
    }
    std::printf("J2, %s: max relative Gauss-point stress error %.2e\n", v, worst);
  }
}

TEST(FemPatch, ThreadCountDoesNotChangeResults)
{
  // Element forces go to a per-element buffer and are gathered per node in a fixed order, so a
  // run is bitwise the same on any number of threads (512 elements: above the serial cut-off).
  const Scene scene = test_support::scene_from_toml(
      test_support::elastic_box_toml(3, 0.05, ""),
      {"geometry.size=[0.4, 0.4, 0.4]", "initial.position_jitter=0.2", "initial.random_velocity=0.3",
       "initial.angular_velocity=[0.5, 1.0, -0.3]"});
  const NodeSet<3> nodes = build_node_set<3>(scene);
  ASSERT_GT(nodes.cells.size(), 256u);
  const materials::NeoHookean law(scene.material.shear_modulus, scene.material.bulk_modulus);
  std::vector<std::vector<Eigen::Vector3d>> x_end;
  const int previous = omp_get_max_threads();
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    fem::ExplicitSolid<3, materials::NeoHookean> s(scene, nodes, law);
    s.internal_forces(false);
    s.accelerations();
    for (int k = 0; k < 20; ++k) s.step(s.time_step());
    x_end.push_back(s.x);
  }
  omp_set_num_threads(previous);
  for (std::size_t i = 0; i < nodes.size(); ++i) ASSERT_EQ(x_end[0][i], x_end[1][i]) << "node " << i;
}
