// Manufactured solution, TL-SPH solid (issue 12, item 1): the two coarsest levels of the shipped
// cases/mms_box study (h = 1/16 and 1/20 m, the shipped 0.05 m, dt at the shipped Courant number),
// against cases/mms_box/mms_ci.toml:
//  - the observed order of the L2 displacement and stress errors between the two levels within 0.1
//    of the order the study (scripts/mms_study.py) measured between the same levels;
//  - the errors at the shipped level within 5 % of the stored values.
// The stored errors are 0.06 % (displacement) and 0.8 % (stress) of the solution's scales: a change
// of the solver's force, F, law or time integration that moves its solution by more than 5 % of
// these small numbers fails (e.g. a law in materials/ that no longer matches the generator's W
// leaves an O(DIV P) residual of the source). And the J2 variant (case_j2.toml, elastic branch:
// the same W) ends with no plastic strain and the neo-Hookean errors.
//
// Why the cylinder study does not converge (cases/mms_cylinder/README.md): the uniform-stress
// residual of Eq. (17) on the cylinder node set, round-off in its regular central block, O(1) of one
// neighbour's contribution in the ring blocks of the butterfly section.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <toml++/toml.h>

#include "cases/scene.h"
#include "common/mms_levels.h"
#include "materials/neo_hookean.h"
#include "sph/total_lagrangian.h"

namespace {

using namespace sphfem;

const std::string& kDir = test_support::kMmsBoxDir;
using test_support::observed_order;

nlohmann::json run_level(const std::string& file, double spacing, const std::string& out)
{
  return test_support::run_mms_level(sph::run_sph_solid<3>, file, spacing, out);
}

TEST(MmsSph, BoxOrderAndErrorAsMeasuredByTheStudy)
{
  const toml::table ref = toml::parse_file(kDir + "mms_ci.toml");
  const double h0 = ref["ci"]["coarse_spacing"].value<double>().value();
  const double h1 = ref["ci"]["spacing"].value<double>().value();
  const auto coarse = run_level("case.toml", h0, "mms_sph_coarse")["manufactured"];
  const auto fine = run_level("case.toml", h1, "mms_sph_fine")["manufactured"];
  for (const char* key : {"displacement_l2", "stress_l2"}) {
    const std::string unit = std::string(key).rfind("displacement", 0) == 0 ? "_m" : "_Pa";
    const double e0 = coarse[key + unit].get<double>(), e1 = fine[key + unit].get<double>();
    const double expected_order = ref["ci"][std::string("order_") + key].value<double>().value();
    const double expected_error = ref["ci"][key + unit].value<double>().value();
    EXPECT_NEAR(observed_order(e0, e1, h0, h1), expected_order, 0.1) << key << ": " << e0 << " -> " << e1;
    EXPECT_NEAR(e1, expected_error, 0.05 * expected_error) << key;
  }
  // The study's error scales: the motion is not trivial (a solver that did nothing would show
  // errors of the size of these, not of the stored ones).
  EXPECT_GT(fine["displacement_scale_m"].get<double>(), 100 * fine["displacement_l2_m"].get<double>());
}

TEST(MmsSph, J2ElasticBranchNeverYieldsAndMatchesNeoHookean)
{
  const toml::table ref = toml::parse_file(kDir + "mms_ci.toml");
  const double h0 = ref["ci"]["coarse_spacing"].value<double>().value();
  const auto j2 = run_level("case_j2.toml", h0, "mms_sph_j2");
  const auto nh = run_level("case.toml", h0, "mms_sph_nh_for_j2");
  EXPECT_EQ(j2["max_equivalent_plastic_strain"].get<double>(), 0.0);
  // Same W (materials/j2_simo1992.h) and the same wave-speed bound on the elastic branch, so the
  // same steps: the stresses agree with the neo-Hookean run's to rounding, ~1e-15 relative per
  // step; 1e-9 leaves room for its growth over the run (the particle loops are gathers: thread
  // counts change only the last reduction of the norms).
  EXPECT_EQ(j2["n_steps"].get<long>(), nh["n_steps"].get<long>());
  for (const char* key : {"displacement_l2_m", "stress_l2_Pa", "stress_max_Pa"}) {
    const double a = j2["manufactured"][key].get<double>();
    const double b = nh["manufactured"][key].get<double>();
    EXPECT_NEAR(a, b, 1e-9 * b) << key;
  }
}

TEST(MmsSph, CylinderNodeSetUniformStressResidual)
{
  // x = Fh X: F_a = Fh exactly (Eq. 16 is linearly exact on any cloud), P uniform, and the force
  // T_a = P sum_b V_b g_a(X_b) of Eq. (17) vanishes only where sum_b V_b g_a(X_b) = 0: by symmetry
  // on a regular lattice, not on the butterfly's ring blocks (tests/verification/test_stability.cpp,
  // UniformStressResidual, the same mechanism on jittered clouds). Particles at least 4 h from the
  // surface (every neighbour has a full support), normalised by |P| V_a / dx.
  // At h = 1/40 m, the study's finest level (the shipped 0.05 m has no particle 4 h inside the ring).
  Scene scene = load_scene(std::string(SPHFEM_SOURCE_DIR) + "/cases/mms_cylinder/case.toml", {"discretisation.spacing=0.025"});
  scene.manufactured.enabled = false;  // the bare force
  const NodeSet<3> nodes = build_node_set<3>(scene);
  sph::TotalLagrangianSolid<3, materials::NeoHookean> s(
      scene, nodes, materials::NeoHookean(scene.material.shear_modulus, scene.material.bulk_modulus));
  Eigen::Matrix3d Fh;
  Fh << 1.01, 0.003, -0.002, 0.0, 0.995, 0.004, 0.001, 0.0, 1.005;
  for (std::size_t a = 0; a < nodes.size(); ++a) s.x[a] = Fh * nodes.X[a];
  s.deformation_and_stress(false);
  s.accelerations();
  const double h = scene.sph.smoothing_ratio * nodes.mean_edge_length, r = scene.geometry.radius;
  double core = 0.0, ring = 0.0;
  std::size_t n_core = 0, n_ring = 0;
  for (std::size_t a = 0; a < nodes.size(); ++a) {
    const auto& X = nodes.X[a];
    const double rad = std::hypot(X[0], X[2]);
    if (X[1] < 4 * h || X[1] > scene.geometry.length - 4 * h || rad > r - 4 * h) continue;
    const double res = s.acc[a].norm() * s.mass[a] / (s.P[a].norm() * nodes.volume[a] / nodes.mean_edge_length);
    // The central square block is |x|, |z| <= r/2: a regular lattice; Eq. (17) at a reads the
    // L_b of its neighbours b, so a regular stencil for a and every b needs 4 h inside it.
    if (std::max(std::abs(X[0]), std::abs(X[2])) < 0.5 * r - 4 * h)
      core = std::max(core, res), ++n_core;
    else if (std::max(std::abs(X[0]), std::abs(X[2])) > 0.5 * r + 2 * h)
      ring = std::max(ring, res), ++n_ring;
  }
  ASSERT_GT(n_core, 0u);
  ASSERT_GT(n_ring, 0u);
  EXPECT_LT(core, 1e-9);   // symmetric stencils: round-off
  EXPECT_GT(ring, 1e-3);   // measured 3.3e-3 (printed): not round-off, a force error of 3e-3 |P| / dx
  std::printf("uniform-stress residual |T_a| dx / (|P| V_a): core %.3e (%zu particles), ring blocks %.3e (%zu)\n",
              core, n_core, ring, n_ring);
}

}  // namespace
