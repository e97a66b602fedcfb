#include "sph/fluid/fluid_analysis.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sphfem::sph::fluid {

double poiseuille_velocity(double y, double t, double F, double nu, double L, int terms)
{
  double v = F / (2.0 * nu) * y * (L - y);
  for (int n = 0; n < terms; ++n) {
    const double m = 2.0 * n + 1.0;
    const double decay = std::exp(-m * m * M_PI * M_PI * nu * t / (L * L));
    if (decay < 1e-300) break;
    v -= 4.0 * F * L * L / (nu * M_PI * M_PI * M_PI * m * m * m) * std::sin(m * M_PI * y / L) * decay;
  }
  return v;
}

namespace {

/// Layers of width `dy` from y0; layer k holds y in [y0 + k dy, y0 + (k+1) dy).
template <int dim, class Value>
LayerProfile layers(const FluidSolver<dim>& s, double y0, int n_layers, double dy, Value value)
{
  LayerProfile p;
  std::vector<double> sy(n_layers, 0.0), sv(n_layers, 0.0);
  std::vector<int> c(n_layers, 0);
  for (std::size_t a = 0; a < s.n_fluid(); ++a) {
    const int k = static_cast<int>(std::floor((s.x[a][1] - y0) / dy));
    if (k < 0 || k >= n_layers) continue;
    sy[k] += s.x[a][1];
    sv[k] += value(a);
    ++c[k];
  }
  for (int k = 0; k < n_layers; ++k)
    if (c[k] > 0) {
      p.y.push_back(sy[k] / c[k]);
      p.value.push_back(sv[k] / c[k]);
      p.count.push_back(c[k]);
    }
  return p;
}

void finish_errors(LayerProfile& p, const std::vector<double>& scale, const std::vector<char>& use)
{
  double sum2 = 0.0;
  int used = 0;
  for (std::size_t i = 0; i < p.y.size(); ++i) {
    if (!use[i]) continue;
    const double e = std::abs(p.value[i] - p.exact[i]) / scale[i];
    p.max_error_rel = std::max(p.max_error_rel, e);
    sum2 += e * e;
    ++used;
  }
  p.rms_error_rel = used ? std::sqrt(sum2 / used) : 0.0;
}

}  // namespace

template <int dim>
LayerProfile poiseuille_profile(const FluidSolver<dim>& s)
{
  const auto& f = s.scene().fluid;
  const double y0 = f.domain_origin[1], L = f.domain_size[1];
  const double F = s.scene().gravity[0], nu = f.viscosity / f.density;
  const int n_layers = std::max(1, static_cast<int>(std::lround(L / s.spacing())));
  LayerProfile p = layers<dim>(s, y0, n_layers, L / n_layers, [&](std::size_t a) { return s.v[a][0]; });
  const double vmax = F * L * L / (8.0 * nu);
  for (double y : p.y) p.exact.push_back(poiseuille_velocity(y - y0, s.time(), F, nu, L));
  finish_errors(p, std::vector<double>(p.y.size(), vmax), std::vector<char>(p.y.size(), 1));
  return p;
}

template <int dim>
double taylor_green_amplitude(const FluidSolver<dim>& s)
{
  const auto& f = s.scene().fluid;
  const double k = 2.0 * M_PI / f.domain_size[0];
  double num = 0.0, den = 0.0;
  for (std::size_t a = 0; a < s.n_fluid(); ++a) {
    const double X = s.x[a][0] - f.domain_origin[0], Y = s.x[a][1] - f.domain_origin[1];
    const double px = std::sin(k * X) * std::cos(k * Y), py = -std::cos(k * X) * std::sin(k * Y);
    num += s.mass[a] * (s.v[a][0] * px + s.v[a][1] * py);
    den += s.mass[a] * (px * px + py * py);
  }
  return den > 0.0 ? num / den : 0.0;
}

double taylor_green_decay_rate(double nu, double L)
{
  const double k = 2.0 * M_PI / L;
  return 2.0 * nu * k * k;
}

template <int dim>
LayerProfile hydrostatic_profile(const FluidSolver<dim>& s)
{
  const auto& f = s.scene().fluid;
  const double y0 = f.domain_origin[1];
  const double H = f.block_origin[1] + f.block_size[1] - y0;
  const double rg = f.density * std::abs(s.scene().gravity[1]);
  const int n_layers = std::max(1, static_cast<int>(std::lround(H / s.spacing())));
  LayerProfile p = layers<dim>(s, y0, n_layers, H / n_layers, [&](std::size_t a) { return s.pressure[a]; });
  const int full = p.count.empty() ? 0 : *std::max_element(p.count.begin(), p.count.end());
  std::vector<double> scale;
  std::vector<char> use;
  for (std::size_t i = 0; i < p.y.size(); ++i) {
    const double depth = y0 + H - p.y[i];
    p.exact.push_back(rg * depth);
    scale.push_back(rg * std::max(depth, 1e-300));
    const bool full_layer = 2 * p.count[i] >= full;
    use.push_back(depth >= 0.25 * H && full_layer);
    if (depth > 2.0 * s.smoothing_length() && full_layer)
      p.max_error_global = std::max(p.max_error_global, std::abs(p.value[i] - p.exact[i]) / (rg * H));
  }
  finish_errors(p, scale, use);
  return p;
}

template <int dim>
double surge_front(const FluidSolver<dim>& s)
{
  double xf = -std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < s.n_fluid(); ++a) xf = std::max(xf, s.x[a][0]);
  return xf;
}

template <int dim>
double wall_penetration(const FluidSolver<dim>& s, std::size_t a)
{
  const auto& f = s.scene().fluid;
  double depth = -std::numeric_limits<double>::infinity();
  if (f.walls != "none")
    for (int d = 0; d < dim; ++d) {
      if (f.periodic[d]) continue;
      const double lo = f.domain_origin[d], hi = lo + f.domain_size[d];
      depth = std::max(depth, lo - s.x[a][d]);
      if (!(d == 1 && f.walls == "open_top")) depth = std::max(depth, s.x[a][d] - hi);
    }
  if constexpr (dim == 3) {
    if (f.cylinder) {
      const double ax = s.x[a][0] - f.cylinder_centre[0], az = s.x[a][2] - f.cylinder_centre[2];
      depth = std::max(depth, f.cylinder_radius - std::sqrt(ax * ax + az * az));
    }
  }
  return depth;
}

template <int dim>
std::size_t particles_outside(const FluidSolver<dim>& s)
{
  const double tolerance = 0.5 * s.spacing();
  std::size_t count = 0;
  for (std::size_t a = 0; a < s.n_fluid(); ++a)
    if (wall_penetration<dim>(s, a) > tolerance) ++count;
  return count;
}

template <int dim>
double max_wall_penetration(const FluidSolver<dim>& s)
{
  double depth = 0.0;
  for (std::size_t a = 0; a < s.n_fluid(); ++a) depth = std::max(depth, wall_penetration<dim>(s, a));
  return depth / s.spacing();
}

double log_slope(const std::vector<double>& t, const std::vector<double>& a)
{
  double st = 0, sl = 0, stt = 0, stl = 0;
  int n = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!(a[i] > 0.0)) continue;
    const double l = std::log(a[i]);
    st += t[i];
    sl += l;
    stt += t[i] * t[i];
    stl += t[i] * l;
    ++n;
  }
  if (n < 2) return 0.0;
  return (n * stl - st * sl) / (n * stt - st * st);
}

template LayerProfile poiseuille_profile<2>(const FluidSolver<2>&);
template LayerProfile poiseuille_profile<3>(const FluidSolver<3>&);
template double taylor_green_amplitude<2>(const FluidSolver<2>&);
template double taylor_green_amplitude<3>(const FluidSolver<3>&);
template LayerProfile hydrostatic_profile<2>(const FluidSolver<2>&);
template LayerProfile hydrostatic_profile<3>(const FluidSolver<3>&);
template double surge_front<2>(const FluidSolver<2>&);
template double surge_front<3>(const FluidSolver<3>&);
template std::size_t particles_outside<2>(const FluidSolver<2>&);
template std::size_t particles_outside<3>(const FluidSolver<3>&);
template double max_wall_penetration<2>(const FluidSolver<2>&);
template double max_wall_penetration<3>(const FluidSolver<3>&);
template double wall_penetration<2>(const FluidSolver<2>&, std::size_t);
template double wall_penetration<3>(const FluidSolver<3>&, std::size_t);

}  // namespace sphfem::sph::fluid
