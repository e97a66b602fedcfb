// Definitions of ExplicitSolid<dim, Law> (explicit_solid.h has the method and the equations).
// Included only by explicit_solid_2d.cpp and explicit_solid_3d.cpp: Eigen + OpenMP, no deal.II.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include <fmt/format.h>
#include <omp.h>

#include "cases/initial_conditions.h"
#include "cases/run_loop.h"
#include "fem_reference/explicit_solid.h"
#include "fem_reference/rank_recorder.h"
#include "io/atomic_file.h"
#include "io/run_info.h"
#include "io/run_checkpoint.h"
#include "io/solid_recorder.h"

namespace sphfem::fem {

namespace detail {

using materials::Mat3;

/// Loops shorter than this run on one thread (tests and tiny meshes: the fork/join costs more).
constexpr std::size_t kParallelMin = 256;

/// x^(1/dim) for the F-bar factor (Jbar/J)^(1/dim).
template <int dim>
inline double dim_root(double x)
{
  if constexpr (dim == 2)
    return std::sqrt(x);
  else
    return materials::cube_root(x);
}

/// Per-Gauss-point output of cell_kernel (output and tests only; the step does not fill it).
template <int dim, int nq>
struct CellFields {
  using Mat = Eigen::Matrix<double, dim, dim>;
  Mat F[nq];     ///< compatible F_q
  Mat Fbar[nq];  ///< F the law sees
  Mat Peff[nq];  ///< first Piola-Kirchhoff stress of dPi = sum_q JxW Peff : dF
  Mat3 P3[nq];   ///< the law's 3x3 P at Fbar (plane strain: P33 included)
};

struct CellSums {
  double energy = 0.0, dissipation = 0.0;
  /// (c_e / l_e)^2 rho0 = max_q M_tau,q / l_e^2 [Pa/m^2]: the element's stable-step rate, l_e its
  /// current characteristic length (element_length_squared), M_tau the law's wave modulus
  /// (materials/wave_speed.h). The stable step is alpha sqrt(rho0 / max_e wave_rate).
  double wave_rate = 0.0;
  double length_squared = 0.0;  ///< l_e^2 of wave_rate [m^2] (io/step_limit.h)
  bool ok = true;
};

/// l_e^2 of an element in its current shape, the characteristic length of explicit FE codes for
/// solids (LS-DYNA Theory Manual, "Time step control", solid elements: l_e = v_e / A_e,max):
/// current volume over the largest face area in 3-D, area over the longest edge in 2-D. A face's
/// area is taken as half the norm of its diagonals' cross product (exact for a plane quadrilateral;
/// the projected area of a warped one). xe[i][a] = coordinate i of vertex a (lexicographic: bit 0
/// of a is x, bit 1 y, bit 2 z); v_e the current volume (area in 2-D).
template <int dim, int nv>
inline double element_length_squared(const double (&xe)[dim][nv], double v_e)
{
  double a_max2 = 0.0;  // the largest face area (3-D) or edge length (2-D), squared
  if constexpr (dim == 3) {
    for (int b = 0; b < 3; ++b) {
      const int b1 = 1 << ((b + 1) % 3), b2 = 1 << ((b + 2) % 3);
      for (int side = 0; side < 2; ++side) {
        const int v00 = side << b;
        double d1[3], d2[3];
        for (int i = 0; i < 3; ++i) {
          d1[i] = xe[i][v00 | b1 | b2] - xe[i][v00];
          d2[i] = xe[i][v00 | b2] - xe[i][v00 | b1];
        }
        const double cx = d1[1] * d2[2] - d1[2] * d2[1], cy = d1[2] * d2[0] - d1[0] * d2[2],
                     cz = d1[0] * d2[1] - d1[1] * d2[0];
        a_max2 = std::max(a_max2, 0.25 * (cx * cx + cy * cy + cz * cz));
      }
    }
  } else {
    const int edges[4][2] = {{0, 1}, {2, 3}, {0, 2}, {1, 3}};
    for (const auto& e : edges) {
      const double dx = xe[0][e[1]] - xe[0][e[0]], dy = xe[1][e[1]] - xe[1][e[0]];
      a_max2 = std::max(a_max2, dx * dx + dy * dy);
    }
  }
  return v_e * v_e / a_max2;
}

}  // namespace detail

/// One element, all its Gauss points at once (q innermost, SIMD): gather x_a, F_q, (F-bar), the
/// law at every point, Peff_q (explicit_solid.h), and the element's nodal forces
/// force[a * dim + i] = sum_q JxW_q (Peff_q grad_X N_a(X_q))_i. `old`/`updated` are the cell's nq
/// history slots (null for laws without history); `fields` is filled when non-null.
/// flatten: every call but the law's evaluate_lanes (one compiled copy per binary, noinline) is
/// inlined here (a call returning a point's response through memory once cost a third of the
/// element time in store-forwarding stalls).
template <int dim, class Law, bool mean_dilatation>
[[gnu::flatten]] inline detail::CellSums cell_kernel(const Q1Geometry<dim>& g, const Law& law, std::size_t c,
                                                     const Eigen::Matrix<double, dim, 1>* x,
                                                     const typename Law::History* old,
                                                     typename Law::History* updated, double* force,
                                                     detail::CellFields<dim, Q1Geometry<dim>::nq>* fields)
{
  constexpr int nv = Q1Geometry<dim>::nv, nq = Q1Geometry<dim>::nq;
  const std::int32_t* cn = g.cell_nodes.data() + c * nv;
  const double* G = g.cell_gradient_block(c);  // [k][a][q]
  const double* W = g.JxW.data() + c * nq;
  detail::CellSums sums;

  double xe[dim][nv];
  for (int a = 0; a < nv; ++a)
    for (int i = 0; i < dim; ++i) xe[i][a] = x[cn[a]][i];

  // F_q = sum_a x_a (x) grad_X N_a(X_q), all q at once.
  alignas(64) double F[dim][dim][nq];
  for (int i = 0; i < dim; ++i)
    for (int k = 0; k < dim; ++k) {
      alignas(64) double acc[nq] = {};
      for (int a = 0; a < nv; ++a) {
        const double xa = xe[i][a];
        const double* Gka = G + (k * nv + a) * nq;
#pragma omp simd
        for (int q = 0; q < nq; ++q) acc[q] += xa * Gka[q];
      }
      for (int q = 0; q < nq; ++q) F[i][k][q] = acc[q];
    }
  alignas(64) double J[nq];
#pragma omp simd
  for (int q = 0; q < nq; ++q) {
    if constexpr (dim == 2)
      J[q] = F[0][0][q] * F[1][1][q] - F[0][1][q] * F[1][0][q];
    else
      J[q] = F[0][0][q] * (F[1][1][q] * F[2][2][q] - F[1][2][q] * F[2][1][q]) -
             F[0][1][q] * (F[1][0][q] * F[2][2][q] - F[1][2][q] * F[2][0][q]) +
             F[0][2][q] * (F[1][0][q] * F[2][1][q] - F[1][1][q] * F[2][0][q]);
  }
  double v_e = 0.0;  // current element volume sum_q J_q JxW_q (exact for trilinear maps)
  for (int q = 0; q < nq; ++q) {
    v_e += W[q] * J[q];
    sums.ok = sums.ok && (J[q] > 0.0);
  }
  [[maybe_unused]] const double Jbar = v_e / g.cell_volume[c];

  // The law at every Gauss point: T_q = Peff_q (before the F-bar pressure correction).
  alignas(64) double T[dim][dim][nq];
  [[maybe_unused]] alignas(64) double p[nq];
  [[maybe_unused]] double p_sum = 0.0;
  // F-bar factors alpha_q = (Jbar / J_q)^(1/dim), in their own loop: one SIMD lane per Gauss
  // point (materials::cube_root vectorises), instead of 8 root iterations back to back.
  alignas(64) double alphas[nq];
#pragma omp simd
  for (int q = 0; q < nq; ++q) alphas[q] = mean_dilatation ? detail::dim_root<dim>(Jbar / J[q]) : 1.0;
  // All Gauss points through the law at once (evaluate_lanes: one SIMD lane each).
  alignas(64) double F3[3][3][nq], P3[3][3][nq], wave[nq], energy[nq], dissipation[nq] = {};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k)
#pragma omp simd
      for (int q = 0; q < nq; ++q)
        F3[i][k][q] = (i < dim && k < dim) ? alphas[q] * F[i < dim ? i : 0][k < dim ? k : 0][q] : (i == k ? 1.0 : 0.0);
  if constexpr (Law::has_history) {
    const typename Law::History* old_q[nq];
    typename Law::History* updated_q[nq];
    for (int q = 0; q < nq; ++q) {
      old_q[q] = old + q;
      updated_q[q] = updated + q;
    }
    law.template evaluate_lanes<nq>(F3, old_q, updated_q, P3, wave, energy, dissipation);
  } else {
    law.template evaluate_lanes<nq>(F3, P3, wave, energy);
  }
  alignas(64) double PdotF[nq] = {}, Psum[nq] = {};
  for (int i = 0; i < dim; ++i)
    for (int k = 0; k < dim; ++k)
#pragma omp simd
      for (int q = 0; q < nq; ++q) {
        T[i][k][q] = alphas[q] * P3[i][k][q];
        PdotF[q] += P3[i][k][q] * F3[i][k][q];
        Psum[q] += P3[i][k][q];
      }
  for (int q = 0; q < nq; ++q) {
    sums.energy += W[q] * energy[q];
    sums.dissipation += W[q] * dissipation[q];
    sums.wave_rate = std::max(sums.wave_rate, wave[q]);  // / l_e^2 below (the stable step)
    sums.ok = sums.ok && std::isfinite(energy[q]) && std::isfinite(Psum[q]);
    if constexpr (mean_dilatation) {
      p[q] = PdotF[q] * (1.0 / dim);  // Kirchhoff pressure tr(tau) / dim of the in-plane block
      p_sum += W[q] * p[q];
    }
  }
  if (fields)
    for (int q = 0; q < nq; ++q)
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) {
          if (i < dim && k < dim) {
            fields->F[q](i, k) = F[i][k][q];
            fields->Fbar[q](i, k) = F3[i][k][q];
          }
          fields->P3[q](i, k) = P3[i][k][q];
        }
  if constexpr (mean_dilatation) {
    // Peff_q = alpha Pbar + (pbar - p_q / J_q) cof F_q, cof F = J F^-T (explicit_solid.h).
    const double pbar = p_sum / v_e;
    alignas(64) double s[nq];
#pragma omp simd
    for (int q = 0; q < nq; ++q) s[q] = pbar - p[q] / J[q];
    if constexpr (dim == 2) {
#pragma omp simd
      for (int q = 0; q < nq; ++q) {
        T[0][0][q] += s[q] * F[1][1][q];
        T[0][1][q] -= s[q] * F[1][0][q];
        T[1][0][q] -= s[q] * F[0][1][q];
        T[1][1][q] += s[q] * F[0][0][q];
      }
    } else {
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) {
          const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, k1 = (k + 1) % 3, k2 = (k + 2) % 3;
#pragma omp simd
          for (int q = 0; q < nq; ++q)
            T[i][k][q] += s[q] * (F[i1][k1][q] * F[i2][k2][q] - F[i1][k2][q] * F[i2][k1][q]);
        }
    }
  }
  if (fields)
    for (int q = 0; q < nq; ++q)
      for (int i = 0; i < dim; ++i)
        for (int k = 0; k < dim; ++k) fields->Peff[q](i, k) = T[i][k][q];
  if (!force) return sums;
  sums.length_squared = detail::element_length_squared<dim, nv>(xe, v_e);
  sums.wave_rate /= sums.length_squared;  // the stable step (CellSums)

  // f_a = sum_q JxW_q Peff_q grad_X N_a(X_q)
  for (int i = 0; i < dim; ++i)
    for (int k = 0; k < dim; ++k)
#pragma omp simd
      for (int q = 0; q < nq; ++q) T[i][k][q] *= W[q];
  for (int a = 0; a < nv; ++a)
    for (int i = 0; i < dim; ++i) {
      alignas(64) double acc[nq] = {};
      for (int k = 0; k < dim; ++k) {
        const double* Gka = G + (k * nv + a) * nq;
#pragma omp simd
        for (int q = 0; q < nq; ++q) acc[q] += T[i][k][q] * Gka[q];
      }
      double f = 0.0;
      for (int q = 0; q < nq; ++q) f += acc[q];
      force[a * dim + i] = f;
    }
  return sums;
}

template <int dim, class Law>
ExplicitSolid<dim, Law>::ExplicitSolid(const Scene& scene, const NodeSet<dim>& nodes, Law law)
    : scene_(scene),
      nodes_(nodes),
      law_(std::move(law)),
      construction_start_(std::chrono::steady_clock::now()),
      geom_(build_q1_geometry<dim>(nodes)),
      volumetric_(parse_volumetric(scene.fem.volumetric))
{
  const std::size_t n = nodes.size();
  x = nodes.X;
  v = initial_velocity<dim>(scene, nodes);
  acc.assign(n, Point::Zero());
  f_int.assign(n, Point::Zero());
  mass.resize(n);
  for (std::size_t a = 0; a < n; ++a) mass[a] = scene.material.density * nodes.volume[a];  // row-sum lumping
  fixed = fixed_node_mask<dim>(scene, nodes);
  any_fixed_ = std::any_of(fixed.begin(), fixed.end(), [](char f) { return f != 0; });
  cell_force_.assign(geom_.n_cells * nv * dim, 0.0);
  cell_rate_.assign(geom_.n_cells, 0.0);
  cell_length_squared_.assign(geom_.n_cells, 0.0);
  if constexpr (Law::has_history) {
    history_.resize(geom_.n_cells * nq);
    history_new_.resize(geom_.n_cells * nq);
  }
  gravity_ = scene.gravity_active();
  for (int d = 0; d < dim; ++d) g_[d] = scene.gravity[d];
  if (scene.boundary.wall) {
    wall_ = true;
    for (int d = 0; d < dim; ++d) {
      wall_point_[d] = scene.boundary.wall_point[d];
      wall_normal_[d] = scene.boundary.wall_normal[d];
    }
    if (!(wall_normal_.norm() > 0.0)) throw std::invalid_argument("fem: the wall normal has no in-plane component");
    wall_normal_.normalize();
    if (scene.boundary.wall_contact == "bilateral") {  // explicit_solid.h: the base face held on the plane
      wall_held_.assign(n, 0);
      for (std::size_t i = 0; i < n; ++i) wall_held_[i] = nodes.has(i, NodeTag::base) ? 1 : 0;
    }
  }

  if (scene.manufactured.enabled) setup_manufactured();
  if (parallel::size() > 1) {  // banner, "MPI"
    if (mms_) throw CaseError(scene.file + ": [manufactured] runs on one MPI rank only");
    const parallel::Partition part = parallel::partition_node_set<dim>(nodes, parallel::size());
    dist_ = std::make_shared<const FemDistribution<dim>>(make_fem_distribution<dim>(nodes, part));
    // Each rank writes its owned cells' piece of every frame (parallel/output_piece.h).
    piece_ = parallel::make_output_piece<dim>(nodes, part, parallel::rank());
  }

  wave_speed_ = std::sqrt(law_.p_wave_modulus() / scene.material.density);
  courant_ = scene.time.courant > 0.0 ? scene.time.courant : kFemCourant;
  internal_forces(false);  // the stable step of the initial state (the run repeats it before the first step)
  dt_ = current_stable_dt();

  passes_ = {fmt::format("deformation_gradient+stress (Q1, {} Gauss points, {}; {})", nq,
                         volumetric_ == Volumetric::mean_dilatation ? "F-bar mean dilatation" : "full integration",
                         scene.material.model),
             "internal_force (element buffer -> node gather)"};
  if (gravity_) passes_.push_back("gravity (Eq. 10)");
  if (any_fixed_) passes_.push_back("fixed_nodes");
  if (wall_) passes_.push_back(wall_held_.empty() ? "rigid_wall" : "rigid_wall (bilateral on the base face)");
  if constexpr (Law::has_history) passes_.push_back("plastic_history_commit");
  if (mms_) {
    const auto& driven = mms_->driven();
    passes_.push_back(fmt::format("manufactured_drive (x = phi(X, t), v = dphi/dt on {} driven nodes)",
                                  std::count(driven.begin(), driven.end(), char(1))));
    passes_.push_back(fmt::format("manufactured_source (V_a b0{}, at t_n+1)",
                                  scene.manufactured.free.empty() ? "" : " + Q1 face load of t0 = P N on free faces"));
    passes_.push_back("manufactured_errors (outputs: free nodes, Peff at the Gauss points)");
  }
  passes_.push_back("leap_frog (Eq. 12)");
  construction_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - construction_start_).count();
}

template <int dim, class Law>
void ExplicitSolid<dim, Law>::setup_manufactured()
{
  if constexpr (dim != 3) {
    throw std::invalid_argument("fem: [manufactured] needs case.dimension = 3 (verification/manufactured.h is 3-D)");
  } else {
    // The driven faces carry the Dirichlet data; a fixed set or a wall would contradict phi.
    if (any_fixed_ || wall_)
      throw std::invalid_argument("fem: [manufactured] drives the prescribed faces itself: boundary.fixed must be "
                                  "empty and boundary.wall off");
    mms_ = std::make_shared<const mms::Source>(scene_, nodes_, 0.0);  // FE: the face nodes only
    const mms::Solution& sol = mms_->solution();
    for (std::size_t a = 0; a < x.size(); ++a) {
      x[a] = sol.position(nodes_.X[a], 0.0);  // = X (phi(X, 0) = X)
      v[a] = sol.velocity(nodes_.X[a], 0.0);
    }
    mms_points_ = quadrature_points();
  }
}

template <int dim, class Law>
std::vector<typename ExplicitSolid<dim, Law>::Point> ExplicitSolid<dim, Law>::quadrature_points() const
{
  std::vector<Point> X(geom_.n_cells * nq);
  for (std::size_t c = 0; c < geom_.n_cells; ++c)
    for (int q = 0; q < nq; ++q) X[c * nq + q] = geom_.quadrature_point(nodes_, c, q);
  return X;
}

template <int dim, class Law>
mms::Errors ExplicitSolid<dim, Law>::manufactured_errors(const QuadratureFields& fields) const
{
  if (!mms_) throw std::logic_error("fem: manufactured_errors() without [manufactured]");
  if constexpr (dim == 3) return mms_->errors(time_, x, mms_points_, geom_.JxW, fields.first_piola);
  return {};
}

template <int dim, class Law>
void ExplicitSolid<dim, Law>::add_manufactured_source(double t)
{
  if constexpr (dim == 3) {
    mms_->add_accelerations(t, mass, acc);
    const std::vector<char>& driven = mms_->driven();
    for (std::size_t i = 0; i < acc.size(); ++i)
      if (driven[i]) acc[i].setZero();
  }
}

template <int dim, class Law>
template <bool mean_dilatation>
double ExplicitSolid<dim, Law>::element_forces(bool commit)
{
  const std::size_t nc = geom_.n_cells;
  const Point* xc = x.data();
  const History* old = nullptr;
  History* updated = nullptr;
  if constexpr (Law::has_history) {
    old = history_.data();
    updated = history_new_.data();
  }
  double* cf = cell_force_.data();
  double* rate = cell_rate_.data();
  double* length2 = cell_length_squared_.data();
  double energy = 0.0, dissipation = 0.0, wave_rate = 0.0;
  std::int64_t bad = -1;
  // On MPI ranks: the owned and ghost cells; the sums and maxima over the owned ones (banner, "MPI").
  const std::int32_t* cells = dist_ ? dist_->cells.data() : nullptr;
  const char* owned = dist_ ? dist_->cell_owned.data() : nullptr;
  const std::size_t n_loop = dist_ ? dist_->cells.size() : nc;
#pragma omp parallel for schedule(static) reduction(+ : energy, dissipation) reduction(max : bad, wave_rate) if (n_loop > detail::kParallelMin)
  for (std::size_t k = 0; k < n_loop; ++k) {
    const std::size_t c = cells ? static_cast<std::size_t>(cells[k]) : k;
    const detail::CellSums r = cell_kernel<dim, Law, mean_dilatation>(
        geom_, law_, c, xc, old ? old + c * nq : nullptr, updated ? updated + c * nq : nullptr, cf + c * nv * dim,
        nullptr);
    rate[c] = r.wave_rate;  // for step_limit() (two stores per element)
    length2[c] = r.length_squared;
    if (owned && !owned[k]) continue;
    energy += r.energy;
    dissipation += r.dissipation;
    wave_rate = std::max(wave_rate, r.wave_rate);
    if (!r.ok) bad = std::max<std::int64_t>(bad, static_cast<std::int64_t>(c));
  }
  if (dist_) {  // one max-reduction a step (exact in any order); the energy sums wait for outputs
    // The stop signal rides along, so every rank stops after the same step (run(): agreed_signal_).
    double m[3] = {static_cast<double>(bad), wave_rate, signal_source_ ? static_cast<double>(*signal_source_) : 0.0};
    max_in_place(m, 3);
    bad = static_cast<std::int64_t>(m[0]);
    wave_rate = m[1];
    if (m[2] != 0.0) agreed_signal_ = static_cast<std::sig_atomic_t>(m[2]);
  }
  bad_element_ = bad;
  wave_rate_max_ = wave_rate;
  if constexpr (Law::has_history)
    if (commit) {
      std::swap(history_, history_new_);
      plastic_dissipation_ += dissipation;
    }
  return energy;
}

template <int dim, class Law>
double ExplicitSolid<dim, Law>::internal_forces(bool commit)
{
  strain_energy_ = volumetric_ == Volumetric::mean_dilatation ? element_forces<true>(commit)
                                                              : element_forces<false>(commit);
  const std::size_t n = x.size();
  const double* cf = cell_force_.data();
  const std::int64_t* offset = geom_.node_offset.data();
  const std::int32_t* slot = geom_.node_slots.data();
  const std::int32_t* own = dist_ ? dist_->owned_nodes.data() : nullptr;  // MPI: the owned nodes
  const std::size_t n_loop = dist_ ? dist_->owned_nodes.size() : n;
#pragma omp parallel for schedule(static) if (n_loop > detail::kParallelMin)
  for (std::size_t j = 0; j < n_loop; ++j) {
    const std::size_t i = own ? static_cast<std::size_t>(own[j]) : j;
    Point f = Point::Zero();
    for (std::int64_t k = offset[i]; k < offset[i + 1]; ++k)
      for (int d = 0; d < dim; ++d) f[d] += cf[static_cast<std::size_t>(slot[k]) * dim + d];
    f_int[i] = f;
  }
  return strain_energy_;
}

template <int dim, class Law>
void ExplicitSolid<dim, Law>::accelerations()
{
  const std::size_t n = x.size();
  const bool grav = gravity_, any_fixed = any_fixed_;
#pragma omp parallel for schedule(static) if (n > detail::kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    acc[i] = -f_int[i] / mass[i];          // Eq. (9)
    if (grav) acc[i] += g_;                // Eq. (10)
    if (any_fixed && fixed[i]) acc[i].setZero();
  }
  if (mms_) add_manufactured_source(time_);
}

template <int dim, class Law>
void ExplicitSolid<dim, Law>::step_to(double t_new, double dt)
{
  // Three passes (two node loops around the element loop), so a step costs three fork/joins: the
  // node passes fuse kick + drift + wall, and force gather + accelerations + kick. A manufactured
  // solution adds the drive after the drift and its source before a separate last kick.
  const std::size_t n = x.size();
  const double half = 0.5 * dt;
  const bool wall = wall_, grav = gravity_, any_fixed = any_fixed_;
  const Point p = wall_point_, nrm = wall_normal_;
  const char* held = wall_held_.empty() ? nullptr : wall_held_.data();
  long projected = 0;
  const std::int32_t* own = dist_ ? dist_->owned_nodes.data() : nullptr;  // MPI: the owned nodes
  const std::size_t n_loop = dist_ ? dist_->owned_nodes.size() : n;
#pragma omp parallel for schedule(static) reduction(+ : projected) if (n_loop > detail::kParallelMin)
  for (std::size_t j = 0; j < n_loop; ++j) {
    const std::size_t i = own ? static_cast<std::size_t>(own[j]) : j;
    v[i] += half * acc[i];  // Eq. (12), v^{n+1/2}
    x[i] += dt * v[i];      // Eq. (12), x^{n+1}
    if (!wall) continue;
    // Rigid frictionless wall (explicit_solid.h; the algorithm of sph/rigid_wall.h).
    const double gap = (x[i] - p).dot(nrm);
    if (held && held[i]) {  // bilateral: on the plane whatever the sign of the gap, sliding free
      x[i] -= gap * nrm;
      v[i] -= v[i].dot(nrm) * nrm;
      ++projected;
      continue;
    }
    if (gap >= 0.0) continue;
    x[i] -= gap * nrm;
    const double g1 = (x[i] - p).dot(nrm);  // oblique plane: keep a rounding-size gap on the body side
    if (g1 < 0.0) x[i] -= 2.0 * g1 * nrm;
    const double vn = v[i].dot(nrm);
    if (vn < 0.0) v[i] -= vn * nrm;
    ++projected;
  }
  wall_projections_ += projected;  // this rank's (reduced for the summary)
  if (dist_) dist_->update_ghosts(x.front().data());  // x^{n+1} of the ghost nodes (fem_mpi.h)
  if constexpr (dim == 3)
    if (mms_) mms_->drive(t_new, x, v);  // x^{n+1} = phi(X, t_{n+1}), v = dphi/dt on the driven nodes
  const bool last_kick = !mms_;

  strain_energy_ = volumetric_ == Volumetric::mean_dilatation ? element_forces<true>(true)
                                                              : element_forces<false>(true);

  const double* cf = cell_force_.data();
  const std::int64_t* offset = geom_.node_offset.data();
  const std::int32_t* slot = geom_.node_slots.data();
#pragma omp parallel for schedule(static) if (n_loop > detail::kParallelMin)
  for (std::size_t j = 0; j < n_loop; ++j) {
    const std::size_t i = own ? static_cast<std::size_t>(own[j]) : j;
    Point f = Point::Zero();
    for (std::int64_t k = offset[i]; k < offset[i + 1]; ++k)
      for (int d = 0; d < dim; ++d) f[d] += cf[static_cast<std::size_t>(slot[k]) * dim + d];
    f_int[i] = f;
    acc[i] = -f / mass[i];  // Eq. (9)
    if (grav) acc[i] += g_;  // Eq. (10)
    if (any_fixed && fixed[i]) acc[i].setZero();
    if (last_kick) v[i] += half * acc[i];  // v^{n+1}, for the diagnostics
  }
  time_ = t_new;
  if (last_kick) return;
  add_manufactured_source(t_new);  // at x^{n+1}, t_{n+1}
#pragma omp parallel for schedule(static) if (n > detail::kParallelMin)
  for (std::size_t i = 0; i < n; ++i) v[i] += half * acc[i];
}

template <int dim, class Law>
QuadratureFields ExplicitSolid<dim, Law>::quadrature_fields() const
{
  const std::size_t nc = geom_.n_cells;
  QuadratureFields out;
  out.deformation_gradient.resize(nc * nq);
  out.first_piola.resize(nc * nq);
  out.cauchy_stress.resize(nc * nq);
  if constexpr (Law::has_history) out.equivalent_plastic_strain.resize(nc * nq);
  const bool md = volumetric_ == Volumetric::mean_dilatation;
  // On MPI ranks: the owned and ghost cells, those around the owned nodes (the others are left
  // unset: only the owned nodes' projections are gathered for output).
  const std::int32_t* cells = dist_ ? dist_->cells.data() : nullptr;
  const std::size_t n_loop = dist_ ? dist_->cells.size() : nc;
#pragma omp parallel for schedule(static) if (n_loop > detail::kParallelMin)
  for (std::size_t j = 0; j < n_loop; ++j) {
    const std::size_t c = cells ? static_cast<std::size_t>(cells[j]) : j;
    detail::CellFields<dim, nq> s;
    // Re-evaluation from the committed history reproduces the committed stress (as the SPH side).
    History tmp[nq];
    const History* old = nullptr;
    History* updated = nullptr;
    if constexpr (Law::has_history) {
      old = history_.data() + c * nq;
      updated = tmp;
    }
    if (md)
      cell_kernel<dim, Law, true>(geom_, law_, c, x.data(), old, updated, nullptr, &s);
    else
      cell_kernel<dim, Law, false>(geom_, law_, c, x.data(), old, updated, nullptr, &s);
    for (int q = 0; q < nq; ++q) {
      const std::size_t k = c * nq + q;
      out.deformation_gradient[k] = materials::embed_plane_strain<dim>(s.Fbar[q]);
      materials::Mat3 P3 = s.P3[q];  // out-of-plane P33 from the law (plane strain)
      P3.template topLeftCorner<dim, dim>() = s.Peff[q];
      out.first_piola[k] = P3;
      out.cauchy_stress[k] = materials::cauchy_from_piola(P3, materials::embed_plane_strain<dim>(s.F[q]));
      if constexpr (Law::has_history) out.equivalent_plastic_strain[k] = history_[k].equivalent_plastic_strain;
    }
  }
  return out;
}

template <int dim, class Law>
template <class T>
std::vector<T> ExplicitSolid<dim, Law>::patch_average(const std::vector<T>& f, const T& zero) const
{
  const std::size_t n = geom_.n_nodes;
  std::vector<T> out(n);
#pragma omp parallel for schedule(static) if (n > detail::kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    T s = zero;
    for (std::int64_t k = geom_.node_offset[i]; k < geom_.node_offset[i + 1]; ++k) {
      const std::size_t c = static_cast<std::size_t>(geom_.node_slots[k]) / nv;
      for (int q = 0; q < nq; ++q) s += geom_.JxW[c * nq + q] * f[c * nq + q];
    }
    out[i] = s / geom_.node_patch_volume[i];
  }
  return out;
}

template <int dim, class Law>
std::vector<materials::Mat3> ExplicitSolid<dim, Law>::project_to_nodes(
    const std::vector<materials::Mat3>& f) const
{
  return patch_average(f, materials::Mat3::Zero().eval());
}

template <int dim, class Law>
std::vector<double> ExplicitSolid<dim, Law>::project_to_nodes(const std::vector<double>& f) const
{
  return patch_average(f, 0.0);
}

template <int dim, class Law>
io::StepLimit ExplicitSolid<dim, Law>::step_limit() const
{
  // The argmax of element_forces' reduction over the cells it counts (the owned ones under MPI),
  // from the rates and lengths the last force pass stored.
  const double rho0 = scene_.material.density;
  io::StepLimit best;
  auto consider = [&](std::size_t c) {
    io::StepLimit s;
    s.rate = cell_rate_[c];
    s.index = static_cast<long>(c);
    for (int a = 0; a < nv; ++a)
      for (int d = 0; d < dim; ++d) s.X[d] += nodes_.X[geom_.cell_nodes[c * nv + a]][d] / nv;
    s.length = std::sqrt(cell_length_squared_[c]);
    s.wave_speed = std::sqrt(s.rate * cell_length_squared_[c] / rho0);
    s.stable_dt = courant_ * std::sqrt(rho0 / s.rate);  // current_stable_dt's rule
    best.consider(s);
  };
  if (dist_) {
    for (std::size_t k = 0; k < dist_->cells.size(); ++k)
      if (dist_->cell_owned[k]) consider(static_cast<std::size_t>(dist_->cells[k]));
  } else {
    for (std::size_t c = 0; c < geom_.n_cells; ++c) consider(c);
  }
  return io::select_global(best);
}

template <int dim, class Law>
double ExplicitSolid<dim, Law>::current_stable_dt() const
{
  if (scene_.time.step > 0.0) return scene_.time.step;  // a fixed step (stability studies)
  // alpha min_e l_e / c_e over the elements of the last force pass (the state x^n the next step
  // starts from; explicit_solid.h, "Time"). Non-finite: check_state reports it; keep dt finite.
  const double dt = courant_ * std::sqrt(scene_.material.density / wave_rate_max_);
  return std::isfinite(dt) && dt > 0.0 ? dt : dt_;
}

template <int dim, class Law>
void ExplicitSolid<dim, Law>::check_state(long step, double time) const
{
  if (bad_element_ < 0) return;
  const std::size_t c = static_cast<std::size_t>(bad_element_);
  double J_min = std::numeric_limits<double>::infinity();
  Point centroid = Point::Zero();
  for (int a = 0; a < nv; ++a) centroid += nodes_.X[geom_.cell_nodes[c * nv + a]] / nv;
  for (int q = 0; q < nq; ++q) {
    Mat F = Mat::Zero();
    for (int a = 0; a < nv; ++a)
      for (int i = 0; i < dim; ++i)
        for (int k = 0; k < dim; ++k)
          F(i, k) += x[geom_.cell_nodes[c * nv + a]][i] * geom_.gradient(c, q, a, k);
    const double J = F.determinant();
    J_min = std::isnan(J) ? J : std::min(J_min, J);
  }
  const char* what = !std::isfinite(J_min) ? "a non-finite F" : (J_min <= 0.0 ? "det F <= 0" : "a non-finite stress");
  throw InstabilityError(fmt::format("unstable at step {} (t = {:.6e} s): element {} has {} (min det F_q = {:.3e}) "
                                     "at reference centroid X = ({})",
                                     step, time, c, what, J_min,
                                     fmt::join(centroid.data(), centroid.data() + dim, ", ")));
}

template <int dim, class Law>
nlohmann::json ExplicitSolid<dim, Law>::run(const RunOptions& options)
{
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  const std::size_t n = x.size(), nc = geom_.n_cells;
  RunOptions opt = dist_ ? distributed_options(options) : options;
  if (dist_) {  // the run loop reads the signal every rank agreed on (element_forces)
    signal_source_ = options.interrupt;
    opt.interrupt = &agreed_signal_;
  }
  io::make_directories(opt.out_dir);
  RankRecorder<dim> rec(dist_ != nullptr, opt.out_dir, "fem", scene_, nodes_, mass, piece_.get());  // rank_recorder.h

  // The SPH side's schedule (cases/run_loop.h): outputs land on whole steps.
  auto sched = StepSchedule::make(dt_, scene_.output.interval, scene_.time.end, opt.max_steps);
  sched.energy_check = !mms_;  // the manufactured source does work on the body
  const char* vol_name = volumetric_ == Volumetric::mean_dilatation ? "mean_dilatation" : "full";

  if (!opt.quiet) {
    fmt::print("fem: {} nodes, {} Q1 elements ({} Gauss points, {}), deal.II {}, first dt = {:.4e} s (dt = alpha "
               "min_e l_e / c_e every step, alpha = {}, c = {:.4g} m/s at F = I), about {} steps at the first dt, {} "
               "threads\n",
               n, nc, nq, vol_name, dealii_version(), sched.dt, courant_, wave_speed_, sched.n_steps,
               omp_get_max_threads());
    fmt::print("fem: passes: {}\n", fmt::join(passes_, " -> "));
  }

  if (mms_ && !opt.quiet)
    fmt::print("fem: manufactured solution \"{}\": {} of {} nodes driven, energy blow-up check off (the source does "
               "work on the body)\n",
               scene_.manufactured.motion, std::count(mms_->driven().begin(), mms_->driven().end(), char(1)), n);

  // State: initial, or restored from the checkpoint (--restart, io/run_checkpoint.h).
  // Under MPI every rank restores the whole state (rank 0 its recorder); a checkpoint is gathered on
  // every rank and written by rank 0 (explicit_solid_checkpoint.h).
  const io::RunCheckpoints checkpoints(
      opt, scene_, "fem", sched, io::solver_and_recorder(*this, rec),
      [&] {
        internal_forces(false);
        check_state(0, 0.0);
        accelerations();
      },
      dist_ ? io::CheckpointRanks{parallel::rank(), parallel::size(), [this] { gather_checkpoint_state(); }}
            : io::CheckpointRanks{});
  mms::Errors mms_errors;
  auto write = [&](long step, double t, bool last_frame) {
    // On MPI ranks the energies are this rank's owned cells' (summed here, in rank order: rounding only).
    auto s = io::SolidState<dim>::at(step, t, x, v, dist_ ? parallel::sum(strain_energy_) : strain_energy_,
                                     dist_ ? parallel::sum(plastic_dissipation_) : plastic_dissipation_);
    const QuadratureFields qf = quadrature_fields();
    if (mms_) {
      mms_errors = manufactured_errors(qf);
      s.manufactured = &mms_errors;
    }
    auto F_nodes = project_to_nodes(qf.deformation_gradient);
    auto sigma_nodes = project_to_nodes(qf.cauchy_stress);
    std::vector<double> eps_nodes;
    s.deformation_gradient = &F_nodes;
    s.cauchy_stress = &sigma_nodes;
    if constexpr (Law::has_history) {
      eps_nodes = project_to_nodes(qf.equivalent_plastic_strain);
      s.equivalent_plastic_strain = &eps_nodes;
      // The maximum over the Gauss points, not over the (averaged) nodal values.
      s.max_equivalent_plastic_strain =
          *std::max_element(qf.equivalent_plastic_strain.begin(), qf.equivalent_plastic_strain.end());
    }
    if (dist_) {  // collective (rank_recorder.h): every rank writes its frame piece, rank 0 the row
      // The piece's vertices owned elsewhere from their owners (the owned nodes' projections and
      // x, v are current here); x and v of every node to rank 0 for the row's node-order sums.
      // A non-owned node's x and v are read nowhere in the step but at ghost nodes, whose x is the
      // owner's (update_ghosts), so filling them changes nothing.
      piece_->fill(F_nodes.data());
      piece_->fill(sigma_nodes.data());
      piece_->fill(x.data());
      piece_->fill(v.data());
      if constexpr (Law::has_history) {
        piece_->fill(eps_nodes.data());
        s.max_equivalent_plastic_strain = parallel::max(s.max_equivalent_plastic_strain);
      }
      const auto gx = gather_nodal(*dist_, x), gv = gather_nodal(*dist_, v);
      if (rec.writes()) s.x = &gx, s.v = &gv;
      rec.record(s, true, last_frame);
      return;
    }
    rec.record(s, true, last_frame);
  };
  const auto t_setup = clock::now();
  if (!opt.restart) write(0, 0.0, false);

  const LoopResult loop =
      run_solid_steps(*this, sched, rec, opt, scene_.output.progress_every, write, "fem", "element-step", nc, checkpoints.hooks());
  rec.flush();
  const io::StepLimit limit = step_limit();  // collective under MPI
  // Set-up includes the constructor's deal.II mesh and geometry factors.
  const double wall = construction_s_ + std::chrono::duration<double>(clock::now() - t_start).count();
  nlohmann::json j = rec.summary_fields();
  j["solver"] = "fem";
  add_loop_fields(j, loop, wall, construction_s_ + std::chrono::duration<double>(t_setup - t_start).count());
  j["n_elements"] = nc;
  j["element"] = fmt::format("Q1 FESystem(FE_Q(1), {}), {}-point Gauss", dim, nq);
  j["volumetric"] = vol_name;
  j["courant"] = courant_;
  if (limit.index >= 0)  // where the step of the final state is set (io/step_limit.h, docs/outputs.md)
    j["step_limit"] = {{"cell", limit.index},
                       {"reference_centroid_m", std::vector<double>(limit.X.begin(), limit.X.begin() + dim)},
                       {"length_m", limit.length},
                       {"wave_speed_m_s", limit.wave_speed},
                       {"stable_dt_s", limit.stable_dt}};
  j["ns_per_element_step"] = loop.ns_per(nc);
  j["ns_per_node_step"] = loop.ns_per(n);
  // CPU time of all threads per element-step: ns_per_element_step x threads on an idle machine,
  // the meaningful number on a shared one.
  j["cpu_ns_per_element_step"] = loop.cpu_ns_per(nc);
  j["passes"] = passes_;
  if (mms_) j["manufactured"]["stress_points"] = "every Gauss point (2x2x2 per cell), weights JxW, Peff";
  if (wall_) j["wall_projections"] = dist_ ? parallel::sum(static_cast<long long>(wall_projections_)) : wall_projections_;
  j["ranks"] = parallel::size();
  j["plastic_dissipation_J"] = dist_ ? parallel::sum(plastic_dissipation_) : plastic_dissipation_;
  j["geometry_storage_bytes"] = geom_.bytes();
  j["dealii_version"] = dealii_version();
  if (dist_) {
    j["mpi"] = {{"partition", "METIS_PartMeshDual on the node-set cells (parallel/partition.h)"},
                {"triangulation", "parallel::shared::Triangulation, artificial cells beyond the ghost layer"},
                {"ghost_bytes_per_step_max", parallel::max(static_cast<double>(dist_->ghost_bytes()))},
                {"ghost_bytes_per_step_sum", parallel::sum(static_cast<double>(dist_->ghost_bytes()))},
                {"cells_computed_max", parallel::max(static_cast<double>(dist_->cells.size()))}};
  }
  // Rank 0 writes the summary and prints the run line (fem_reference/rank_recorder.h); every rank
  // reports an unstable run.
  if (rec.writes())
    io::finish_run(opt, "fem", j, loop, wall,
                   fmt::format("{:.1f} ns/element-step ({:.1f} CPU ns/element-step over {} threads), energy error "
                               "{:.3e}, {}",
                               loop.ns_per(nc), loop.cpu_ns_per(nc), omp_get_max_threads(), rec.energy_error(),
                               rec.momentum_report()));
  else if (loop.status == "unstable")
    throw InstabilityError(loop.message);
  return j;
}

template <int dim>
nlohmann::json run_fem_solid(const Scene& scene, const RunOptions& options)
{
  const NodeSet<dim> nodes = build_node_set<dim>(scene);  // the SPH side's node set, same call
  const materials::SolidMaterial material = materials::make_solid_material(scene.material);
  return std::visit(
      [&](const auto& law) {
        using Law = std::decay_t<decltype(law)>;
        ExplicitSolid<dim, Law> solver(scene, nodes, law);
        return solver.run(options);
      },
      material);
}

}  // namespace sphfem::fem

#include "fem_reference/explicit_solid_checkpoint.h"
