#include "io/solid_recorder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "io/atomic_file.h"
#include "io/build_info.h"
#include "io/impact_face.h"

namespace sphfem::io {

namespace {

std::vector<std::string> history_columns(int dim, bool manufactured)
{
  std::vector<std::string> c = {"time_s",        "kinetic_J",        "strain_J",         "plastic_dissipation_J", "gravity_potential_J",
          "total_J",       "momentum_x_kg_m_s", "momentum_y_kg_m_s", "momentum_z_kg_m_s",     "angular_momentum_x_kg_m2_s",
          "angular_momentum_y_kg_m2_s", "angular_momentum_z_kg_m2_s", "tip_displacement_x_m", "tip_displacement_y_m",
          "tip_displacement_z_m", "contact_radius_m", "lift_m", "final_length_m", "impact_radius_m", "max_equivalent_plastic_strain"};
  if (manufactured)
    for (const char* k : {"mms_displacement_l2_m", "mms_displacement_max_m", "mms_stress_l2_Pa", "mms_stress_max_Pa",
                          "mms_displacement_scale_m", "mms_stress_scale_Pa"})
      c.push_back(k);
  return c;
}

template <int dim>
Eigen::Vector3d to3(const Eigen::Matrix<double, dim, 1>& p)
{
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  r.template head<dim>() = p;
  return r;
}

}  // namespace

template <int dim>
SolidRecorder<dim>::SolidRecorder(const std::string& out_dir, const std::string& solver, const Scene& scene,
                                  const NodeSet<dim>& nodes, const std::vector<double>& mass,
                                  const parallel::OutputPiece* piece)
    : scene_(scene),
      nodes_(nodes),
      piece_(piece && piece->size() > 1 ? piece : nullptr),
      writes_history_(!piece_ || piece_->rank() == 0),
      mass_(mass),
      dir_(out_dir + "/" + solver),
      tip_(tip_node<dim>(scene, nodes)),
      history_(out_dir + "/" + solver + "/history.csv", history_columns(dim, scene.manufactured.enabled)),
      series_(out_dir + "/" + solver + "/frames", solver)
{
  // Floor of the energy-error scale: a body at rest without load has E = 0 exactly, and round-off
  // must not read as a 100 % departure. 1e-12 of M c^2 (the body moving at the P-wave speed).
  double M = 0.0;
  for (double m : mass) M += m;
  total_mass_ = M;
  std::vector<std::string> supports;
  if (!scene.boundary.fixed.empty()) {
    std::string tags;
    for (NodeTag t : scene.boundary.fixed) tags += std::string(tags.empty() ? "" : ", ") + node_tag_name(t);
    supports.push_back("fixed nodes " + tags);
  }
  if (scene.boundary.wall) supports.push_back(fmt::format("the {} wall", scene.boundary.wall_contact));
  if (scene.manufactured.enabled) supports.push_back("the manufactured driven nodes and body force");
  for (const auto& s : supports) supports_ += (supports_.empty() ? "" : " and ") + s;
  const auto& mat = scene.material;
  e_floor_ = 1e-12 * M * (mat.bulk_modulus + 4.0 / 3.0 * mat.shear_modulus) / mat.density;
  if (piece_) {
    series_.set_pieces(piece_->rank(), piece_->size());  // the piece holds its cells
  } else {
    cells_flat_.reserve(nodes.cells.size() * NodeSet<dim>::nodes_per_cell);
    for (const auto& c : nodes.cells) cells_flat_.insert(cells_flat_.end(), c.begin(), c.end());
  }
  if (scene.geometry.shape == "box") {
    axis_x_ = scene.geometry.origin[0] + 0.5 * scene.geometry.size[0];
    axis_z_ = scene.geometry.origin[2] + 0.5 * scene.geometry.size[2];
  }
  if (scene.boundary.wall) {
    // The plane as the solvers read it (first dim components; the normal made unit).
    wall_ = true;
    for (int d = 0; d < dim; ++d) {
      wall_p_[d] = scene.boundary.wall_point[d];
      wall_n_[d] = scene.boundary.wall_normal[d];
    }
    if (wall_n_.norm() > 0.0) wall_n_.normalize();
  }
}

template <int dim>
void SolidRecorder<dim>::record(const SolidState<dim>& s, bool frame, bool last_frame)
{
  if (writes_history_) record_row(s);
  if (!frame) return;
  if (writes_history_) history_.flush();
  if (!scene_.output.vtu) return;
  if (const double vi = scene_.output.vtu_interval; vi > 0.0 && !last_frame) {
    // Output times are whole multiples of output.interval (both solvers); frames at multiples of vi.
    const double k = s.time / vi;
    if (std::abs(k - std::round(k)) > 1e-6) return;
  }
  // The frame's nodes: all, in id order, or (MPI) the piece's, increasing; k indexes the frame.
  const auto& x = *s.x;
  const auto& v = *s.v;
  const std::size_t n = piece_ ? piece_->nodes().size() : x.size();
  auto node = [&](std::size_t k) { return piece_ ? static_cast<std::size_t>(piece_->nodes()[k]) : k; };
  Frame f;
  f.points.resize(3 * n);
  f.node_id.resize(n);
  PointField disp{"displacement", 3, std::vector<double>(3 * n)};
  PointField vel{"velocity", 3, std::vector<double>(3 * n)};
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t a = node(k);
    const Eigen::Vector3d xa = to3<dim>(x[a]), ua = to3<dim>(x[a] - nodes_.X[a]), va = to3<dim>(v[a]);
    for (int d = 0; d < 3; ++d) {
      f.points[3 * k + d] = xa[d];
      disp.values[3 * k + d] = ua[d];
      vel.values[3 * k + d] = va[d];
    }
    f.node_id[k] = static_cast<std::int64_t>(a);
  }
  f.fields.push_back(std::move(disp));
  f.fields.push_back(std::move(vel));
  // A 3x3 tensor field (row-major per node) and a scalar of it.
  auto add_tensor = [&](const std::vector<materials::Mat3>& T, const char* name, const char* scalar_name,
                        auto scalar) {
    PointField t{name, 9, std::vector<double>(9 * n)};
    PointField sc{scalar_name, 1, std::vector<double>(n)};
    for (std::size_t k = 0; k < n; ++k) {
      const materials::Mat3& A = T[node(k)];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) t.values[9 * k + 3 * i + j] = A(i, j);
      sc.values[k] = scalar(A);
    }
    f.fields.push_back(std::move(t));
    f.fields.push_back(std::move(sc));
  };
  if (s.deformation_gradient)
    add_tensor(*s.deformation_gradient, "deformation_gradient", "det_F",
               [](const materials::Mat3& F) { return F.determinant(); });
  if (s.cauchy_stress)
    add_tensor(*s.cauchy_stress, "cauchy_stress", "von_mises_stress",
               [](const materials::Mat3& S) { return materials::von_mises(S); });
  if (s.equivalent_plastic_strain) {
    PointField eps{"equivalent_plastic_strain", 1, std::vector<double>(n)};
    for (std::size_t k = 0; k < n; ++k) eps.values[k] = (*s.equivalent_plastic_strain)[node(k)];
    f.fields.push_back(std::move(eps));
  }
  f.nodes_per_cell = NodeSet<dim>::nodes_per_cell;
  f.cells = piece_ ? &piece_->connectivity() : &cells_flat_;
  if (piece_) f.cell_id = &piece_->cell_ids();
  series_.write(s.time, f);
}

template <int dim>
void SolidRecorder<dim>::record_row(const SolidState<dim>& s)
{
  const auto& x = *s.x;
  const auto& v = *s.v;
  const std::size_t n = x.size();
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), L = Eigen::Vector3d::Zero();
  double K = 0.0, pscale = 0.0, Lscale = 0.0, grav = 0.0;
  const Eigen::Vector3d g(scene_.gravity.data());
  for (std::size_t a = 0; a < n; ++a) {
    const Eigen::Vector3d xa = to3<dim>(x[a]), va = to3<dim>(v[a]);
    p += mass_[a] * va;
    L += mass_[a] * xa.cross(va);
    K += 0.5 * mass_[a] * va.squaredNorm();
    pscale += mass_[a] * va.norm();
    Lscale += mass_[a] * xa.cross(va).norm();
    grav -= mass_[a] * xa.dot(g);  // Eq. (6)
  }
  const double E = K + s.strain_energy + s.plastic_dissipation + grav;
  if (first_) {
    first_ = false;
    p0_ = p;
    L0_ = L;
    p_scale_ = pscale > 0 ? pscale : 1.0;
    L_scale_ = Lscale > 0 ? Lscale : 1.0;
    e0_ = E;
    k0_ = K;
  }
  k_max_ = std::max(k_max_, K);
  p_last_ = p;
  momentum_drift_ = std::max(momentum_drift_, (p - p0_).norm() / p_scale_);
  angular_drift_ = std::max(angular_drift_, (L - L0_).norm() / L_scale_);
  max_abs_energy_dev_ = std::max(max_abs_energy_dev_, std::abs(E - e0_));
  const double e_scale = std::max({std::abs(e0_), k_max_, e_floor_, 1e-300});
  energy_error_ = max_abs_energy_dev_ / e_scale;
  last_energy_ = E;
  last_kinetic_ = K;
  last_step_ = s.step;
  last_time_ = s.time;

  // Taylor-bar metrics (header comment; the impact face in io/impact_face.h).
  double length = -std::numeric_limits<double>::infinity();
  ImpactFaceMetrics face;
  const double tol = contact_gap_tolerance(scene_.spacing);
  for (std::size_t a = 0; a < n; ++a) {
    length = std::max(length, x[a][1]);
    if (nodes_.has(a, NodeTag::base)) {
      const double dx = x[a][0] - axis_x_, dz = dim == 3 ? x[a][dim - 1] - axis_z_ : 0.0;
      const double r = std::hypot(dx, dz);
      if (wall_)
        face.add(r, (to3<dim>(x[a]) - wall_p_).dot(wall_n_), tol);
      else
        face.lip_radius = std::max(face.lip_radius, r);  // no wall: contact radius and lift stay 0
    }
  }
  const double radius = face.lip_radius;
  double eps_max = s.max_equivalent_plastic_strain;
  if (eps_max < 0.0) {
    eps_max = 0.0;
    if (s.equivalent_plastic_strain)
      for (double e : *s.equivalent_plastic_strain) eps_max = std::max(eps_max, e);
  }
  length_ = length;
  impact_radius_ = radius;
  contact_radius_ = face.contact_radius;
  lift_ = face.lift;
  max_eps_ = std::max(max_eps_, eps_max);
  dissipation_ = s.plastic_dissipation;

  const Eigen::Vector3d tip = to3<dim>(x[tip_] - nodes_.X[tip_]);
  std::vector<double> row = {s.time, K, s.strain_energy, s.plastic_dissipation, grav, E, p[0], p[1], p[2],
                             L[0], L[1], L[2], tip[0], tip[1], tip[2], face.contact_radius, face.lift, length, radius, eps_max};
  if (scene_.manufactured.enabled) {
    // A solver that passes no errors gets NaN columns (docs/outputs.md).
    const double nan = std::numeric_limits<double>::quiet_NaN();
    mms_errors_ = s.manufactured ? *s.manufactured : mms::Errors{s.time, nan, nan, nan, nan, nan, nan};
    const auto& e = mms_errors_;
    row.insert(row.end(), {e.displacement_l2, e.displacement_max, e.stress_l2, e.stress_max, e.displacement_scale,
                           e.stress_scale});
  }
  history_.add_row(row);
}

Eigen::Vector3d support_reaction_impulse(const Eigen::Vector3d& p, const Eigen::Vector3d& p0, double mass,
                                         double time, const std::array<double, 3>& gravity)
{
  return p - p0 - mass * time * Eigen::Vector3d(gravity.data());
}

std::string momentum_report(const std::string& supports, const Eigen::Vector3d& impulse,
                            const std::string& free_report)
{
  if (supports.empty()) return free_report;
  return fmt::format("support reaction impulse |p(t) - p(0) - M g t| = {:.3e} N s ({}; momentum is not conserved)",
                     impulse.norm(), supports);
}

template <int dim>
Eigen::Vector3d SolidRecorder<dim>::support_reaction_impulse() const
{
  return io::support_reaction_impulse(p_last_, p0_, total_mass_, last_time_, scene_.gravity);
}

template <int dim>
std::string SolidRecorder<dim>::momentum_report() const
{
  return io::momentum_report(
      supports_, support_reaction_impulse(),
      fmt::format("momentum drift {:.3e}, angular momentum drift {:.3e}", momentum_drift_, angular_drift_));
}

template <int dim>
void SolidRecorder<dim>::checkpoint(StateArchive& ar)
{
  history_.checkpoint(ar);
  series_.checkpoint(ar);
  ar.field("recorder.first", first_);
  ar.field("recorder.p0", p0_);
  ar.field("recorder.L0", L0_);
  ar.field("recorder.p_last", p_last_);
  double* scalars[] = {&p_scale_, &L_scale_, &e0_, &k_max_, &momentum_drift_, &angular_drift_, &energy_error_,
                       &last_energy_, &last_kinetic_, &max_abs_energy_dev_, &k0_, &length_, &impact_radius_,
                       &max_eps_, &dissipation_, &contact_radius_, &lift_, &last_time_};
  std::vector<double> values;
  for (double* d : scalars) values.push_back(*d);
  ar.field("recorder.scalars", values);
  if (values.size() != std::size(scalars)) throw CaseError("checkpoint: recorder.scalars has the wrong length");
  for (std::size_t i = 0; i < values.size(); ++i) *scalars[i] = values[i];
  ar.field("recorder.last_step", last_step_);
  ar.field("recorder.mms_errors", mms_errors_);
  if (!ar.saving()) flush();  // rank 0 of a partitioned run only
}

template <int dim>
nlohmann::json SolidRecorder<dim>::summary_fields() const
{
  nlohmann::json j;
  j["n_nodes"] = nodes_.size();
  j["n_steps"] = last_step_;
  j["end_time_s"] = last_time_;
  j["spacing_m"] = scene_.spacing;
  j["min_edge_m"] = nodes_.min_edge_length;
  j["momentum_drift_rel"] = momentum_drift_;
  j["angular_momentum_drift_rel"] = angular_drift_;
  if (supported()) {
    const Eigen::Vector3d J = support_reaction_impulse();
    j["support_reaction_impulse_N_s"] = {J[0], J[1], J[2]};
    j["supports"] = supports_;
  }
  j["energy_error_rel"] = energy_error_;
  j["initial_energy_J"] = e0_;
  j["final_energy_J"] = last_energy_;
  j["final_kinetic_J"] = last_kinetic_;
  j["tip_node"] = tip_;
  j["frames"] = series_.size();
  j["final_length_m"] = length_;
  j["impact_radius_m"] = impact_radius_;
  j["contact_radius_m"] = contact_radius_;
  j["lift_m"] = lift_;
  j["max_equivalent_plastic_strain"] = max_eps_;
  j["plastic_dissipation_J"] = dissipation_;
  j["energy_balance_error_rel"] =
      std::abs(last_energy_ - e0_) / (k0_ > 0.0 ? k0_ : std::max({std::abs(e0_), k_max_, 1e-300}));
  if (const auto& m = scene_.manufactured; m.enabled) {
    const auto& e = mms_errors_;
    std::vector<std::string> free;
    for (NodeTag t : m.free) free.push_back(node_tag_name(t));
    j["manufactured"] = {{"motion", m.motion},
                         {"amplitude", m.amplitude},
                         {"rotation_rad", m.rotation},
                         {"period_s", m.period},
                         {"free", free},
                         {"time_s", e.time},
                         {"displacement_l2_m", e.displacement_l2},
                         {"displacement_max_m", e.displacement_max},
                         {"stress_l2_Pa", e.stress_l2},
                         {"stress_max_Pa", e.stress_max},
                         {"displacement_scale_m", e.displacement_scale},
                         {"stress_scale_Pa", e.stress_scale}};
  }
  return j;
}

void update_summary(const std::string& out_dir, const std::string& solver, const nlohmann::json& entry)
{
  const std::string path = out_dir + "/summary.json";
  nlohmann::json s = read_json_or_empty(path);
  s[solver] = entry;
  // Every entry names the build that made it (io/build_info.h; `sphfem converge` reuses on it).
  if (!s[solver].contains("build")) s[solver]["build"] = build_info().to_json();
  write_json_atomic(path, s);
}

void write_resolved_case(const std::string& out_dir, const Scene& scene)
{
  std::ostringstream os;
  os << "# Resolved from " << scene.file << ": every key the run read, defaults included.\n";
  os << scene.resolved << "\n";
  write_text_atomic(out_dir + "/case.resolved.toml", os.str());
}

template class SolidRecorder<2>;
template class SolidRecorder<3>;

}  // namespace sphfem::io
