#include "sph/fluid/fluid_solver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>
#include <omp.h>

#include "sph/fluid/kernel_shape.h"

namespace sphfem::sph::fluid {

namespace {

/// Relative h bounds of the variable-h solve: a particle that loses most of its neighbours
/// (spray) would need h -> infinity to keep rho h^d constant; it is held at 1.5 h(t0) instead.
constexpr double kMinSmoothingRatio = 0.5, kMaxSmoothingRatio = 1.5;
/// Extra neighbour radius with variable h, so that h can grow this much between list builds.
constexpr double kVariableHAllowance = 1.02;
/// Newton tolerance on |rho h^d - C| / C (Eq. 25).
constexpr double kNewtonTolerance = 1e-12;
/// |det M| below which the correction of Eq. (4) is not applied (a particle with too few
/// neighbours, e.g. an isolated drop): plain SPH gradients are used for it instead.
constexpr double kSingularMoment = 1e-3;

template <int dim>
double pow_dim(double v)
{
  return dim == 2 ? v * v : v * v * v;
}

}  // namespace

template <int dim>
FluidSolver<dim>::FluidSolver(const Scene& scene) : FluidSolver(scene, build_fluid_setup<dim>(scene))
{
  // The SIMD loops read positions as dim contiguous doubles per particle.
  static_assert(sizeof(Point) == dim * sizeof(double));
}

template <int dim>
FluidSolver<dim>::FluidSolver(const Scene& scene, FluidSetup<dim> setup)
    : scene_(scene),
      eos_(scene.fluid.density, scene.fluid.sound_speed, scene.fluid.background_pressure, scene.fluid.tension == "cut"),
      wall_eos_(scene.fluid.density, scene.fluid.sound_speed, scene.fluid.background_pressure, true),
      viscosity_(scene.fluid.viscosity),
      kernel_type_(parse_kernel(scene.sph.kernel))
{
  x = std::move(setup.x);
  v = std::move(setup.v);
  mass = std::move(setup.mass);
  n_fluid_ = setup.n_fluid;
  box_ = setup.box;
  h0_ = setup.smoothing_length;
  spacing_ = setup.spacing;
  const std::size_t n = x.size();
  acc.assign(n, Point::Zero());
  rho.assign(n, scene.fluid.density);
  pressure.assign(n, 0.0);
  h.assign(n, h0_);
  id.resize(n);
  std::iota(id.begin(), id.end(), 0);
  periodic_ = box_.any();
  for (int d = 0; d < 3; ++d) image_length_[d] = 0.0, image_half_[d] = std::numeric_limits<double>::infinity();
  for (int d = 0; d < dim; ++d)
    if (box_.periodic[d]) {
      image_length_[d] = box_.length[d];
      image_half_[d] = 0.5 * box_.length[d];
    }
  variable_ = scene.fluid.smoothing == "variable";
  viscous_ = viscosity_.active();
  gravity_ = scene.gravity_active();
  corrected_ = scene.sph.correction == "corrected";
  extrapolated_walls_ = scene.fluid.wall_pressure == "extrapolated";
  skin_ = scene.fluid.neighbour_skin;
  damping_ = scene.fluid.damping_rate;
  damping_until_ = scene.fluid.damping_until;
  for (int d = 0; d < dim; ++d) g_[d] = scene.gravity[d];
  q_.assign(n, 0.0);
  omega_.assign(n, 1.0);
  near_wall_.assign(n_fluid_, 0);
  // Inviscid walls need only their fluid neighbours each step (the boundary-boundary part of their
  // density is static); a viscous wall's velocity gradient needs its boundary neighbours too.
  boundary_rows_ = viscous_ ? BoundaryRows::all_neighbours : BoundaryRows::partners_only;
  if (variable_) {
    rho_h_.assign(n, 0.0);
  }
  if (viscous_) {
    stress_l_.assign(n, Mat::Zero());
    grad_v_.assign(n, Mat::Zero());
    if (n > n_fluid_) {
      wall_normal_ = std::move(setup.wall_normal);
      wall_distance_ = std::move(setup.wall_distance);
      wall_normal_.resize(n, Point::Zero());
      wall_distance_.resize(n, 0.0);
    }
  }
  if (periodic_) shift_.assign(n, Point::Zero());
  for (std::size_t a = n_fluid_; a < n; ++a) v[a].setZero();

  // Eq. (13): acoustic limit alpha h / c0, with the viscous (0.125 h^2 / nu) and body-force
  // (0.25 sqrt(h / |g|)) limits of Morris, Fox & Zhu (1997, J. Comput. Phys. 136, Eqs. 22-23)
  // and Monaghan (1992). The run keeps dt fixed (symplectic leap-frog); c(rho) exceeds c0 by
  // (gamma - 1)/2 * (rho/rho0 - 1), i.e. ~3 % at the 1 % density variation of M = 0.1.
  // Wall contact: a repulsive pair potential between fluid and boundary particles, m_a D phi(r0/r),
  // phi(s) = s^12/12 - s^4/4 + 1/6 for r < r0 (the force of Monaghan 1994's boundary, written as a
  // potential so that the energy stays conserved). r0 stays below the resting fluid-to-boundary
  // distance (one spacing, 0.967 spacing at the 10 % compression of an impact in 3-D), so it acts only
  // on a particle that has reached the wall surface. It must close the widest hole of the first
  // boundary layer, the point equidistant from its nearest boundary particles: 0.5 spacing from 2 of
  // them in 2-D, 0.71 spacing from 4 in 3-D. r0 = 0.75 spacing (2-D) puts a barrier 2 phi(1.5) = 19 D
  // there; in 3-D 0.75 gives only 4 phi(1.06) = 0.08 D (a 6 m/s spray particle reached the first
  // layer in the default dam_break_cylinder run), so 3-D uses r0 = 0.9 spacing: 4 phi(1.27) = 4.1 D,
  // which stops any particle slower than 2.9 |v|_max. D = |v|_max^2 of Eq. (35) (0.01 c0^2 when the
  // sound speed is given); the contact time r0 / |v|_max stays far above dt.
  contact_range_ = (dim == 3 ? 0.9 : 0.75) * spacing_;
  const double v_ref = scene.fluid.mach > 0.0 ? scene.fluid.reference_speed : 0.1 * eos_.sound_speed();
  contact_strength_ = v_ref * v_ref;
  limits_.acoustic = stable_time_step(scene, h0_, eos_.sound_speed());
  limits_.viscous = viscous_ ? 0.125 * h0_ * h0_ / (viscosity_.dynamic_viscosity() / scene.fluid.density)
                             : std::numeric_limits<double>::infinity();
  limits_.body_force = gravity_ ? 0.25 * std::sqrt(h0_ / g_.norm()) : std::numeric_limits<double>::infinity();
  limits_.dt = std::min({limits_.acoustic, limits_.viscous, limits_.body_force});
  dt_ = limits_.dt;

  const bool walls = n > n_fluid_;
  passes_.push_back("kick+drift (Eq. 12)");
  // What update_neighbour_list does: a cell-list build when support + 2 max|x - x_build| reaches the
  // list radius (every step for skin 0 and constant h), Morton reorder at the first build after
  // sph.reorder_every steps.
  passes_.push_back(fmt::format(
      "neighbour_list (cell list -> Verlet rows, skin {} of the support, {}, Morton reorder at the first rebuild "
      "after every {} steps{})",
      skin_,
      skin_ > 0 || variable_ ? "rebuilt when a particle has moved half the skin" : "rebuilt every step",
      scene.fluid.reorder_every, periodic_ ? ", periodic" : ""));
  passes_.push_back(variable_ ? "density+smoothing_length (Eqs. 20, 25, 27; Newton per particle)"
                              : "density (Eq. 20)");
  passes_.push_back(fmt::format("pressure (Tait Eq. 34, k = {:.4g} Pa{})", eos_.bulk_modulus(),
                                eos_.cuts_tension() ? ", tension cut" : ""));
  if (walls)
    passes_.push_back(extrapolated_walls_
                          ? "wall_pressure (boundary particles: Adami 2012 extrapolation, own-density floor)"
                          : "wall_pressure (boundary particles: own summation density, Eqs. 20 and 34)");
  if (walls && !viscous_)
    passes_.back() += " [boundary rows: fluid neighbours only, static boundary part summed once]";
  if (walls && viscous_) passes_.push_back("wall_velocity (no-slip ghost)");
  if (walls)
    passes_.push_back(fmt::format("wall_contact (repulsive pair potential inside {:g} dx, in the force loop)",
                                  contact_range_ / spacing_));
  if (viscous_)
    passes_.push_back(fmt::format("velocity_gradient+viscous_stress (Eqs. 32, 31; {})",
                                  corrected_ ? "corrected gradients" : "plain SPH gradients"));
  passes_.push_back(std::string(variable_ ? "force (pressure Eq. 26" : "force (pressure Eq. 24") +
                    (viscous_ ? " + viscous Eq. 33)" : ")"));
  if (gravity_) passes_.push_back("gravity (Eq. 10)");
  if (damping_ > 0.0) passes_.push_back(fmt::format("damping (settling, zeta = {} 1/s, t < {} s)", damping_,
                                                    damping_until_));
  passes_.push_back("kick (Eq. 12)");

  select_kernels();
  initialise();
}

template <int dim>
void FluidSolver<dim>::select_kernels()
{
  auto pick = [&](auto shape) {
    using Shape = decltype(shape);
    auto by_periodic = [&](auto P) {
      auto by_variable = [&](auto V) {
        if (viscous_)
          compute_ = &FluidSolver::compute_impl<Shape, decltype(P)::value, decltype(V)::value, true>;
        else
          compute_ = &FluidSolver::compute_impl<Shape, decltype(P)::value, decltype(V)::value, false>;
      };
      if (variable_)
        by_variable(std::true_type{});
      else
        by_variable(std::false_type{});
    };
    if (periodic_)
      by_periodic(std::true_type{});
    else
      by_periodic(std::false_type{});
  };
  if (kernel_type_ == KernelType::wendland_c2)
    pick(WendlandC2Shape<dim>{});
  else
    pick(CubicSplineShape<dim>{});
}

template <int dim>
void FluidSolver<dim>::initialise()
{
  bad_particle_ = -1;
  update_neighbour_list(true);
  if (variable_ && rho_h_[0] == 0.0) {
    // rho_a(t0) by Eq. (20) with h_a(t0) = h0, then C_a = rho_a(t0) h0^d (Eq. 25).
    variable_ = false;
    select_kernels();
    (this->*compute_)();
    variable_ = true;
    select_kernels();
    for (std::size_t a = 0; a < n_fluid_; ++a) rho_h_[a] = rho[a] * pow_dim<dim>(h0_);
  }
  (this->*compute_)();
  check_finite();
}

template <int dim>
void FluidSolver<dim>::update_neighbour_list(bool force)
{
  double h_max = h0_;
  if (variable_)
    for (std::size_t a = 0; a < n_fluid_; ++a) h_max = std::max(h_max, h[a]);
  const double support = 2.0 * h_max;
  if (!force && support + 2.0 * std::sqrt(max_disp2_) < list_.radius()) return;
  if (periodic_)
    for (std::size_t a = 0; a < n_fluid_; ++a) shift_[a] += box_.wrap(x[a]);
  if (list_.builds() == 0 || steps_since_reorder_ >= scene_.fluid.reorder_every) reorder();
  const double radius = support * (1.0 + skin_) * (variable_ ? kVariableHAllowance : 1.0) * (1.0 + 1e-12);
  list_.build(x, radius, box_, n_fluid_, boundary_rows_);
  x_build_.assign(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n_fluid_));
  max_disp2_ = 0.0;
}

template <int dim>
void FluidSolver<dim>::reorder()
{
  const std::size_t n = x.size();
  auto apply = [&](const std::vector<std::int32_t>& perm) {
    auto permute = [&](auto& vec, auto& scratch) {
      if (vec.size() != n) return;
      scratch.resize(n);
      for (std::size_t i = 0; i < n; ++i) scratch[i] = vec[perm[i]];
      std::swap(vec, scratch);
    };
    permute(x, scratch_point_);
    permute(v, scratch_point_);
    permute(acc, scratch_point_);
    permute(shift_, scratch_point_);
    permute(mass, scratch_scalar_);
    permute(rho, scratch_scalar_);
    permute(pressure, scratch_scalar_);
    permute(h, scratch_scalar_);
    permute(q_, scratch_scalar_);
    permute(omega_, scratch_scalar_);
    permute(rho_h_, scratch_scalar_);
    permute(id, scratch_id_);
    permute(stress_l_, scratch_mat_);
    permute(grad_v_, scratch_mat_);
    permute(wall_normal_, scratch_point_);
    permute(wall_distance_, scratch_scalar_);
    permute(wall_static_rho_, scratch_scalar_);
  };
  const double cell = 2.0 * h0_;
  apply(morton_order<dim>(x, 0, n_fluid_, cell));
  if (reorders_ == 0 && n > n_fluid_) apply(morton_order<dim>(x, n_fluid_, n, cell));  // boundary: once
  ++reorders_;
  steps_since_reorder_ = 0;
}

template <int dim>
std::size_t FluidSolver<dim>::index_of_id(std::int64_t wanted) const
{
  for (std::size_t a = 0; a < id.size(); ++a)
    if (id[a] == wanted) return a;
  return id.size();
}

template <int dim>
template <class Shape, bool periodic, bool variable>
bool FluidSolver<dim>::density_pass(double h_valid)
{
  const std::size_t nf = n_fluid_;
  const auto& rows = list_.rows();
  const std::int64_t* offset = rows.offset.data();
  const std::int32_t* index = rows.index.data();
  const double* P = x.data()->data();  // dim coordinates per particle, contiguous
  const double* m = mass.data();
  double L[dim], Lh[dim];  // local copies (broadcast registers in the SIMD loops); Lh = L/2, inf if not periodic
  for (int d = 0; d < dim; ++d) L[d] = image_length_[d], Lh[d] = image_half_[d];
  bool ok = true;
  if constexpr (!variable) {
    const double inv_h = 1.0 / h0_, norm = kernel_norm<dim, Shape>(inv_h);
    // Also flags the particles within r0 of a boundary particle, the only ones the force pass
    // evaluates the wall contact for.
    const std::int64_t nf_signed = static_cast<std::int64_t>(nf);
    const double r0_sq = x.size() > nf ? contact_range_ * contact_range_ : 0.0;
    std::uint8_t* near_wall = near_wall_.data();
#pragma omp parallel for schedule(static)
    for (std::size_t a = 0; a < nf; ++a) {
      double xa[dim];
      for (int d = 0; d < dim; ++d) xa[d] = P[dim * a + d];
      double sum = 0.0, touch = 0.0;
      // Branch-free over the Verlet row (W = 0 beyond the support): vectorised gathers.
#pragma omp simd reduction(+ : sum) reduction(max : touch)
      for (std::int64_t k = offset[a]; k < offset[a + 1]; ++k) {
        const std::int64_t b = index[k];
        double r2 = 0.0;
        for (int d = 0; d < dim; ++d) {
          double dd = xa[d] - P[dim * b + d];
          if constexpr (periodic) dd = dd > Lh[d] ? dd - L[d] : (dd < -Lh[d] ? dd + L[d] : dd);  // minimum image
          r2 += dd * dd;
        }
        sum += m[b] * Shape::value_q(std::sqrt(r2) * inv_h, norm);  // Eq. (20)
        touch = std::max(touch, b >= nf_signed && r2 < r0_sq ? 1.0 : 0.0);
      }
      rho[a] = sum;
      near_wall[a] = touch > 0.0;
    }
  } else {
    int flagged = 0;
#pragma omp parallel for schedule(static) reduction(max : flagged)
    for (std::size_t a = 0; a < nf; ++a) {
      double xa[dim];
      for (int d = 0; d < dim; ++d) xa[d] = P[dim * a + d];
      const double C = rho_h_[a];
      double lo = kMinSmoothingRatio * h0_, hi = std::min(kMaxSmoothingRatio * h0_, h_valid);
      double ha = std::clamp(h[a], lo, hi);
      double rho_a = 0.0, s = 0.0;
      for (int it = 0; it < 60; ++it) {
        // rho(h) (Eq. 20) and s = sum_b m_b r dW/dr at h.
        const double inv_h = 1.0 / ha, norm = kernel_norm<dim, Shape>(inv_h);
        double sum = 0.0, srw = 0.0;
#pragma omp simd reduction(+ : sum, srw)
        for (std::int64_t k = offset[a]; k < offset[a + 1]; ++k) {
          const std::int64_t b = index[k];
          double r2 = 0.0;
          for (int d = 0; d < dim; ++d) {
            double dd = xa[d] - P[dim * b + d];
            if constexpr (periodic) dd = dd > Lh[d] ? dd - L[d] : (dd < -Lh[d] ? dd + L[d] : dd);
            r2 += dd * dd;
          }
          const double q = std::sqrt(r2) * inv_h;
          sum += m[b] * Shape::value_q(q, norm);
          srw += m[b] * Shape::gradient_factor_q(q, inv_h, norm) * r2;
        }
        rho_a = sum;
        s = srw;
        // Eq. (25) as g(h) = rho(h) h^d - C = 0; g increases with h, g'(h) = -h^(d-1) s > 0.
        const double hd = pow_dim<dim>(ha);
        const double g = rho_a * hd - C;
        if (std::abs(g) <= kNewtonTolerance * C) break;
        if (g > 0.0)
          hi = ha;
        else
          lo = ha;
        if (hi - lo <= 1e-14 * ha) break;
        const double dg = -s * hd / ha;
        double next = dg > 0.0 ? ha - g / dg : 0.5 * (lo + hi);
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
        ha = next;
      }
      if (ha >= h_valid * (1.0 - 1e-12) && h_valid < kMaxSmoothingRatio * h0_) flagged = 1;  // needs a wider list
      h[a] = ha;
      rho[a] = rho_a;
      omega_[a] = -s / (dim * rho_a);  // Omega_a = -alpha_a, Eq. (27)
    }
    ok = flagged == 0;
  }
  return ok;
}

template <int dim>
template <class Shape, bool periodic, bool variable, bool viscous>
void FluidSolver<dim>::compute_impl()
{
  solve_density<Shape, periodic, variable>();           // Eq. (20); variable h: Eqs. (25), (27)
  internal_energy_ = pressure_pass<variable>();         // Eqs. (34), (7)
  if (x.size() > n_fluid_)                              // Adami 2012 Eq. (27) or Eqs. (20), (34)
    internal_energy_ += wall_pass<Shape, periodic, viscous>();
  if constexpr (viscous) velocity_gradient_pass<Shape, periodic, variable>();  // Eqs. (3)-(4), (31)-(32)
  force_pass<Shape, periodic, variable, viscous>();     // Eq. (24) or (26), Eq. (33), wall contact
}

template <int dim>
template <class Shape, bool periodic, bool variable>
void FluidSolver<dim>::solve_density()
{
  // Density (and h) of the fluid particles; with variable h a particle whose h outgrows the list
  // widens it and the pass runs again.
  for (int attempt = 0;; ++attempt) {
    const double h_valid = 0.5 * (list_.radius() - 2.0 * std::sqrt(max_disp2_));
    if (density_pass<Shape, periodic, variable>(h_valid)) break;
    if (attempt == 4) throw InstabilityError(fmt::format("smoothing lengths keep growing at t = {:.6e} s", time_));
    for (std::size_t a = 0; a < n_fluid_; ++a)
      h[a] = std::min(h[a] * 1.01, kMaxSmoothingRatio * h0_);  // room for the next solve
    update_neighbour_list(true);
  }
}

template <int dim>
template <bool variable>
double FluidSolver<dim>::pressure_pass()
{
  // Pressure, Eq. (34), the factor p / (Omega rho^2) of Eqs. (24)/(26), and internal energy, Eq. (7).
  const double* m = mass.data();
  double energy = 0.0;
#pragma omp parallel for schedule(static) reduction(+ : energy)
  for (std::size_t a = 0; a < n_fluid_; ++a) {
    const double p = eos_.pressure(rho[a]);
    pressure[a] = p;
    q_[a] = p / (rho[a] * rho[a]) / (variable ? omega_[a] : 1.0);
    energy += m[a] * eos_.energy_per_mass(rho[a]);
  }
  return energy;
}

template <int dim>
template <class Shape, bool periodic>
void FluidSolver<dim>::compute_wall_static_density()
{
  // The boundary-boundary part of a boundary particle's Eq. (20), sum_{b boundary} m_b W(x_a - x_b, h0):
  // the walls do not move, so it is summed once, on a list of the boundary particles alone.
  const std::size_t n = x.size(), nf = n_fluid_;
  wall_static_rho_.assign(n, 0.0);
  if (n == nf) return;
  const std::vector<Point> xw(x.begin() + static_cast<std::ptrdiff_t>(nf), x.end());
  NeighbourList<dim> walls;
  walls.build(xw, 2.0 * h0_ * (1.0 + 1e-12), box_, xw.size());
  const auto& rows = walls.rows();
  const double inv_h0 = 1.0 / h0_, norm0 = kernel_norm<dim, Shape>(inv_h0);
  const double* m = mass.data() + nf;
#pragma omp parallel for schedule(static)
  for (std::size_t w = 0; w < xw.size(); ++w) {
    double own = 0.0;
    for (std::int64_t k = rows.offset[w]; k < rows.offset[w + 1]; ++k) {
      const std::int32_t b = rows.index[k];
      Point dx = xw[w] - xw[b];
      if constexpr (periodic) box_.minimum_image(dx);
      own += m[b] * Shape::value_q(std::sqrt(dx.squaredNorm()) * inv_h0, norm0);
    }
    wall_static_rho_[nf + w] = own;
  }
}

template <int dim>
template <class Shape, bool periodic, bool viscous>
double FluidSolver<dim>::wall_pass()
{
  // Boundary particles: pressure extrapolated from the fluid, p_w = [sum_f p_f W_wf +
  // g . sum_f rho_f (x_w - x_f) W_wf] / sum_f W_wf (Adami et al. 2012, Eq. 27, wall at rest),
  // floored by the pressure of the boundary particle's own summation density (Eq. 20 over fluid
  // and boundary neighbours, the "dynamic boundary particle" of Crespo et al. 2007). The floor is
  // inactive in a resting fluid (a boundary particle's own density is at most that of the fluid
  // beside it) and takes over where the extrapolated pressure vanishes, at a free surface with
  // the tension cut, so that a fluid particle pressed into a wall is always pushed back. The
  // density follows from the inverse of Eq. (34); with viscosity, the no-slip ghost velocity.
  // With partners-only boundary rows (inviscid walls) a row lists the fluid neighbours alone and the
  // boundary part of the own density is the static sum of compute_wall_static_density.
  const std::size_t n = x.size(), nf = n_fluid_;
  const bool static_part = list_.boundary_rows() == BoundaryRows::partners_only;
  if (static_part && wall_static_rho_.size() != n) compute_wall_static_density<Shape, periodic>();
  const auto& rows = list_.rows();
  const std::int64_t* offset = rows.offset.data();
  const std::int32_t* index = rows.index.data();
  const double* m = mass.data();
  const double inv_h0 = 1.0 / h0_, norm0 = kernel_norm<dim, Shape>(inv_h0), r2max0 = 4.0 * h0_ * h0_;
  const double p_floor = eos_.background_pressure() - 0.5 * eos_.bulk_modulus();
  const double* P = x.data()->data();
  double L[dim], Lh[dim];
  for (int d = 0; d < dim; ++d) L[d] = image_length_[d], Lh[d] = image_half_[d];
  const double* pr = pressure.data();
  const double* de = rho.data();
  double g[dim];
  for (int d = 0; d < dim; ++d) g[d] = g_[d];
  double wall_energy = 0.0;
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : wall_energy)
  for (std::size_t a = nf; a < n; ++a) {
    if (offset[a + 1] == offset[a]) continue;  // no fluid neighbour: the row is empty
    double xa[dim];
    for (int d = 0; d < dim; ++d) xa[d] = P[dim * a + d];
    double S = 0.0, sp = 0.0, own = 0.0;
#pragma omp simd reduction(+ : S, sp, own)
    for (std::int64_t k = offset[a]; k < offset[a + 1]; ++k) {
      const std::int64_t b = index[k];
      double r2 = 0.0, gdx = 0.0;
      for (int d = 0; d < dim; ++d) {
        double dd = xa[d] - P[dim * b + d];
        if constexpr (periodic) dd = dd > Lh[d] ? dd - L[d] : (dd < -Lh[d] ? dd + L[d] : dd);
        r2 += dd * dd;
        gdx += g[d] * dd;
      }
      const double w = Shape::value_q(std::sqrt(r2) * inv_h0, norm0);
      own += m[b] * w;
      // Fluid neighbours only, and their pressure and density read only for them: this loop
      // writes pressure[a] and rho[a] of the wall particles, so reading pr[b], de[b] of a wall
      // neighbour (even times a zero weight) was a data race (make test-race, ThreadSanitizer).
      // The sums are unchanged: a wall neighbour added exactly 0.0 to both before.
      const bool fluid_b = b < static_cast<std::int64_t>(nf);
      S += fluid_b ? w : 0.0;
      sp += fluid_b ? (pr[b] + de[b] * gdx) * w : 0.0;
    }
    if (static_part) own += wall_static_rho_[a];
    double p, r;
    if (extrapolated_walls_) {
      p = S > 0.0 ? std::max(sp / S, eos_.pressure(own)) : eos_.background_pressure();
      if (eos_.cuts_tension()) p = std::max(p, 0.0);
      p = std::max(p, p_floor);
      r = S > 0.0 ? eos_.density(p) : eos_.rest_density();
    } else {
      // Constrained particles of the Lagrangian: Eq. (20) and Eq. (34) with the tension cut (a
      // wall does not pull on the fluid), so Eq. (24) stays -dP_int/dx for the fluid particles.
      r = own;
      p = wall_eos_.pressure(own);
      wall_energy += m[a] * wall_eos_.energy_per_mass(own);
    }
    pressure[a] = p;
    rho[a] = r;
    q_[a] = p / (r * r);
    if constexpr (viscous) {
      // Linear extrapolation through the wall (at rest): the fluid sample sits at the mean
      // distance dbar_f = sd/S - d_w from the wall surface, the ghost at -d_w.
      const Point xw = x[a], nw = wall_normal_[a];
      Point sv = Point::Zero();
      double sd = 0.0;
      for (std::int64_t k = offset[a]; k < offset[a + 1]; ++k) {
        const std::int32_t b = index[k];
        if (static_cast<std::size_t>(b) >= nf) continue;
        Point dx = xw - x[b];
        if constexpr (periodic) box_.minimum_image(dx);
        const double r2 = dx.squaredNorm();
        if (r2 >= r2max0) continue;
        const double w = Shape::value(std::sqrt(r2), inv_h0, norm0);
        sv += v[b] * w;
        sd += (-nw.dot(dx)) * w;  // n_w . (x_f - x_w): distance of x_f from the wall particle's plane
      }
      const double dw = wall_distance_[a];
      const double df = std::max(S > 0.0 ? sd / S - dw : 0.0, 0.25 * spacing_);
      v[a] = S > 0.0 ? Point(-(dw / df) * sv / S) : Point::Zero();
    }
  }
  return wall_energy;  // boundary particles (summation model): part of P_int
}

template <int dim>
template <class Shape, bool periodic, bool variable>
void FluidSolver<dim>::velocity_gradient_pass()
{
  // Velocity gradients with corrected gradients of the current configuration (Eqs. 3-4, 32) and
  // A_a = sigma_a L_a (Eq. 31), on fluid and boundary particles.
  const std::size_t n = x.size();
  const auto& rows = list_.rows();
  const std::int64_t* offset = rows.offset.data();
  const std::int32_t* index = rows.index.data();
  const Point* X = x.data();
  const double* m = mass.data();
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    const Point xa = X[a], va = v[a];
    const double ha = variable ? h[a] : h0_;
    const double inv_h = 1.0 / ha, norm = kernel_norm<dim, Shape>(inv_h), r2max = 4.0 * ha * ha;
    Mat M = Mat::Zero(), G = Mat::Zero();
    for (std::int64_t k = offset[a]; k < offset[a + 1]; ++k) {
      const std::int32_t b = index[k];
      Point dx = xa - X[b];
      if constexpr (periodic) box_.minimum_image(dx);
      const double r2 = dx.squaredNorm();
      if (r2 >= r2max) continue;
      const double f = m[b] / rho[b] * Shape::gradient_factor(std::sqrt(r2), inv_h, norm);  // V_b dW/dr / r
      M.noalias() -= (f * dx) * dx.transpose();           // sum_b V_b (x_b - x_a) (x) grad W_b(x_a)
      G.noalias() += (f * (v[b] - va)) * dx.transpose();  // sum_b V_b (v_b - v_a) (x) grad W_b(x_a)
    }
    Mat grad = G, Linv = Mat::Identity();
    if (corrected_ && std::abs(M.determinant()) > kSingularMoment) {
      Linv = M.inverse();  // L^T = M^-1 (M symmetric)
      grad = G * Linv;     // Eq. (32): grad v = sum_b (v_b - v_a) (x) L ghat_b = G L^T
    }
    grad_v_[a] = grad;
    stress_l_[a] = viscosity_.template stress<dim>(grad) * Linv;  // sigma L, L = M^-T = M^-1
  }
}

template <int dim>
template <class Shape, bool periodic, bool variable, bool viscous>
void FluidSolver<dim>::force_pass()
{
  // Forces on the fluid particles: Eq. (24) or (26), plus Eq. (33).
  const std::size_t n = x.size(), nf = n_fluid_;
  const auto& rows = list_.rows();
  const std::int64_t* offset = rows.offset.data();
  const std::int32_t* index = rows.index.data();
  const double* m = mass.data();
  double power = 0.0, damp_power = 0.0;
  std::int64_t bad = -1;
  const bool damping = damping_ > 0.0 && time_ < damping_until_;
  const double* P = x.data()->data();
  double L[dim], Lh[dim];  // local copies (broadcast registers in the SIMD loops); Lh = L/2, inf if not periodic
  for (int d = 0; d < dim; ++d) L[d] = image_length_[d], Lh[d] = image_half_[d];
  const double* qq = q_.data();
  const double* hh = h.data();
  const std::int64_t nf_signed = static_cast<std::int64_t>(nf);
  const double r0_sq = n > nf ? contact_range_ * contact_range_ : 0.0;  // no walls: never touching
  const std::uint8_t* near_wall = near_wall_.data();
  double contact_energy = 0.0;
#pragma omp parallel for schedule(static) reduction(+ : power, damp_power, contact_energy) reduction(max : bad)
  for (std::size_t a = 0; a < nf; ++a) {
    double xa[dim];
    for (int d = 0; d < dim; ++d) xa[d] = P[dim * a + d];
    const double qa = qq[a];
    const double ha = variable ? hh[a] : h0_;
    const double inv_ha = 1.0 / ha, norm_a = kernel_norm<dim, Shape>(inv_ha);
    // Pressure forces, branch-free over the row (grad W = 0 beyond the support): a_a = -T_a / m_a.
    // The wall-contact terms are evaluated only for a particle that the density pass found within
    // r0 of a boundary particle (elsewhere they add exact zeros).
    double a0 = 0.0, a1 = 0.0, a2 = 0.0, phi = 0.0;
    auto pair_sum = [&](auto with_contact) {
#pragma omp simd reduction(+ : a0, a1, a2, phi)
      for (std::int64_t k = offset[a]; k < offset[a + 1]; ++k) {
        const std::int64_t b = index[k];
        double dd[dim], r2 = 0.0;
        for (int d = 0; d < dim; ++d) {
          dd[d] = xa[d] - P[dim * b + d];
          if constexpr (periodic) dd[d] = dd[d] > Lh[d] ? dd[d] - L[d] : (dd[d] < -Lh[d] ? dd[d] + L[d] : dd[d]);
          r2 += dd[d] * dd[d];
        }
        const double r = std::sqrt(r2);
        double c;
        if constexpr (!variable) {
          c = m[b] * (qa + qq[b]) * Shape::gradient_factor_q(r * inv_ha, inv_ha, norm_a);  // Eq. (24)
        } else {
          const double inv_hb = 1.0 / hh[b];
          c = m[b] * (qa * Shape::gradient_factor_q(r * inv_ha, inv_ha, norm_a) +
                      qq[b] * Shape::gradient_factor_q(r * inv_hb, inv_hb, kernel_norm<dim, Shape>(inv_hb)));  // Eq. (26)
        }
        if constexpr (decltype(with_contact)::value) {
          // Wall contact (boundary neighbours closer than r0 only): a_a += D (s^12 - s^4) / r^2 (x_a - x_b).
          const bool touching = b >= nf_signed && r2 < r0_sq;
          const double rs = std::max(r, 1e-3 * contact_range_), sr = contact_range_ / rs;
          const double s2 = sr * sr, s4 = s2 * s2, s12 = s4 * s4 * s4;
          c -= touching ? contact_strength_ * (s12 - s4) / (rs * rs) : 0.0;
          phi += touching ? s12 / 12.0 - s4 / 4.0 + 1.0 / 6.0 : 0.0;
        }
        a0 -= c * dd[0];
        a1 -= c * dd[1];
        if constexpr (dim == 3) a2 -= c * dd[dim - 1];
      }
    };
    if (variable || near_wall[a])
      pair_sum(std::true_type{});
    else
      pair_sum(std::false_type{});
    contact_energy += m[a] * contact_strength_ * phi;
    Point total;
    total[0] = a0;
    total[1] = a1;
    if constexpr (dim == 3) total[dim - 1] = a2;
    if constexpr (viscous) {
      // Eq. (33): -T_vis_a / m_a = (1 / rho_a) sum_b V_b [A_a g_a + A_b g_b] (x_a - x_b).
      const Point xp = x[a];
      const Mat Aa = stress_l_[a];
      const double r2a = 4.0 * ha * ha;
      Point av = Point::Zero();
      for (std::int64_t k = offset[a]; k < offset[a + 1]; ++k) {
        const std::int32_t b = index[k];
        Point dx = xp - x[b];
        if constexpr (periodic) box_.minimum_image(dx);
        const double r2 = dx.squaredNorm();
        const double hb = variable ? h[b] : h0_, r2b = 4.0 * hb * hb;
        if (r2 >= r2a && r2 >= r2b) continue;
        const double r = std::sqrt(r2);
        const double ga = r2 < r2a ? Shape::gradient_factor(r, inv_ha, norm_a) : 0.0;
        double gb = ga;
        if constexpr (variable) {
          const double inv_hb = 1.0 / hb;
          gb = r2 < r2b ? Shape::gradient_factor(r, inv_hb, kernel_norm<dim, Shape>(inv_hb)) : 0.0;
        }
        av += (m[b] / rho[b]) * ((ga * Aa + gb * stress_l_[b]) * dx);
      }
      av /= rho[a];
      total += av;
      power += m[a] * v[a].dot(av);
    }
    if (gravity_) total += g_;  // Eq. (10)
    if (damping) {
      total -= damping_ * v[a];
      damp_power += damping_ * m[a] * v[a].squaredNorm();
    }
    acc[a] = total;
    if (!std::isfinite(total.squaredNorm()) || !std::isfinite(rho[a])) bad = std::max<std::int64_t>(bad, a);
  }
  internal_energy_ += contact_energy;
  // Trapezoidal booking of the work done by the dissipative forces.
  const double rate = -power + damp_power;
  viscous_power_ = rate;
  damping_power_ = damp_power;
  bad_particle_ = bad;
}

template <int dim>
void FluidSolver<dim>::step(double dt)
{
  const std::size_t nf = n_fluid_;
  const double half = 0.5 * dt;
  double d2 = 0.0, s2 = 0.0;
#pragma omp parallel for schedule(static) reduction(max : d2, s2)
  for (std::size_t a = 0; a < nf; ++a) {
    v[a] += half * acc[a];  // Eq. (12), v^{n+1/2}
    x[a] += dt * v[a];      // Eq. (12), x^{n+1}
    d2 = std::max(d2, (x[a] - x_build_[a]).squaredNorm());
    // NaN-propagating: a non-finite drift must reach check_runaway.
    const double step2 = (dt * v[a]).squaredNorm();
    s2 = step2 > s2 || std::isnan(step2) ? step2 : s2;
  }
  max_disp2_ = d2;
  time_ += dt;
  ++step_count_;
  ++steps_since_reorder_;
  check_runaway(dt, s2);
  const double rate_old = viscous_power_;
  update_neighbour_list(false);
  (this->*compute_)();
  dissipated_ += half * (rate_old + viscous_power_);
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < nf; ++a) v[a] += half * acc[a];  // v^{n+1}
  check_finite();
}

template <int dim>
void FluidSolver<dim>::check_finite() const
{
  if (bad_particle_ < 0) return;
  const std::size_t a = static_cast<std::size_t>(bad_particle_);
  const char* what = !std::isfinite(rho[a]) ? "density" : "acceleration";
  throw InstabilityError(fmt::format("unstable at step {} (t = {:.6e} s): fluid particle {} has a non-finite {} "
                                     "(rho = {:.4e} kg/m^3, p = {:.4e} Pa) at x = ({})",
                                     step_count_, time_, id[a], what, rho[a], pressure[a],
                                     fmt::join(x[a].data(), x[a].data() + dim, ", ")));
}

template <int dim>
void FluidSolver<dim>::check_runaway(double dt, double max_step2) const
{
  // Eq. (13) keeps dt c0 <= alpha h and Eq. (35) assumes |v| <= M c0 with M ~ 0.1, so a drift of
  // one kernel support 2h in one step is a flow at 2 c0 / alpha or faster: the weakly compressible
  // model has broken down, and the neighbour search would next fail on the escaped particle.
  const double support = 2.0 * h0_;
  if (max_step2 <= support * support) return;
  std::size_t worst = 0;
  double worst2 = -1.0;
  for (std::size_t a = 0; a < n_fluid_; ++a) {
    const double s2 = (dt * v[a]).squaredNorm();
    if (!std::isfinite(s2) || !std::isfinite(x[a].squaredNorm())) {
      worst = a;
      worst2 = std::numeric_limits<double>::infinity();
      break;
    }
    if (s2 > worst2) worst2 = s2, worst = a;
  }
  const std::size_t a = worst;
  if (!std::isfinite(worst2))
    throw InstabilityError(fmt::format("unstable at step {} (t = {:.6e} s): fluid particle {} has a non-finite "
                                       "velocity or position (v = ({}), x = ({}))",
                                       step_count_, time_, id[a], fmt::join(v[a].data(), v[a].data() + dim, ", "),
                                       fmt::join(x[a].data(), x[a].data() + dim, ", ")));
  throw InstabilityError(fmt::format("unstable at step {} (t = {:.6e} s): fluid particle {} moved {:.3e} m in one step, "
                                     "more than the kernel support 2h = {:.3e} m (speed |v| = {:.3e} m/s against the "
                                     "sound speed c0 = {:.4g} m/s) at x = ({})",
                                     step_count_, time_, id[a], std::sqrt(worst2), support, v[a].norm(),
                                     eos_.sound_speed(), fmt::join(x[a].data(), x[a].data() + dim, ", ")));
}

template <int dim>
double FluidSolver<dim>::kinetic_energy() const
{
  double K = 0.0;
  for (std::size_t a = 0; a < n_fluid_; ++a) K += 0.5 * mass[a] * v[a].squaredNorm();
  return K;
}

template <int dim>
double FluidSolver<dim>::gravity_potential() const
{
  if (!gravity_) return 0.0;
  double P = 0.0;
  for (std::size_t a = 0; a < n_fluid_; ++a) P -= mass[a] * unwrapped(a).dot(g_);  // Eq. (6)
  return P;
}

template <int dim>
Eigen::Vector3d FluidSolver<dim>::momentum() const
{
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (std::size_t a = 0; a < n_fluid_; ++a) p.template head<dim>() += mass[a] * v[a];
  return p;
}

template <int dim>
double FluidSolver<dim>::max_speed() const
{
  double s = 0.0;
  for (std::size_t a = 0; a < n_fluid_; ++a) s = std::max(s, v[a].squaredNorm());
  return std::sqrt(s);
}

template <int dim>
typename FluidSolver<dim>::Point FluidSolver<dim>::internal_force_sum() const
{
  Point f = Point::Zero();
  const bool damping = damping_ > 0.0 && time_ < damping_until_;
  for (std::size_t a = 0; a < n_fluid_; ++a) {
    Point ai = acc[a];
    if (gravity_) ai -= g_;
    if (damping) ai += damping_ * v[a];
    f += mass[a] * ai;
  }
  return f;
}

template <int dim>
double FluidSolver<dim>::mean_neighbours() const
{
  const auto& rows = list_.rows();
  std::size_t count = 0;
  for (std::size_t a = 0; a < n_fluid_; ++a) {
    const double r2max = 4.0 * h[a] * h[a];
    for (std::int64_t k = rows.offset[a]; k < rows.offset[a + 1]; ++k) {
      Point dx = x[a] - x[rows.index[k]];
      box_.minimum_image(dx);
      if (dx.squaredNorm() < r2max) ++count;
    }
  }
  return n_fluid_ ? static_cast<double>(count) / n_fluid_ : 0.0;
}

template <int dim>
std::size_t FluidSolver<dim>::bytes_per_particle() const
{
  const std::size_t n = std::max<std::size_t>(1, x.size());
  auto cap = [](const auto& vec) { return vec.capacity() * sizeof(typename std::decay_t<decltype(vec)>::value_type); };
  const std::size_t state = cap(x) + cap(v) + cap(acc) + cap(mass) + cap(rho) + cap(pressure) + cap(h) + cap(id) +
                            cap(x_build_) + cap(shift_) + cap(q_) + cap(omega_) + cap(rho_h_) +
                            cap(stress_l_) + cap(grad_v_) + cap(wall_static_rho_) + cap(near_wall_);
  const std::size_t scratch = cap(scratch_point_) + cap(scratch_scalar_) + cap(scratch_id_) + cap(scratch_mat_);
  return (state + scratch + list_.bytes()) / n;
}

template class FluidSolver<2>;
template class FluidSolver<3>;

}  // namespace sphfem::sph::fluid
