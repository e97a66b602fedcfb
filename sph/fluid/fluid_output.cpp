#include "sph/fluid/fluid_output.h"

#include <cmath>

#include <fmt/format.h>

#include "io/atomic_file.h"
#include "io/solid_recorder.h"
#include "sph/fluid/fluid_analysis.h"

namespace sphfem::sph::fluid {

namespace {

std::vector<std::string> columns(const std::string& analysis)
{
  std::vector<std::string> c = {"time_s",           "kinetic_J",         "internal_J",
                                "gravity_potential_J", "dissipated_J",   "total_J",
                                "momentum_x_kg_m_s", "momentum_y_kg_m_s", "momentum_z_kg_m_s",
                                "max_speed_m_s",    "max_density_ratio", "particles_outside"};
  if (analysis == "dam_break") c.push_back("surge_front_m");
  if (analysis == "poiseuille") {
    c.push_back("centreline_velocity_m_s");
    c.push_back("centreline_velocity_exact_m_s");
    c.push_back("profile_error_rel");
  }
  if (analysis == "taylor_green") {
    c.push_back("amplitude_m_s");
    c.push_back("amplitude_exact_m_s");
  }
  if (analysis == "hydrostatic") {
    c.push_back("hydrostatic_error_rel");
    c.push_back("bottom_pressure_Pa");
  }
  return c;
}

}  // namespace

template <int dim>
FluidRecorder<dim>::FluidRecorder(const std::string& out_dir, const FluidSolver<dim>& solver)
    : s_(solver),
      dir_(out_dir + "/sph"),
      history_(out_dir + "/sph/history.csv", columns(solver.scene().fluid.analysis)),
      series_(out_dir + "/sph/frames", "sph"),
      analysis_(solver.scene().fluid.analysis)
{
  io::make_directories(dir_);
  const auto& f = solver.scene().fluid;
  if (solver.size() > solver.n_fluid()) supports_ = f.cylinder ? "the walls and the cylinder" : "the walls";
  if (f.damping_rate > 0.0 && f.damping_until > 0.0)
    supports_ += supports_.empty() ? "the settling damping" : " and the settling damping";
}

template <int dim>
Eigen::Vector3d FluidRecorder<dim>::support_reaction_impulse() const
{
  double M = 0.0;
  for (std::size_t a = 0; a < s_.n_fluid(); ++a) M += s_.mass[a];
  return io::support_reaction_impulse(s_.momentum(), p0_, M, s_.time(), s_.scene().gravity);
}

template <int dim>
std::string FluidRecorder<dim>::momentum_report() const
{
  return io::momentum_report(supports_, support_reaction_impulse(),
                             fmt::format("momentum drift {:.3e}", momentum_drift_));
}

template <int dim>
void FluidRecorder<dim>::record(bool frame)
{
  const auto& s = s_;
  const std::size_t nf = s.n_fluid();
  const Eigen::Vector3d p = s.momentum();
  const double K = s.kinetic_energy(), U = s.internal_energy(), G = s.gravity_potential(), D = s.dissipated_energy();
  const double E = K + U + G + D;
  const double rho0 = s.equation_of_state().rest_density();
  double ratio = 0.0, pscale = 0.0;
  for (std::size_t a = 0; a < nf; ++a) {
    ratio = std::max(ratio, s.rho[a] / rho0);
    pscale += s.mass[a] * s.v[a].norm();
  }
  const std::size_t outside = particles_outside<dim>(s);
  max_penetration_ = std::max(max_penetration_, max_wall_penetration<dim>(s));
  if (first_) {
    first_ = false;
    p0_ = p;
    p_scale_ = pscale > 0.0 ? pscale : 1.0;
    e0_ = E;
    g0_ = G;
    // Floor of the energy-error scale: fluid at rest without gravity has E = 0 exactly, and
    // round-off must not read as a 100 % departure. 1e-12 of M c0^2 (the fluid at the sound speed).
    double M = 0.0;
    for (std::size_t a = 0; a < nf; ++a) M += s.mass[a];
    const double c0 = s.equation_of_state().sound_speed();
    e_floor_ = 1e-12 * M * c0 * c0;
  }
  k_max_ = std::max(k_max_, K);
  g_dev_max_ = std::max(g_dev_max_, std::abs(G - g0_));
  max_dev_ = std::max(max_dev_, std::abs(E - e0_));
  energy_error_ = max_dev_ / std::max({std::abs(e0_), k_max_, g_dev_max_, e_floor_, 1e-300});
  momentum_drift_ = std::max(momentum_drift_, (p - p0_).norm() / p_scale_);
  last_energy_ = E;
  last_kinetic_ = K;
  max_density_ratio_ = std::max(max_density_ratio_, ratio);
  max_outside_ = std::max(max_outside_, outside);

  std::vector<double> row = {s.time(), K, U, G, D, E, p[0], p[1], p[2], s.max_speed(), ratio,
                             static_cast<double>(outside)};
  if (analysis_ == "dam_break") row.push_back(surge_front<dim>(s));
  if (analysis_ == "poiseuille") {
    const auto prof = poiseuille_profile<dim>(s);
    const auto& f = s.scene().fluid;
    const double L = f.domain_size[1];
    std::size_t mid = 0;
    for (std::size_t i = 0; i < prof.y.size(); ++i)
      if (std::abs(prof.y[i] - f.domain_origin[1] - 0.5 * L) < std::abs(prof.y[mid] - f.domain_origin[1] - 0.5 * L))
        mid = i;
    row.push_back(prof.value.empty() ? 0.0 : prof.value[mid]);
    row.push_back(prof.exact.empty() ? 0.0 : prof.exact[mid]);
    row.push_back(prof.max_error_rel);
  }
  if (analysis_ == "taylor_green") {
    const double a = taylor_green_amplitude<dim>(s);
    const auto& f = s.scene().fluid;
    times_.push_back(s.time());
    amplitudes_.push_back(a);
    row.push_back(a);
    row.push_back(f.amplitude *
                  std::exp(-taylor_green_decay_rate(f.viscosity / f.density, f.domain_size[0]) * s.time()));
  }
  if (analysis_ == "hydrostatic") {
    const auto prof = hydrostatic_profile<dim>(s);
    row.push_back(prof.max_error_rel);
    row.push_back(prof.value.empty() ? 0.0 : prof.value.front());
  }
  history_.add_row(row);

  if (!frame) return;
  if (!s.scene().output.vtu) {
    history_.flush();  // the last good history stays on disk even without frames
    return;
  }
  const std::size_t n = s.size();
  // Rows in id order.
  std::vector<std::size_t> by_id(n);
  for (std::size_t a = 0; a < n; ++a) by_id[static_cast<std::size_t>(s.id[a])] = a;
  io::Frame fr;
  fr.points.assign(3 * n, 0.0);
  fr.node_id.resize(n);
  io::PointField dens{"density", 1, std::vector<double>(n)};
  io::PointField pres{"pressure", 1, std::vector<double>(n)};
  io::PointField vel{"velocity", 3, std::vector<double>(3 * n, 0.0)};
  io::PointField kind{"kind", 1, std::vector<double>(n)};
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = by_id[i];
    for (int d = 0; d < dim; ++d) {
      fr.points[3 * i + d] = s.x[a][d];
      vel.values[3 * i + d] = s.v[a][d];
    }
    fr.node_id[i] = static_cast<std::int64_t>(i);
    dens.values[i] = s.rho[a];
    pres.values[i] = s.pressure[a];
    kind.values[i] = a < nf ? 0.0 : 1.0;
  }
  fr.fields = {std::move(dens), std::move(pres), std::move(vel), std::move(kind)};
  fr.cells = nullptr;
  series_.write(s.time(), fr);
  history_.flush();
}

template <int dim>
void FluidRecorder<dim>::snapshot()
{
  const auto& s = s_;
  const std::size_t nf = s.n_fluid();
  std::vector<std::size_t> by_id(nf);
  for (std::size_t a = 0; a < nf; ++a) by_id[static_cast<std::size_t>(s.id[a])] = a;
  std::string out = "id,x_m,y_m,z_m,speed_m_s,pressure_Pa\n";
  out.reserve(64 * nf);
  for (std::size_t i = 0; i < nf; ++i) {
    const std::size_t a = by_id[i];
    const double z = dim == 3 ? s.x[a][dim - 1] : 0.0;
    out += fmt::format("{},{:.6e},{:.6e},{:.6e},{:.4e},{:.4e}\n", i, s.x[a][0], s.x[a][1], z, s.v[a].norm(),
                       s.pressure[a]);
  }
  const std::string name = fmt::format("positions_{:02d}.csv", snapshots_.size());
  io::make_directories(dir_ + "/snapshots");
  io::write_text_atomic(dir_ + "/snapshots/" + name, out);
  snapshots_.push_back({{"time_s", s.time()}, {"file", "sph/snapshots/" + name}});
}

template <int dim>
nlohmann::json FluidRecorder<dim>::summary_fields() const
{
  const auto& s = s_;
  const auto& f = s.scene().fluid;
  nlohmann::json j;
  j["physics"] = "fluid";
  j["n_particles"] = s.size();
  j["n_nodes"] = s.size();
  j["n_fluid"] = s.n_fluid();
  j["n_boundary"] = s.size() - s.n_fluid();
  j["n_steps"] = s.steps_done();
  j["end_time_s"] = s.time();
  j["spacing_m"] = s.spacing();
  j["momentum_drift_rel"] = momentum_drift_;
  if (!supports_.empty()) {
    const Eigen::Vector3d J = support_reaction_impulse();
    j["support_reaction_impulse_N_s"] = {J[0], J[1], J[2]};
    j["supports"] = supports_;
  }
  j["energy_error_rel"] = energy_error_;
  j["initial_energy_J"] = e0_;
  j["final_energy_J"] = last_energy_;
  j["final_kinetic_J"] = last_kinetic_;
  j["dissipated_J"] = s.dissipated_energy();
  j["max_density_ratio"] = max_density_ratio_;
  j["max_particles_outside"] = max_outside_;
  j["max_wall_penetration_spacings"] = max_penetration_;
  j["frames"] = series_.size();
  nlohmann::json m;
  m["kind"] = analysis_;
  if (analysis_ == "dam_break") {
    m["column_width_m"] = f.block_size[0];
    m["column_height_m"] = f.block_size[1];
    m["column_origin_x_m"] = f.block_origin[0];
    m["tank_length_m"] = f.domain_size[0];
    m["gravity_m_s2"] = std::abs(s.scene().gravity[1]);
    m["final_surge_front_m"] = surge_front<dim>(s);
    m["snapshots"] = snapshots_;
    m["dimension"] = dim;
    if constexpr (dim == 3) {
      m["cylinder"] = f.cylinder;
      if (f.cylinder) {
        m["cylinder_centre_m"] = {f.cylinder_centre[0], f.cylinder_centre[2]};
        m["cylinder_radius_m"] = f.cylinder_radius;
      }
      m["tank_width_m"] = f.domain_size[2];
    }
  }
  if (analysis_ == "poiseuille") {
    const auto prof = poiseuille_profile<dim>(s);
    m["profile_error_max_rel"] = prof.max_error_rel;
    m["profile_error_rms_rel"] = prof.rms_error_rel;
    m["error_metric"] = "max over layers |v_x - v_exact| / (F L^2 / 8 nu) at end time";
    m["profile_y_m"] = prof.y;
    m["profile_vx_m_s"] = prof.value;
    m["profile_vx_exact_m_s"] = prof.exact;
  }
  if (analysis_ == "taylor_green") {
    const double nu = f.viscosity / f.density;
    const double exact = taylor_green_decay_rate(nu, f.domain_size[0]);
    const double rate = -log_slope(times_, amplitudes_);
    m["decay_rate_1_s"] = rate;
    m["decay_rate_exact_1_s"] = exact;
    m["decay_rate_error_rel"] = exact > 0 ? std::abs(rate - exact) / exact : 0.0;
    const double a_end = amplitudes_.empty() ? 0.0 : amplitudes_.back();
    const double a_exact = f.amplitude * std::exp(-exact * s.time());
    m["final_amplitude_error_rel"] = a_exact > 0 ? std::abs(a_end - a_exact) / a_exact : 0.0;
    m["error_metric"] = "|fitted decay rate of the mode amplitude - 2 nu k^2| / (2 nu k^2)";
  }
  if (analysis_ == "hydrostatic") {
    const auto prof = hydrostatic_profile<dim>(s);
    m["hydrostatic_error_max_rel"] = prof.max_error_rel;
    m["hydrostatic_error_rms_rel"] = prof.rms_error_rel;
    m["hydrostatic_error_global_max_rel"] = prof.max_error_global;
    m["error_metric"] = "max over layers at depth >= H/4 of |p - rho0 g (H - y)| / (rho0 g (H - y)); global: "
                        "max over layers deeper than 2h of |p - rho0 g (H - y)| / (rho0 g H)";
    m["profile_y_m"] = prof.y;
    m["profile_p_Pa"] = prof.value;
    m["profile_p_exact_Pa"] = prof.exact;
  }
  j["analysis"] = m;
  return j;
}

template class FluidRecorder<2>;
template class FluidRecorder<3>;

}  // namespace sphfem::sph::fluid
