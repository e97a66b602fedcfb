#include "cases/scene.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <fmt/format.h>

#include "verification/mms_generated.h"  // header only: the motion's name and admissible amplitude

namespace sphfem {

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides)
{
  CaseReader reader = CaseReader::from_file(path, overrides);
  return load_scene(reader);
}

namespace {

/// [time] keys common to solids and fluids. time.courant is optional (issue 13): each solver has
/// one default safety factor (docs/method.md, "Time step"); the fluid's is resolved here
/// (kFluidCourant), a solid scene keeps 0 = "the solver's default" (SPH sph::kSphCourant, FE
/// fem::kFemCourant), so a case file names it only to override it (studies, a stated physical reason).
void read_time_keys(CaseReader& r, Scene& s, bool fluid)
{
  s.time.end = r.real("time.end", "s", "end time", Range::positive());
  s.time.courant =
      fluid ? r.real_or("time.courant", kFluidCourant, "-",
                        "safety factor alpha of the acoustic limit of Eq. (13), dt <= alpha h / c0 (default: the "
                        "fluid solver's)",
                        Range::open_closed(0.0, 1.0))
            : r.real_or("time.courant", 0.0, "-",
                        "safety factor alpha of the solver's stable step from the current state, every step "
                        "(docs/method.md, Time step); absent: the solver's default (SPH 0.8 of the "
                        "operator's linear limit beta h0 / c_L with per-particle weights, FE 0.5 of min_e l_e / c_e); "
                        "an override for studies (above 1: past the linear limit, for stability sweeps)",
                        Range::open_closed(0.0, 2.0));
  if (!fluid)
    s.time.strain_increment = r.real_or(
        "time.strain_increment", 0.0, "-",
        "largest strain increment |Delta ln lambda_min| per step of the TL-SPH solid's step rule (docs/method.md, "
        "Time step); absent: the solver's default (sph::kSphStrainIncrement); an override for studies",
        Range::open_closed(0.0, 1.0));
}

/// [output] keys common to solids and fluids.
void read_output_keys(CaseReader& r, Scene& s)
{
  s.output.interval = r.real("output.interval", "s", "time between VTU frames and history rows", Range::positive());
  s.output.vtu = r.boolean_or("output.vtu", true, "write the VTU/PVD series");
  s.output.vtu_interval = r.real_or("output.vtu_interval", 0.0, "s",
                                    "time between VTU frames, a multiple of output.interval (0: every interval)",
                                    Range::non_negative());
  if (s.output.vtu_interval > 0.0) {
    const double k = s.output.vtu_interval / s.output.interval;
    if (k < 1.0 - 1e-9 || std::abs(k - std::round(k)) > 1e-6)
      r.fail("output.vtu_interval", fmt::format("expected a whole multiple of output.interval = {} s", s.output.interval));
  }
  s.output.progress_every =
      r.integer_or("output.progress_every", 500, "steps between progress lines", Range::closed(1, 1e9));
  s.output.checkpoint_interval = r.real_or(
      "output.checkpoint_interval", 0.0, "s",
      "simulated time between checkpoints in DIR/<solver>/checkpoint/ (sphfem run --restart DIR); 0: none",
      Range::non_negative());
}

/// The keys of a fluid scene (issue 6). Shared sections (time, output, sph) are read with the same
/// names, units and ranges as for solids.
void load_fluid_keys(CaseReader& r, Scene& s)
{
  auto& f = s.fluid;
  const int dim = s.dimension;
  const char* axis_name[3] = {"x", "y", "z"};

  // Domain: the tank interior (walls on its non-periodic faces) or the periodic cell.
  f.domain_origin = r.vec3_or("domain.origin", {0, 0, 0}, "m", "lower corner of the tank interior / periodic cell");
  f.domain_size = r.vec3("domain.size", "m", "edge lengths of the tank interior / periodic cell (z ignored in 2-D)");
  for (int d = 0; d < dim; ++d)
    if (!(f.domain_size[d] > 0.0)) r.fail("domain.size", fmt::format("component {} must be positive", d));
  const std::vector<std::string> axes = dim == 3 ? std::vector<std::string>{"x", "y", "z"}
                                                 : std::vector<std::string>{"x", "y"};
  for (const auto& a : r.string_list_or("domain.periodic", {}, axes, "periodic axes (no walls across them)"))
    f.periodic[a[0] - 'x'] = true;
  f.walls = r.choice_or("domain.walls", "all", {"all", "open_top", "none"},
                        "rigid planar walls on the non-periodic faces: all, all but y = max, or none");
  if (f.walls != "none" || r.has("obstacle.cylinder"))
    f.wall_pressure = r.choice_or("domain.wall_pressure", "summation", {"summation", "extrapolated"},
                                  "boundary-particle pressure: Tait of their own summation density "
                                  "(energy-conserving) or extrapolated from the fluid (Adami et al. 2012)");

  // Fluid block and material.
  f.block_origin = r.vec3_or("fluid.block_origin", f.domain_origin, "m", "lower corner of the initial fluid block");
  f.block_size = r.vec3_or("fluid.block_size", f.domain_size, "m", "edge lengths of the initial fluid block");
  for (int d = 0; d < dim; ++d) {
    if (!(f.block_size[d] > 0.0)) r.fail("fluid.block_size", fmt::format("component {} must be positive", d));
    const double tol = 1e-9 * f.domain_size[d];
    if (f.block_origin[d] < f.domain_origin[d] - tol ||
        f.block_origin[d] + f.block_size[d] > f.domain_origin[d] + f.domain_size[d] + tol)
      r.fail("fluid.block_size", fmt::format("the fluid block leaves the domain along {}", axis_name[d]));
    if (f.periodic[d] && (std::abs(f.block_origin[d] - f.domain_origin[d]) > tol ||
                          std::abs(f.block_size[d] - f.domain_size[d]) > tol))
      r.fail("fluid.block_size", fmt::format("along the periodic axis {} the block must fill the domain", axis_name[d]));
  }
  f.density = r.real("fluid.density", "kg/m^3", "rest density rho0 of Eq. (34)", Range::positive());
  if (r.has("fluid.sound_speed")) {
    f.sound_speed = r.real("fluid.sound_speed", "m/s", "sound speed c0 at rho0 (instead of fluid.mach)",
                           Range::positive());
  } else {
    f.mach = r.real("fluid.mach", "-", "Mach number M of Eq. (35), c0 = fluid.reference_speed / M",
                    Range::open(0.0, 1.0));
    f.reference_speed = r.real("fluid.reference_speed", "m/s", "largest expected flow speed |v|_max of Eq. (35)",
                               Range::positive());
    f.sound_speed = f.reference_speed / f.mach;
  }
  f.viscosity = r.real_or("fluid.viscosity", 0.0, "Pa s", "dynamic viscosity mu of Eq. (30); 0: inviscid",
                          Range::non_negative());
  f.tension = r.choice_or("fluid.tension", "allowed", {"allowed", "cut"},
                          "negative pressure: allowed, or cut (p = max(p, 0)) for free surfaces");
  f.background_pressure = r.real_or("fluid.background_pressure", 0.0, "Pa",
                                    "constant pressure added to Eq. (34)", Range::non_negative());
  f.damping_rate = r.real_or("fluid.damping_rate", 0.0, "1/s",
                             "settling damping a -= zeta v (0: none); its work is booked as dissipation",
                             Range::non_negative());

  // Obstacle.
  f.cylinder = r.boolean_or("obstacle.cylinder", false, "rigid vertical cylinder (axis +y) through the tank");
  if (f.cylinder) {
    if (dim != 3) r.fail("obstacle.cylinder", "the cylinder obstacle needs case.dimension = 3");
    f.cylinder_centre = r.vec3("obstacle.centre", "m", "a point of the cylinder axis (x and z used)");
    f.cylinder_radius = r.real("obstacle.radius", "m", "cylinder radius", Range::positive());
  }

  s.spacing = r.real("discretisation.spacing", "m", "particle spacing (integer divisions are chosen)",
                     Range::positive());
  const double smallest = *std::min_element(f.block_size.begin(), f.block_size.begin() + dim);
  if (s.spacing > smallest)
    r.fail("discretisation.spacing", fmt::format("expected at most the smallest block dimension {} m", smallest));

  // Initial conditions.
  s.initial.velocity = r.vec3_or("initial.velocity", {0, 0, 0}, "m/s", "uniform initial velocity");
  f.initial_field = r.choice_or("initial.field", "uniform", {"uniform", "taylor_green"},
                                "initial velocity field added to initial.velocity");
  if (f.initial_field == "taylor_green") {
    if (dim != 2) r.fail("initial.field", "\"taylor_green\" needs case.dimension = 2");
    if (std::abs(f.domain_size[0] - f.domain_size[1]) > 1e-9 * f.domain_size[0] || !f.periodic[0] || !f.periodic[1])
      r.fail("initial.field", "\"taylor_green\" needs a square domain periodic in x and y");
    f.amplitude = r.real("initial.amplitude", "m/s", "Taylor-Green amplitude U: u = U sin kx cos ky, v = -U cos kx sin ky",
                         Range::positive());
  }
  s.initial.random_velocity = r.real_or("initial.random_velocity", 0.0, "m/s",
                                        "amplitude of a seeded uniform random velocity field", Range::non_negative());
  s.initial.position_jitter = r.real_or("initial.position_jitter", 0.0, "-",
                                        "random initial particle displacement as a fraction of the spacing",
                                        Range::closed(0.0, 0.3));
  s.initial.seed = r.integer_or("initial.seed", 1, "seed of the random fields", Range::non_negative());
  s.gravity = r.vec3_or("body.gravity", {0, 0, 0}, "m/s^2", "gravitational acceleration g of Eq. (10)");

  // Time (same keys as solids).
  read_time_keys(r, s, true);
  if (f.damping_rate > 0.0)
    f.damping_until = r.real_or("fluid.damping_until", s.time.end, "s", "the settling damping acts for t < this",
                                Range::non_negative());

  // Output (same keys as solids).
  read_output_keys(r, s);

  // SPH.
  s.sph.kernel = r.choice_or("sph.kernel", "wendland_c2", {"wendland_c2", "cubic_spline"}, "SPH kernel (support 2h)");
  s.sph.smoothing_ratio = r.real_or("sph.smoothing_ratio", 1.3, "-", "smoothing length h / spacing",
                                    Range::closed(0.5, 4.0));
  f.smoothing = r.choice_or("sph.smoothing", "constant", {"constant", "variable"},
                            "constant h (Eq. 24) or variable h with rho h^d = const (Eqs. 25-27)");
  s.sph.correction = r.choice_or("sph.correction", "corrected", {"corrected", "none"},
                                 "viscous velocity gradient (Eq. 32) with corrected gradients or plain SPH "
                                 "(unused when inviscid)");
  f.neighbour_skin = r.real_or("sph.neighbour_skin", 0.1, "-",
                               "Verlet-list skin / kernel support (0: search every step)", Range::closed(0.0, 1.0));
  f.reorder_every = r.integer_or("sph.reorder_every", 100, "steps between space-filling-curve reorderings",
                                 Range::closed(1, 1e9));
  for (int d = 0; d < dim; ++d) {
    const double list_radius = 2.0 * s.sph.smoothing_ratio * s.spacing * (1.0 + f.neighbour_skin);
    if (f.periodic[d] && !(f.domain_size[d] > 2.0 * list_radius))
      r.fail("domain.size", fmt::format("the periodic length along {} must exceed twice the neighbour radius "
                                        "2 h (1 + skin) = {} m",
                                        axis_name[d], list_radius));
  }

  // Analysis.
  f.analysis = r.choice_or("analysis.kind", "none", {"none", "dam_break", "hydrostatic", "poiseuille", "taylor_green"},
                           "case metric computed from the run");
  if (f.analysis == "poiseuille") {
    if (!f.periodic[0] || f.periodic[1] || f.walls != "all" || !(s.gravity[0] > 0.0))
      r.fail("analysis.kind", "\"poiseuille\" needs walls at y = min, max, periodic x and body.gravity[0] > 0");
    if (!(f.viscosity > 0.0)) r.fail("analysis.kind", "\"poiseuille\" needs fluid.viscosity > 0");
  }
  if (f.analysis == "taylor_green" && (f.initial_field != "taylor_green" || !(f.viscosity > 0.0)))
    r.fail("analysis.kind", "\"taylor_green\" needs initial.field = \"taylor_green\" and fluid.viscosity > 0");
  if (f.analysis == "dam_break" || f.analysis == "hydrostatic") {
    if (f.walls == "none" || !(s.gravity[1] < 0.0))
      r.fail("analysis.kind", fmt::format("\"{}\" needs walls and gravity along -y", f.analysis));
    f.snapshots = r.integer_or("analysis.snapshots", 0, "particle-position CSV dumps at t = end i / snapshots",
                               Range::closed(0, 100));
  }
}

/// [manufactured] (issue 12, verification/manufactured.h): a solid driven by the generated
/// manufactured solution. Everything else that would act on the body (fixed nodes, a wall,
/// gravity, an initial velocity) is rejected: the source accounts for all of the motion.
void read_manufactured_keys(CaseReader& r, Scene& s)
{
  auto& m = s.manufactured;
  m.motion = r.choice_or("manufactured.motion", "none", {"none", mms::generated::kMotion},
                         "manufactured solution driving the solid (verification/generate_mms.py); none: off");
  m.enabled = m.motion != "none";
  if (!m.enabled) return;
  if (s.dimension != 3) r.fail("manufactured.motion", "a manufactured solution needs case.dimension = 3");
  m.amplitude = r.real("manufactured.amplitude", "-",
                       "peak displacement amplitude A / body size L of phi (strains ~ 2.4 A; generated table)",
                       Range::open_closed(0.0, mms::generated::kMaxAmplitude));
  m.rotation = r.real_or("manufactured.rotation", 0.0, "rad", "peak rigid rotation theta0 about (1, 2, 3)/sqrt(14)",
                         Range::closed(-3.2, 3.2));
  m.period = r.real("manufactured.period", "s", "period T of the time factor s(t) = (1 - cos(2 pi t / T)) / 2",
                    Range::positive());
  m.free.clear();
  for (const auto& t : r.string_list_or("manufactured.free", {}, {"base", "top", "lateral"},
                                        "faces loaded by the exact traction P N instead of following phi"))
    m.free.push_back(parse_node_tag(t));
  if (m.free.size() == 3) r.fail("manufactured.free", "at least one face group must be prescribed (follow phi)");
  m.layer = r.real_or("manufactured.layer", 2.0, "-",
                      "SPH driven-layer thickness / h from the prescribed faces (2: full kernel supports for the free "
                      "particles; 4: for their neighbours too, where Eq. 17 is a consistent divergence)",
                      Range::closed(2.0, 10.0));
  if (!s.boundary.fixed.empty()) r.fail("boundary.fixed", "expected none with a manufactured solution (it prescribes the motion)");
  if (s.boundary.wall) r.fail("boundary.wall", "expected false with a manufactured solution");
  if (s.gravity_active()) r.fail("body.gravity", "expected zero with a manufactured solution (b0 is the whole body force)");
  const auto zero = [](const std::array<double, 3>& a) { return a[0] == 0.0 && a[1] == 0.0 && a[2] == 0.0; };
  if (!zero(s.initial.velocity) || !zero(s.initial.angular_velocity) || s.initial.random_velocity > 0.0)
    r.fail("initial.velocity", "expected a body at rest with a manufactured solution (dphi/dt = 0 at t = 0)");
}

}  // namespace

Scene load_scene(CaseReader& r)
{
  Scene s;
  s.file = r.file();
  s.name = r.string_or("case.name", "unnamed", "case name used in reports");
  s.physics = r.choice_or("case.physics", "solid", {"solid", "fluid"}, "physics of the scene");
  s.dimension = static_cast<int>(r.integer_or("case.dimension", 3, "spatial dimension (2 = plane strain)",
                                              Range::closed(2, 3)));
  if (s.physics == "fluid") {
    // Its own key set: the solid-only keys (geometry, material, boundary, fem) are unknown here
    // and the fluid-only ones are unknown to solids, both rejected by finish().
    load_fluid_keys(r, s);
    r.finish();
    s.records = r.records();
    s.resolved = r.resolved_table();
    return s;
  }

  // Geometry
  s.geometry.shape = r.choice("geometry.shape", {"cylinder", "box"}, "body shape; cylinders have their axis along +y");
  if (s.geometry.shape == "cylinder") {
    if (s.dimension != 3) r.fail("geometry.shape", "\"cylinder\" needs case.dimension = 3");
    s.geometry.radius = r.real("geometry.radius", "m", "cylinder radius", Range::positive());
    s.geometry.length = r.real("geometry.length", "m", "cylinder length along +y", Range::positive());
  } else {
    s.geometry.origin = r.vec3_or("geometry.origin", {0, 0, 0}, "m", "lower corner of the box");
    s.geometry.size = r.vec3("geometry.size", "m", "edge lengths of the box (z ignored in 2-D)");
    for (int d = 0; d < s.dimension; ++d)
      if (!(s.geometry.size[d] > 0.0)) r.fail("geometry.size", fmt::format("component {} must be positive", d));
  }
  s.spacing = r.real("discretisation.spacing", "m", "target node spacing (integer divisions are chosen)",
                     Range::positive());
  const double smallest = s.geometry.shape == "cylinder"
                              ? std::min(s.geometry.radius, s.geometry.length)
                              : *std::min_element(s.geometry.size.begin(), s.geometry.size.begin() + s.dimension);
  if (s.spacing > smallest)
    r.fail("discretisation.spacing", fmt::format("expected at most the smallest body dimension {} m", smallest));

  // Material
  auto& m = s.material;
  m.model = r.choice("material.model", {"neo_hookean", "j2_plasticity"}, "constitutive law");
  m.density = r.real("material.density", "kg/m^3", "reference density rho0", Range::positive());
  if (m.model == "neo_hookean") {
    m.shear_modulus = r.real("material.shear_modulus", "Pa", "shear modulus mu", Range::positive());
    m.bulk_modulus = r.real("material.bulk_modulus", "Pa", "bulk modulus kappa", Range::positive());
  } else {
    m.youngs_modulus = r.real("material.youngs_modulus", "Pa", "Young's modulus E", Range::positive());
    m.poisson_ratio = r.real("material.poisson_ratio", "-", "Poisson's ratio nu", Range::open(-1.0, 0.5));
    m.yield_stress = r.real("material.yield_stress", "Pa", "initial yield stress sigma_y0", Range::positive());
    m.hardening_modulus =
        r.real("material.hardening_modulus", "Pa", "linear isotropic hardening modulus H", Range::non_negative());
    m.shear_modulus = m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio));
    m.bulk_modulus = m.youngs_modulus / (3.0 * (1.0 - 2.0 * m.poisson_ratio));
  }

  // Initial conditions
  s.initial.velocity = r.vec3_or("initial.velocity", {0, 0, 0}, "m/s", "uniform initial velocity");
  s.initial.angular_velocity =
      r.vec3_or("initial.angular_velocity", {0, 0, 0}, "rad/s", "initial rigid spin about initial.spin_centre");
  s.initial.spin_centre = r.vec3_or("initial.spin_centre", {0, 0, 0}, "m", "centre of the initial spin");
  s.initial.random_velocity = r.real_or("initial.random_velocity", 0.0, "m/s",
                                        "amplitude of a seeded uniform random velocity field", Range::non_negative());
  s.initial.position_jitter = r.real_or("initial.position_jitter", 0.0, "-",
                                        "random initial node displacement as a fraction of the spacing",
                                        Range::closed(0.0, 0.3));
  s.initial.seed = r.integer_or("initial.seed", 1, "seed of the random fields", Range::non_negative());

  // Boundary conditions
  for (const auto& t : r.string_list_or("boundary.fixed", {}, {"base", "top", "lateral", "axis"},
                                        "node tags held fixed from t = 0"))
    s.boundary.fixed.push_back(parse_node_tag(t));
  s.boundary.wall = r.boolean_or("boundary.wall", false, "rigid frictionless plane (node-on-plane contact)");
  if (s.boundary.wall) {
    s.boundary.wall_point = r.vec3("boundary.wall_point", "m", "a point of the rigid plane");
    s.boundary.wall_normal = r.vec3("boundary.wall_normal", "-", "normal of the plane, pointing into the body");
    const auto& n = s.boundary.wall_normal;
    if (!(std::hypot(n[0], n[1], n[2]) > 0.0)) r.fail("boundary.wall_normal", "expected a non-zero vector");
    s.boundary.wall_contact =
        r.choice_or("boundary.wall_contact", "unilateral", {"unilateral", "bilateral"},
                    "unilateral: nodes may leave the plane; bilateral: the base face is held on it (slides free)");
  }
  s.gravity = r.vec3_or("body.gravity", {0, 0, 0}, "m/s^2", "gravitational acceleration g of Eq. (10)");

  // Time
  read_time_keys(r, s, false);
  s.time.step = r.real_or("time.step", 0.0, "s",
                          "fixed step overriding the stable-step rule, for stability studies; rounded down to divide "
                          "output.interval (0: the time.courant rule)",
                          Range::non_negative());

  // Output
  read_output_keys(r, s);

  // SPH (wendland_c4: the example extension of docs/extending.md, solids only)
  s.sph.kernel = r.choice_or("sph.kernel", "wendland_c2",
                             {"wendland_c2", "cubic_spline"
#ifdef SPHFEM_EXAMPLE_EXTENSION
                              , "wendland_c4"
#endif
                             },
                             "SPH kernel (support 2h)");
  s.sph.smoothing_ratio = r.real_or("sph.smoothing_ratio", 1.3, "-", "smoothing length h / spacing",
                                    Range::closed(0.5, 4.0));
  s.sph.correction = r.choice_or("sph.correction", "corrected", {"corrected", "none"},
                                 "corrected gradients, Eqs. (3)-(4), or plain SPH gradients");
  s.sph.hourglass_coefficient =
      r.real_or("sph.hourglass_coefficient", 0.0, "-",
                "Ganzenmueller (2015) hourglass control amplitude (0: off; sph/hourglass.h)", Range::closed(0.0, 1e3));

  // FEM reference
  s.fem.volumetric = r.choice_or("fem.volumetric", "mean_dilatation", {"mean_dilatation", "full"},
                                 "volumetric treatment of the Q1 hexahedra");

  read_manufactured_keys(r, s);

  r.finish();
  s.records = r.records();
  s.resolved = r.resolved_table();
  return s;
}

template <int dim>
NodeSet<dim> build_node_set(const Scene& s)
{
  NodeSet<dim> ns;
  if constexpr (dim == 3) {
    if (s.geometry.shape == "cylinder")
      ns = make_cylinder(s.geometry.radius, s.geometry.length, s.spacing);
    else
      ns = make_box<3>(Eigen::Vector3d(s.geometry.origin.data()), Eigen::Vector3d(s.geometry.size.data()), s.spacing);
  } else {
    if (s.geometry.shape != "box") throw CaseError(s.file + ": 2-D scenes must be boxes");
    ns = make_box<2>(Eigen::Vector2d(s.geometry.origin[0], s.geometry.origin[1]),
                     Eigen::Vector2d(s.geometry.size[0], s.geometry.size[1]), s.spacing);
  }
  if (s.initial.position_jitter > 0.0) {
    std::mt19937_64 rng(static_cast<std::uint64_t>(s.initial.seed));
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double a = s.initial.position_jitter * ns.mean_edge_length;
    for (auto& x : ns.X)
      for (int d = 0; d < dim; ++d) x[d] += a * u(rng);
    ns.finalise();
  }
  return ns;
}

double stable_time_step(const Scene& s, double min_edge_length, double wave_speed, double default_courant)
{
  const double bound = min_edge_length / wave_speed;  // Eq. (13) with alpha = 1, the case file's largest
  if (s.time.step > 0.0) {
    if (s.time.step > bound)
      fmt::print(stderr, "warning: time.step = {:.4e} s exceeds the Eq. (13) bound l / c = {:.4e} s (Courant {:.3f})\n",
                 s.time.step, bound, s.time.step / bound);
    return s.time.step;
  }
  return (s.time.courant > 0.0 ? s.time.courant : default_courant) * bound;
}

template <int dim>
std::size_t tip_node(const Scene& s, const NodeSet<dim>& ns)
{
  Eigen::Matrix<double, dim, 1> target;
  if (s.geometry.shape == "cylinder") {
    target.setZero();
    target[1] = s.geometry.length;
  } else {
    for (int d = 0; d < dim; ++d) target[d] = s.geometry.origin[d] + 0.5 * s.geometry.size[d];
    target[1] = s.geometry.origin[1] + s.geometry.size[1];
  }
  std::size_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < ns.size(); ++i) {
    const double d = (ns.X[i] - target).squaredNorm();
    if (d < best_d) best_d = d, best = i;
  }
  return best;
}

template NodeSet<2> build_node_set<2>(const Scene&);
template NodeSet<3> build_node_set<3>(const Scene&);
template std::size_t tip_node<2>(const Scene&, const NodeSet<2>&);
template std::size_t tip_node<3>(const Scene&, const NodeSet<3>&);

}  // namespace sphfem
