// A case file resolved into the problem both solvers run (architecture.md, "Scene").
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "cases/case_reader.h"
#include "cases/node_set.h"
#include "materials/solid_material.h"

namespace sphfem {

struct Scene {
  std::string file;  ///< the case file it came from
  std::string name;
  std::string physics;  ///< "solid" | "fluid"
  int dimension = 3;    ///< 3, or 2 for plane strain

  struct Geometry {
    std::string shape;  ///< "cylinder" (axis +y, base at y = 0) | "box"
    double radius = 0.0, length = 0.0;
    std::array<double, 3> origin{}, size{};
  } geometry;

  double spacing = 0.0;  ///< target node spacing [m]
  materials::MaterialParameters material;

  struct Initial {
    std::array<double, 3> velocity{};          ///< uniform [m/s]
    std::array<double, 3> angular_velocity{};  ///< rigid spin about `spin_centre` [rad/s]
    std::array<double, 3> spin_centre{};       ///< [m]
    double random_velocity = 0.0;              ///< amplitude of a seeded random field [m/s]
    double position_jitter = 0.0;              ///< random node displacement / spacing [-]
    long seed = 1;
  } initial;

  struct Boundary {
    std::vector<NodeTag> fixed;  ///< nodes with any of these tags are held at their initial position
    bool wall = false;           ///< rigid frictionless plane
    std::array<double, 3> wall_point{}, wall_normal{};
    /// "unilateral" (default): node-on-plane contact, a node leaves the plane when the internal
    /// forces pull it off; "bilateral": the nodes tagged base are also held on the plane (normal
    /// motion removed, tangential sliding free) for all time, as u_axial = 0 on the impact face of the
    /// CalculiX Taylor-bar study (cases/taylor_bar/README.md), so the face cannot lift off.
    std::string wall_contact = "unilateral";
  } boundary;

  std::array<double, 3> gravity{};  ///< [m/s^2]

  struct Time {
    double end = 0.0;      ///< [s]
    /// Safety factor alpha of the stable step, in (0, 1]; 0 (absent, solids): the solver's default
    /// (docs/method.md, "Time step"). Fluids: resolved to kFluidCourant when absent.
    double courant = 0.0;
    /// Largest strain increment per step of the TL-SPH solid, |Delta ln lambda_min| (sph/stable_step.h);
    /// 0 (absent): the solver's default. Solids only.
    double strain_increment = 0.0;
    /// Fixed time step [s] overriding Eq. (13) when > 0 (stability studies probe beyond alpha = 1;
    /// solids only). stable_time_step() returns it, with a warning when it exceeds l / c; the
    /// solvers then round it down so that output.interval is a whole number of steps.
    double step = 0.0;
  } time;

  struct Output {
    double interval = 0.0;  ///< [s] between VTU frames and history rows
    double vtu_interval = 0.0;  ///< [s] between VTU frames (a multiple of interval); 0: every row
    bool vtu = true;
    long progress_every = 500;  ///< steps between progress lines
    double checkpoint_interval = 0.0;  ///< [s] of simulated time between checkpoints; 0: none (io/checkpoint.h)
  } output;

  struct Sph {
    std::string kernel;      ///< "wendland_c2" | "cubic_spline"
    double smoothing_ratio;  ///< h / spacing
    std::string correction;  ///< "corrected" | "none"
    /// Ganzenmueller (2015) hourglass control amplitude (sph/hourglass.h), dimensionless; 0: off.
    double hourglass_coefficient = 0.0;
  } sph;

  struct Fem {
    std::string volumetric;  ///< "mean_dilatation" | "full"
  } fem;

  /// [manufactured] (issue 12): the solid is driven by a manufactured solution
  /// (verification/manufactured.h): driven nodes follow phi exactly, free nodes get the exact body
  /// force b0 and, on `free` faces, the exact traction. Solids, 3-D only.
  struct Manufactured {
    bool enabled = false;
    std::string motion;         ///< name of the generated motion (verification/generate_mms.py)
    double amplitude = 0.0;     ///< peak displacement / body size [-]
    double rotation = 0.0;      ///< peak rigid rotation [rad]
    double period = 0.0;        ///< period of the time factor [s]
    std::vector<NodeTag> free;  ///< faces loaded by the exact traction instead of following phi
    double layer = 2.0;         ///< SPH driven-layer thickness / h (>= 2: full supports for free particles)
  } manufactured;

  /// physics = "fluid" only (issue 6): weakly compressible corrected SPH, Eqs. (20)-(35).
  /// The shared keys above that fluids read: dimension, spacing, initial.{velocity, random_velocity,
  /// position_jitter, seed}, gravity, time, output, sph.{kernel, smoothing_ratio, correction}.
  struct Fluid {
    /// Box of the tank interior or periodic cell; walls on its non-periodic faces.
    std::array<double, 3> domain_origin{}, domain_size{};
    std::array<bool, 3> periodic{};  ///< per axis
    std::string walls = "all";       ///< "all" | "open_top" (no wall at y = max) | "none"
    std::string wall_pressure = "summation";  ///< boundary particles: "summation" | "extrapolated"
    std::array<double, 3> block_origin{}, block_size{};  ///< initial fluid block [m]
    double density = 0.0;              ///< rho0 [kg/m^3]
    double mach = 0.0;                 ///< M of Eq. (35) (0 when the sound speed is given)
    double reference_speed = 0.0;      ///< |v|_max of Eq. (35) [m/s]
    double sound_speed = 0.0;          ///< c0, resolved [m/s]
    double viscosity = 0.0;            ///< dynamic viscosity mu [Pa s]; 0 skips Eqs. (29)-(33)
    std::string tension = "allowed";   ///< "allowed" | "cut" (p = max(p, 0))
    double background_pressure = 0.0;  ///< [Pa]
    double damping_rate = 0.0;         ///< settling damping a -= zeta v [1/s]
    double damping_until = 0.0;        ///< damping acts for t < this [s]
    bool cylinder = false;             ///< rigid vertical cylinder obstacle (axis +y), 3-D
    std::array<double, 3> cylinder_centre{};  ///< x and z of its axis [m] (y ignored)
    double cylinder_radius = 0.0;             ///< [m]
    std::string smoothing = "constant";  ///< sph.smoothing: "constant" (Eq. 24) | "variable" (Eqs. 25-27)
    double neighbour_skin = 0.1;         ///< Verlet skin / kernel support [-]
    long reorder_every = 100;            ///< steps between Morton reorderings (at the next list build)
    std::string initial_field = "uniform";  ///< "uniform" | "taylor_green"
    double amplitude = 0.0;                 ///< Taylor-Green velocity amplitude U [m/s]
    std::string analysis = "none";  ///< "none" | "dam_break" | "hydrostatic" | "poiseuille" | "taylor_green"
    long snapshots = 0;             ///< particle-position CSV dumps at end * i / snapshots
  } fluid;

  std::vector<KeyRecord> records;  ///< every key read, for `describe`
  toml::table resolved;            ///< written as case.resolved.toml

  bool gravity_active() const { return gravity[0] != 0.0 || gravity[1] != 0.0 || gravity[2] != 0.0; }
};

/// Reads and validates a case (throws CaseError: CLI exit code 2).
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});
Scene load_scene(CaseReader& reader);

/// The scene's node set (builder picks integer divisions close to `spacing`), jitter applied.
template <int dim>
NodeSet<dim> build_node_set(const Scene& scene);

/// Eq. (13) with a fixed length: dt = alpha * l / c (alpha = time.courant, or `default_courant`
/// when the scene leaves it to the solver). The fluid (l = h0, c = c0) and the updated-Lagrangian
/// study solver (l = smallest cell edge) use it; the solid solvers take their step from the
/// current state every step instead (docs/method.md, "Time step": sph/stable_step.h,
/// fem_reference/explicit_solid.h). When time.step > 0 that fixed step is returned instead (a
/// warning on stderr when it exceeds the alpha = 1 bound l / c).
double stable_time_step(const Scene& scene, double length, double wave_speed, double default_courant = 0.3);

/// The fluid solver's default safety factor of its acoustic limit dt <= alpha h / c0 (Eq. 13; the
/// viscous and body-force limits beside it are fixed): the 0.25 every fluid case shipped with.
constexpr double kFluidCourant = 0.25;

/// The node whose history is reported as the tip: for a cylinder the axis node of the top face;
/// otherwise the node closest to the centre of the top face.
template <int dim>
std::size_t tip_node(const Scene& scene, const NodeSet<dim>& nodes);

}  // namespace sphfem
