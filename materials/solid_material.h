// The closed set of solid laws a scene can declare, and the one factory both solvers use.
// Solvers dispatch once per run (std::visit) into loops templated on the law: no virtual call
// per particle or quadrature point. Every law has evaluate(F, old, updated) for one point and
// evaluate_lanes<N> for N points in SIMD lanes (the same arithmetic to a few ulp; a lane's bits
// depend on its own F and history only), which the stress passes of both solvers call; a law
// without history takes no history arguments (NeoHookean), one with history takes N pointers
// to the histories at t_n and N to those it writes (J2Plasticity).
#pragma once

#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>

#include "materials/j2_simo1992.h"
#include "materials/neo_hookean.h"
#include "materials/wave_speed.h"

namespace sphfem::materials {

/// Material keys of a case file, already validated by the case reader.
struct MaterialParameters {
  std::string model;              ///< "neo_hookean" | "j2_plasticity"
  double density = 0.0;           ///< rho0 [kg/m^3]
  double shear_modulus = 0.0;     ///< mu [Pa]
  double bulk_modulus = 0.0;      ///< kappa [Pa]
  double youngs_modulus = 0.0;    ///< E [Pa]   (j2_plasticity)
  double poisson_ratio = 0.0;     ///< nu [-]   (j2_plasticity)
  double yield_stress = 0.0;      ///< sigma_y0 [Pa]
  double hardening_modulus = 0.0; ///< H [Pa], linear isotropic hardening
};

using SolidMaterial = std::variant<NeoHookean, J2Plasticity>;

inline SolidMaterial make_solid_material(const MaterialParameters& p)
{
  if (p.model == "neo_hookean") return NeoHookean(p.shear_modulus, p.bulk_modulus);
  if (p.model == "j2_plasticity")
    return J2Plasticity(p.youngs_modulus, p.poisson_ratio, p.yield_stress, p.hardening_modulus);
  throw std::invalid_argument("make_solid_material: unknown model '" + p.model + "'");
}

/// Dilatational (P-wave) speed sqrt((kappa + 4/3 mu) / rho0), the c of Eq. (13) for solids.
inline double dilatational_wave_speed(const SolidMaterial& m, double density)
{
  return std::visit([density](const auto& law) { return std::sqrt(law.p_wave_modulus() / density); }, m);
}

/// Bound of the Lagrangian (reference-configuration) wave speed c_L at F from a virgin history
/// (materials/wave_speed.h): rho0 c_L^2 <= lambda_max(C^-1) M_tau(F). The solvers evaluate the
/// same bound per particle / Gauss point inside their stress pass with the current history.
inline double lagrangian_wave_speed(const SolidMaterial& m, const Mat3& F, double density)
{
  return std::visit(
      [&](const auto& law) {
        typename std::decay_t<decltype(law)>::History h;
        return std::sqrt(lagrangian_wave_modulus(F, law.wave_modulus(F, h)) / density);
      },
      m);
}

}  // namespace sphfem::materials
