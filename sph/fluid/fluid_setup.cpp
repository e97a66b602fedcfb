#include "sph/fluid/fluid_setup.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <fmt/format.h>

#include "cases/case_reader.h"
#include "sph/kernels.h"

namespace sphfem::sph::fluid {

template <int dim>
double lattice_mass(double rest_density, const Eigen::Matrix<double, dim, 1>& spacing, double h, KernelType type)
{
  const Kernel<dim> k(type, h);
  std::array<int, dim> n;
  int total = 1;
  for (int d = 0; d < dim; ++d) {
    n[d] = static_cast<int>(std::ceil(k.support() / spacing[d])) + 1;
    total *= 2 * n[d] + 1;
  }
  double sum = 0.0;
  for (int c = 0; c < total; ++c) {
    int rest = c;
    double r2 = 0.0;
    for (int d = 0; d < dim; ++d) {
      const int i = rest % (2 * n[d] + 1) - n[d];
      rest /= 2 * n[d] + 1;
      r2 += (i * spacing[d]) * (i * spacing[d]);
    }
    sum += k.value(std::sqrt(r2));
  }
  return rest_density / sum;
}

namespace {

/// Masses of the cylinder's boundary particles such that those within one kernel support of the
/// fluid region have summation density rho0 when the tank is full (their neighbours: the other
/// boundary particles and the fluid lattice filling the domain outside the obstacle). The rings are
/// not a lattice, and uncorrected they would push the fluid away at rest (up to 20 % excess density at
/// R = 2.4 dx). The planar walls continue the fluid lattice and keep m (correcting their second layer,
/// whose support is cut by the wall thickness, was measured to spoil the hydrostatic profile).
/// A few Jacobi sweeps m_w <- m_w rho0 / rho_w over the ring particles [first_ring, end).
template <int dim>
void calibrate_boundary_masses(FluidSetup<dim>& out, const Scene& s, const Eigen::Matrix<double, dim, 1>& dx_dom,
                               KernelType type, double m, std::size_t first_ring)
{
  using Point = Eigen::Matrix<double, dim, 1>;
  const std::size_t nb = out.x.size() - out.n_fluid;
  if (nb == 0 || first_ring >= out.x.size()) return;
  const auto& f = s.fluid;
  const Kernel<dim> kernel(type, out.smoothing_length);
  // The full tank: the domain's interior lattice outside the cylinder, near the boundary only.
  std::array<int, dim> cells;
  for (int d = 0; d < dim; ++d) cells[d] = std::max(1, static_cast<int>(std::lround(f.domain_size[d] / dx_dom[d])));
  const double reach = kernel.support() + out.spacing;
  std::vector<Point> pts;
  std::array<int, dim> i{};
  for (;;) {
    Point p;
    double wall_dist = std::numeric_limits<double>::infinity();
    for (int d = 0; d < dim; ++d) {
      p[d] = f.domain_origin[d] + (i[d] + 0.5) * dx_dom[d];
      if (!f.periodic[d] && f.walls != "none") {
        wall_dist = std::min(wall_dist, p[d] - f.domain_origin[d]);
        if (!(d == 1 && f.walls == "open_top")) wall_dist = std::min(wall_dist, f.domain_origin[d] + f.domain_size[d] - p[d]);
      }
    }
    bool inside_obstacle = false;
    if constexpr (dim == 3) {
      if (f.cylinder) {
        const double rc = std::hypot(p[0] - f.cylinder_centre[0], p[2] - f.cylinder_centre[2]);
        inside_obstacle = rc < f.cylinder_radius;
        wall_dist = std::min(wall_dist, rc - f.cylinder_radius);
      }
    }
    if (!inside_obstacle && wall_dist < reach) pts.push_back(p);
    int d = 0;
    while (d < dim && ++i[d] >= cells[d]) i[d] = 0, ++d;
    if (d == dim) break;
  }
  const std::size_t nv = pts.size();
  pts.insert(pts.end(), out.x.begin() + out.n_fluid, out.x.end());
  std::vector<double> mass(pts.size(), m);
  PeriodicBox<dim> box = out.box;
  NeighbourList<dim> list;
  list.build(pts, kernel.support(), box, nv);  // boundary rows kept only next to the virtual fluid
  const auto& rows = list.rows();
  for (int sweep = 0; sweep < 6; ++sweep) {
    std::vector<double> next = mass;
#pragma omp parallel for schedule(static)
    for (std::size_t a = nv + (first_ring - out.n_fluid); a < pts.size(); ++a) {
      if (rows.row_size(a) == 0) continue;
      double rho = 0.0;
      for (auto k = rows.offset[a]; k < rows.offset[a + 1]; ++k) {
        Point dxv = pts[a] - pts[rows.index[k]];
        box.minimum_image(dxv);
        rho += mass[rows.index[k]] * kernel.value(dxv.norm());
      }
      next[a] = mass[a] * f.density / rho;
    }
    mass.swap(next);
  }
  for (std::size_t b = 0; b < nb; ++b) out.mass[out.n_fluid + b] = mass[nv + b];
}

}  // namespace

template <int dim>
FluidSetup<dim> build_fluid_setup(const Scene& s)
{
  using Point = Eigen::Matrix<double, dim, 1>;
  const auto& f = s.fluid;
  FluidSetup<dim> out;
  Point dom_lo, dom_size, blk_lo, blk_size, dx_blk, dx_dom;
  std::array<int, dim> n_blk, n_dom;
  for (int d = 0; d < dim; ++d) {
    dom_lo[d] = f.domain_origin[d];
    dom_size[d] = f.domain_size[d];
    blk_lo[d] = f.block_origin[d];
    blk_size[d] = f.block_size[d];
    n_blk[d] = std::max(1, static_cast<int>(std::lround(blk_size[d] / s.spacing)));
    n_dom[d] = std::max(1, static_cast<int>(std::lround(dom_size[d] / s.spacing)));
    dx_blk[d] = blk_size[d] / n_blk[d];
    dx_dom[d] = dom_size[d] / n_dom[d];
    out.box.periodic[d] = f.periodic[d];
    out.box.lower[d] = dom_lo[d];
    out.box.length[d] = dom_size[d];
  }
  out.spacing = dx_blk.mean();
  out.smoothing_length = s.sph.smoothing_ratio * out.spacing;
  out.wall_layers = static_cast<int>(std::ceil(2.0 * out.smoothing_length / out.spacing - 1e-9));
  const KernelType kernel = parse_kernel(s.sph.kernel);
  const double m = lattice_mass<dim>(f.density, dx_blk, out.smoothing_length, kernel);

  auto in_cylinder = [&](const Point& p) {
    if constexpr (dim == 3) {
      if (!f.cylinder) return false;
      const double ax = p[0] - f.cylinder_centre[0], az = p[2] - f.cylinder_centre[2];
      return ax * ax + az * az < f.cylinder_radius * f.cylinder_radius;
    }
    return false;
  };

  // Fluid block.
  {
    std::array<int, dim> i{};
    for (;;) {
      Point p;
      for (int d = 0; d < dim; ++d) p[d] = blk_lo[d] + (i[d] + 0.5) * dx_blk[d];
      if (!in_cylinder(p)) out.x.push_back(p);
      int d = 0;
      while (d < dim && ++i[d] >= n_blk[d]) i[d] = 0, ++d;
      if (d == dim) break;
    }
  }
  out.n_fluid = out.x.size();
  if (out.n_fluid == 0) throw CaseError(s.file + ": the fluid block holds no particle");

  // Wall slabs: lattice of the extended box outside the domain interior.
  if (f.walls != "none") {
    std::array<int, dim> lo_layers{}, hi_layers{};
    for (int d = 0; d < dim; ++d) {
      if (f.periodic[d]) continue;
      lo_layers[d] = out.wall_layers;
      hi_layers[d] = (f.walls == "open_top" && d == 1) ? 0 : out.wall_layers;
    }
    std::array<int, dim> i{}, count;
    for (int d = 0; d < dim; ++d) {
      count[d] = n_dom[d] + lo_layers[d] + hi_layers[d];
      i[d] = 0;
    }
    for (;;) {
      Point p;
      bool outside = false;
      for (int d = 0; d < dim; ++d) {
        const int k = i[d] - lo_layers[d];
        p[d] = dom_lo[d] + (k + 0.5) * dx_dom[d];
        outside = outside || k < 0 || k >= n_dom[d];
      }
      if (outside) {
        out.x.push_back(p);
        Point closest = p;
        for (int q = 0; q < dim; ++q) closest[q] = std::clamp(p[q], dom_lo[q], dom_lo[q] + dom_size[q]);
        const Point delta = closest - p;
        out.wall_distance.push_back(delta.norm());
        out.wall_normal.push_back(delta / delta.norm());
      }
      int d = 0;
      while (d < dim && ++i[d] >= count[d]) i[d] = 0, ++d;
      if (d == dim) break;
    }
  }

  // Rigid cylinder: rings of boundary particles inside its surface.
  const std::size_t first_ring = out.x.size();
  if constexpr (dim == 3) {
    if (f.cylinder) {
      const double R = f.cylinder_radius, ds = out.spacing;
      for (int k = 0; k < n_dom[1]; ++k) {
        const double y = dom_lo[1] + (k + 0.5) * dx_dom[1];
        for (int j = 0; j < out.wall_layers; ++j) {
          const double r = R - (j + 0.5) * ds;
          if (r < 0.25 * ds) {
            if (r > -0.25 * ds) {
              out.x.push_back(Point(f.cylinder_centre[0], y, f.cylinder_centre[2]));
              out.wall_normal.push_back(Point(1.0, 0.0, 0.0));
              out.wall_distance.push_back(R);
            }
            break;
          }
          const int nr = std::max(1, static_cast<int>(std::lround(2.0 * M_PI * r / ds)));
          const double phase = (k + j) % 2 == 0 ? 0.0 : M_PI / nr;  // stagger layers
          for (int q = 0; q < nr; ++q) {
            const double t = 2.0 * M_PI * q / nr + phase;
            out.x.push_back(Point(f.cylinder_centre[0] + r * std::cos(t), y, f.cylinder_centre[2] + r * std::sin(t)));
            out.wall_normal.push_back(Point(std::cos(t), 0.0, std::sin(t)));
            out.wall_distance.push_back(R - r);
          }
        }
      }
    }
  }
  const std::size_t n = out.x.size();
  out.mass.assign(n, m);
  calibrate_boundary_masses<dim>(out, s, dx_dom, kernel, m, first_ring);
  out.wall_normal.insert(out.wall_normal.begin(), out.n_fluid, Point::Zero());
  out.wall_distance.insert(out.wall_distance.begin(), out.n_fluid, 0.0);

  // Initial velocity (fluid only): uniform + Taylor-Green + seeded random field, then jitter.
  out.v.assign(n, Point::Zero());
  std::mt19937_64 rng(static_cast<std::uint64_t>(s.initial.seed) + 7919u);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double kx = 2.0 * M_PI / dom_size[0], ky = 2.0 * M_PI / dom_size[1 % dim];
  for (std::size_t a = 0; a < out.n_fluid; ++a) {
    for (int d = 0; d < dim; ++d) out.v[a][d] = s.initial.velocity[d];
    if (f.initial_field == "taylor_green") {
      const double X = out.x[a][0] - dom_lo[0], Y = out.x[a][1] - dom_lo[1];
      out.v[a][0] += f.amplitude * std::sin(kx * X) * std::cos(ky * Y);
      out.v[a][1] -= f.amplitude * std::cos(kx * X) * std::sin(ky * Y);
    }
    if (s.initial.random_velocity > 0.0)
      for (int d = 0; d < dim; ++d) out.v[a][d] += s.initial.random_velocity * u(rng);
  }
  if (s.initial.position_jitter > 0.0) {
    std::mt19937_64 jrng(static_cast<std::uint64_t>(s.initial.seed));
    for (std::size_t a = 0; a < out.n_fluid; ++a) {
      for (int d = 0; d < dim; ++d) out.x[a][d] += s.initial.position_jitter * dx_blk[d] * u(jrng);
      out.box.wrap(out.x[a]);
    }
  }
  return out;
}

template FluidSetup<2> build_fluid_setup<2>(const Scene&);
template FluidSetup<3> build_fluid_setup<3>(const Scene&);
template double lattice_mass<2>(double, const Eigen::Vector2d&, double, KernelType);
template double lattice_mass<3>(double, const Eigen::Vector3d&, double, KernelType);

}  // namespace sphfem::sph::fluid
