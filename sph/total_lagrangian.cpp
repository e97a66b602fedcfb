#include "sph/total_lagrangian.h"

#include <chrono>
#include <cmath>
#include <algorithm>
#include <cstring>
#include <limits>

#include <fmt/format.h>
#include <omp.h>
#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#endif

#include "cases/initial_conditions.h"
#include "cases/run_loop.h"
#include "io/atomic_file.h"
#include "io/run_checkpoint.h"
#include "io/solid_recorder.h"
#include "io/run_info.h"
#include "materials/wave_speed.h"
#include "parallel/collectives.h"
#include "parallel/halo.h"
#include "parallel/partition.h"
#include "parallel/root_figures.h"
#include "sph/stable_step.h"

namespace sphfem::sph {

using materials::Mat3;

namespace {

/// The inner loop of both neighbour passes, over the entries k in [begin, end) of row a:
///   Out = sum_k  y_{b_k} (x) w_k   (Eq. 16: y = V u padded, Out a padded dim x dim matrix), or
///   Out = sum_k  Q_{b_k} w_k       (Eq. 17: Q padded dim x dim, Out a padded vector),
/// with b_k = index[k] and the kernel gradient w_k = f_k d_k, d_k = X_a - X_b, from the stored
/// factor f_k (ReferenceGradients::kernel_gradient) and the padded reference positions.
/// Associated so that no entry needs a lane shuffle of a vector: with the components d_kj as
/// scalars (X_b's components read as scalars, broadcast by the load),
///   Eq. (16): Out.col(j) += (f_k y_b) d_kj         one multiply + dim FMAs per entry,
///   Eq. (17): Out += f_k sum_j Q_b.col(j) d_kj     one multiply + dim FMAs per entry,
/// instead of forming w_k as a vector and broadcasting its lanes (dim shuffles, 4 of the 11 FP
/// instructions of an entry in 3-D). The products are the same numbers regrouped: f (y d) for
/// (f d) y rounds differently at the last bit, no more (docs/method.md, "Pair loops without lane
/// shuffles": within the gold spread); d_k = -d_{b a} stays exact, so the pair terms of Eq. (17)
/// still cancel to rounding.
/// Partial sums, set by the dependency chains (FMA latency 4 cycles, 2 FMA pipes, 16 ymm):
/// Eq. (16) adds one FMA to each of dim column registers per entry, two partial sums (entries
/// k mod 2) keep 2 dim chains in flight (four spilled one of 12 accumulators to the stack);
/// Eq. (17) forms the entry's sum first and adds it with one FMA, four partial sums (k mod 4).
template <class Out, class Index, class In, class PaddedVec>
SPHFEM_ALWAYS_INLINE Out row_gather(std::int64_t begin, std::int64_t end, const Index& index,
                                    const GradientScalar* f, const PaddedVec* X, const PaddedVec& Xa, const In* in)
{
  constexpr bool deformation = int(In::ColsAtCompileTime) == 1;  // Eq. (16), else Eq. (17)
  constexpr int dim = deformation ? int(Out::ColsAtCompileTime) : int(In::ColsAtCompileTime);
#if defined(__AVX2__) && defined(__FMA__)
  if constexpr (dim == 3 && int(PaddedVec::RowsAtCompileTime) == 4) {
    // The same association with AVX2 intrinsics: X_b's components as broadcast loads (no shuffle
    // port: GCC turned the generic form below into a scalar subtract + a register broadcast).
    const __m256d xa0 = _mm256_set1_pd(Xa[0]), xa1 = _mm256_set1_pd(Xa[1]), xa2 = _mm256_set1_pd(Xa[2]);
    auto factor = [&](std::int64_t k) __attribute__((always_inline)) {
      return _mm256_cvtps_pd(_mm_broadcast_ss(f + k));  // f_k in 4 lanes, by a load and a convert
    };
    if constexpr (deformation) {
      __m256d s[2][3] = {{_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd()},
                         {_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd()}};
      auto add = [&](__m256d* acc, std::int64_t k) __attribute__((always_inline)) {
        const std::int64_t b = index[k];
        const double* Xb = X[b].data();
        const __m256d fy = _mm256_mul_pd(factor(k), _mm256_load_pd(in[b].data()));  // f_k y_b
        acc[0] = _mm256_fmadd_pd(fy, _mm256_sub_pd(xa0, _mm256_broadcast_sd(Xb)), acc[0]);
        acc[1] = _mm256_fmadd_pd(fy, _mm256_sub_pd(xa1, _mm256_broadcast_sd(Xb + 1)), acc[1]);
        acc[2] = _mm256_fmadd_pd(fy, _mm256_sub_pd(xa2, _mm256_broadcast_sd(Xb + 2)), acc[2]);
      };
      std::int64_t k = begin;
      for (; k + 1 < end; k += 2) {
        add(s[0], k);
        add(s[1], k + 1);
      }
      if (k < end) add(s[0], k);
      Out r;
      for (int j = 0; j < 3; ++j) _mm256_store_pd(r.col(j).data(), _mm256_add_pd(s[0][j], s[1][j]));
      return r;
    } else {
      __m256d s[4] = {_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd()};
      auto add = [&](__m256d& acc, std::int64_t k) __attribute__((always_inline)) {
        const std::int64_t b = index[k];
        const double* Xb = X[b].data();
        const double* Qb = in[b].data();  // column-major 4 x 3: column j at Qb + 4 j
        __m256d t = _mm256_mul_pd(_mm256_load_pd(Qb), _mm256_sub_pd(xa0, _mm256_broadcast_sd(Xb)));
        t = _mm256_fmadd_pd(_mm256_load_pd(Qb + 4), _mm256_sub_pd(xa1, _mm256_broadcast_sd(Xb + 1)), t);
        t = _mm256_fmadd_pd(_mm256_load_pd(Qb + 8), _mm256_sub_pd(xa2, _mm256_broadcast_sd(Xb + 2)), t);
        acc = _mm256_fmadd_pd(factor(k), t, acc);  // f_k Q_b d_k
      };
      std::int64_t k = begin;
      for (; k + 3 < end; k += 4) {
        add(s[0], k);
        add(s[1], k + 1);
        add(s[2], k + 2);
        add(s[3], k + 3);
      }
      for (; k < end; ++k) add(s[0], k);
      Out r;
      _mm256_store_pd(r.data(), _mm256_add_pd(_mm256_add_pd(s[0], s[1]), _mm256_add_pd(s[2], s[3])));
      return r;
    }
  }
#endif
  auto add = [&](Out& acc, std::int64_t k) __attribute__((always_inline)) {
    const std::int64_t b = index[k];
    const double fk = static_cast<double>(f[k]);
    const double* Xb = X[b].data();
    const In& v = in[b];
    if constexpr (deformation) {
      const PaddedVec fy = fk * v;                                         // f_k y_b
      for (int j = 0; j < dim; ++j) acc.col(j) += fy * (Xa[j] - Xb[j]);  // (f_k y_b) d_kj
    } else {
      Out t = v.col(0) * (Xa[0] - Xb[0]);
      for (int j = 1; j < dim; ++j) t += v.col(j) * (Xa[j] - Xb[j]);  // Q_b d_k
      acc += fk * t;
    }
  };
  std::int64_t k = begin;
  if constexpr (deformation) {
    Out s0 = Out::Zero(), s1 = Out::Zero();
    for (; k + 1 < end; k += 2) {
      add(s0, k);
      add(s1, k + 1);
    }
    if (k < end) add(s0, k);
    return s0 + s1;
  } else {
    Out s0 = Out::Zero(), s1 = Out::Zero(), s2 = Out::Zero(), s3 = Out::Zero();
    for (; k + 3 < end; k += 4) {
      add(s0, k);
      add(s1, k + 1);
      add(s2, k + 2);
      add(s3, k + 3);
    }
    for (; k < end; ++k) add(s0, k);
    return (s0 + s1) + (s2 + s3);
  }
}

/// The neighbour b of entry k: rows.index[k], or a + index_delta[k] (corrected_gradient.h), the
/// same b either way (so the same sums); the delta form streams 2 bytes per pair instead of 4.
/// Returned as 64-bit, the width of the address arithmetic (a 32-bit sum cost one more sign
/// extension per pair and use).
struct Index32 {
  const std::int32_t* index;
  SPHFEM_ALWAYS_INLINE std::int64_t operator[](std::int64_t k) const { return index[k]; }
};
struct Index16 {
  const std::int16_t* delta;
  std::int64_t a;
  SPHFEM_ALWAYS_INLINE std::int64_t operator[](std::int64_t k) const { return a + delta[k]; }
};

/// row_gather over row a of the reference gradients, with the 16-bit deltas when they were built.
template <class Out, int dim, class In, class PaddedVec>
SPHFEM_ALWAYS_INLINE Out reference_row_gather(const ReferenceGradients<dim>& g, std::size_t a, const PaddedVec* X,
                                              const In* in)
{
  const std::int64_t begin = g.rows.offset[a], end = g.rows.offset[a + 1];
  const GradientScalar* f = g.kernel_factor.data();
  if (!g.index_delta.empty())
    return row_gather<Out>(begin, end, Index16{g.index_delta.data(), static_cast<std::int64_t>(a)}, f, X, X[a], in);
  return row_gather<Out>(begin, end, Index32{g.rows.index.data()}, f, X, X[a], in);
}

/// sum_a V_a W_a in node order: the strain energy of the serial and of the partitioned outputs
/// (strain_energy, exchange_outputs) through one compiled loop, so that a partitioned run's energy is
/// bitwise the serial one whatever -ffp-contract does with either caller (an inlined copy of the
/// loop in each contracted V_a W_a into the sum differently for some values: session 10).
__attribute__((noinline)) double volume_weighted_sum(const std::vector<double>& V, const std::vector<double>& W)
{
  const std::size_t n = W.size();
  double energy = 0.0;
#pragma omp parallel for schedule(static) reduction(+ : energy)
  for (std::size_t a = 0; a < n; ++a) energy += V[a] * W[a];
  return energy;
}

}  // namespace

template <int dim, class Law>
TotalLagrangianSolid<dim, Law>::TotalLagrangianSolid(const Scene& scene, const NodeSet<dim>& nodes, Law law)
    : scene_(scene),
      nodes_(nodes),
      law_(std::move(law)),
      kernel_(parse_kernel(scene.sph.kernel), scene.sph.smoothing_ratio * nodes.mean_edge_length)
{
  const std::size_t n = nodes.size();
  grad_ = compute_reference_gradients<dim>(nodes.X, nodes.volume, kernel_, scene.sph.correction == "corrected");
  x = nodes.X;
  acc.assign(n, Point::Zero());
  F.assign(n, Mat::Identity());
  P.assign(n, Mat::Zero());
  Q.assign(n, PaddedMat::Zero());
  weighted_displacement_.assign(n, PaddedVec::Zero());
  reference_position_.assign(n, PaddedVec::Zero());
  for (std::size_t a = 0; a < n; ++a) reference_position_[a].template head<dim>() = nodes.X[a];
  mass.resize(n);
  for (std::size_t a = 0; a < n; ++a) mass[a] = scene.material.density * nodes.volume[a];
  if constexpr (Law::has_history) {
    history_.resize(n);
    history_new_.resize(n);
  }

  v = initial_velocity<dim>(scene, nodes);  // shared with the FE reference
  fixed_ = fixed_node_mask<dim>(scene, nodes);
  any_fixed_ = std::find(fixed_.begin(), fixed_.end(), 1) != fixed_.end();
  gravity_ = scene.gravity_active();
  for (int d = 0; d < dim; ++d) g_[d] = scene.gravity[d];

  wave_speed_ = std::sqrt(law_.p_wave_modulus() / scene.material.density);
  // The stable step of the state (sph/stable_step.h): dt = alpha beta h0 / c_L,max every step.
  step_factor_ = operator_step_factor<dim>(parse_kernel(scene.sph.kernel), scene.sph.smoothing_ratio);
  courant_ = scene.time.courant > 0.0 ? scene.time.courant : kSphCourant;
  operator_weight_ = operator_row_weights<dim>(grad_, nodes.X, parse_kernel(scene.sph.kernel), kernel_.h(),
                                               scene.sph.smoothing_ratio);
  // F = I: c_L = c everywhere, the stiffest row sets the first step.
  lagrangian_modulus_max_ = law_.p_wave_modulus() * *std::max_element(operator_weight_.begin(), operator_weight_.end());
  // F = I (x = X): lambda_max(C^-1) = 1 for the first step's strain increment.
  stretch_memory_.assign(n, 1.0);
  strain_increment_limit_ = scene.time.strain_increment > 0.0 ? scene.time.strain_increment : kSphStrainIncrement;
  contact_length_ = strain_increment_limit_ * nodes.mean_edge_length;
  dt_ = current_stable_dt();

  passes_ = {fmt::format("deformation_gradient+stress (Eq. 16, 18; {})", scene.material.model),
             "internal_force (Eq. 17)"};
  if (gravity_) passes_.push_back("gravity (Eq. 10)");
  if (any_fixed_) passes_.push_back("fixed_nodes");
  if (scene.boundary.wall) {
    wall_.emplace(scene.boundary.wall_point, scene.boundary.wall_normal);
    passes_.push_back("rigid_wall");
    if (scene.boundary.wall_contact == "bilateral") {  // sph/rigid_wall.h: the base face held on the plane
      wall_held_.assign(nodes.size(), 0);
      for (std::size_t a = 0; a < nodes.size(); ++a) wall_held_[a] = nodes.has(a, NodeTag::base) ? 1 : 0;
      passes_.back() += " (bilateral on the base face)";
    }
  }
  if (const double alpha = scene.sph.hourglass_coefficient; alpha > 0.0) {  // sph/hourglass.h
    const double mu = scene.material.shear_modulus, kappa = scene.material.bulk_modulus;
    hourglass_.emplace(nodes.X, nodes.volume, grad_.rows, kernel_, alpha, 9.0 * kappa * mu / (3.0 * kappa + mu));
    passes_.push_back(fmt::format("hourglass_control (Ganzenmueller 2015, alpha = {})", alpha));
  }
  if (scene.manufactured.enabled) {
    if constexpr (dim == 3) {
      mms_.emplace(scene, nodes, scene.manufactured.layer * kernel_.h());
      for (std::size_t a = 0; a < n; ++a)
        if (mms_->driven()[a]) mms_driven_.push_back(static_cast<std::int32_t>(a));
      passes_.push_back(fmt::format("manufactured_source ({}: {} particles driven within {:.4g} m = {} h, {} free, "
                                    "{} traction faces)",
                                    scene.manufactured.motion, mms_driven_.size(),
                                    scene.manufactured.layer * kernel_.h(), scene.manufactured.layer,
                                    mms_->free_count(), mms_->traction_faces()));
    } else {
      throw CaseError(scene.file + ": [manufactured] needs case.dimension = 3");
    }
  }
  if constexpr (Law::has_history) passes_.push_back("plastic_history_commit");
  passes_.push_back("leap_frog (Eq. 12)");
  if (parallel::size() > 1) setup_distributed();
}

template <int dim, class Law>
SPHFEM_ALWAYS_INLINE void TotalLagrangianSolid<dim, Law>::deformation_at(std::size_t a)
{
  // Eq. (16), F_a = sum_b x_b (x) g_b(X_a), written with the displacement u = x - X and the
  // plain gradients ghat_ab = V_b w_ab (corrected_gradient.h):
  //   F_a = I + [ sum_b (u_b - u_a) (x) ghat_ab ] L_a^T
  //       = I + [ sum_b (V_b u_b) (x) w_ab - u_a (x) s_a ] L_a^T,
  // using sum_b (X_b - X_a) (x) ghat_ab L_a^T = I (Eq. 4, to rounding: L_a was built from the
  // stored factors) and s_a = sum_b ghat_ab. Per pair this is dim packet FMAs on the padded
  // column y_b = V_b u_b; the self term has w_aa = 0. Affine motions still give F exactly, and
  // the round-off scales with |u| instead of |x|.
  const PaddedMat A = reference_row_gather<PaddedMat>(grad_, a, reference_position_.data(), weighted_displacement_.data());
  const Point& Xa = nodes_.X[a];
  F[a] = Mat::Identity() +
         (A.template topRows<dim>() - (x[a] - Xa) * grad_.self_sum[a].transpose()) * grad_.correction[a].transpose();
}

template <int dim, class Law>
template <bool with_energy>
SPHFEM_ALWAYS_INLINE void TotalLagrangianSolid<dim, Law>::commit_stress(std::size_t a, const Mat3& P3, double s2,
                                                                        double energy_density,
                                                                        double dissipation_density,
                                                                        double wave_modulus, bool commit,
                                                                        double& energy, double& dissipation,
                                                                        std::int64_t& bad, double& wave,
                                                                        double& strain)
{
  set_stress(a, materials::restrict_plane_strain<dim>(P3));  // Eq. (18)
  const double V = nodes_.volume[a];
  if constexpr (with_energy) energy += V * energy_density;
  dissipation += V * dissipation_density;
  // Both laws return a NaN stress for det F <= 0 or a non-finite F.
  if (!std::isfinite(P3.sum())) bad = std::max<std::int64_t>(bad, static_cast<std::int64_t>(a));
  // The stable step of the state (sph/stable_step.h): max_a w_a rho0 c_L^2 (materials/wave_speed.h,
  // w_a the particle's operator weight; s2 = lambda_min^-2, inverse_stretch_squared_bound of F_a).
  wave = std::max(wave, operator_weight_[a] * (s2 * wave_modulus));  // lagrangian_wave_modulus(F3, M)
  // The strain increment of the committed step (sph/stable_step.h): |Delta ln lambda_min| from the
  // stored bound of the previous state, tanh(|Delta ln s2| / 2) = |s2 - s2_old| / (s2 + s2_old).
  if (commit) {
    const double s2_old = stretch_memory_[a];
    strain = std::max(strain, std::abs(s2 - s2_old) / (s2 + s2_old));
    stretch_memory_[a] = s2;
  }
}

template <int dim, class Law>
template <bool with_energy, class Ids>
SPHFEM_ALWAYS_INLINE void TotalLagrangianSolid<dim, Law>::deformation_and_stress_block(const Ids& ids, int m,
                                                                                       bool commit, double& energy,
                                                                                       double& dissipation,
                                                                                       std::int64_t& bad,
                                                                                       double& wave, double& strain)
{
  // F of the block's particles first, then their laws: the laws' long dependency chains (cube
  // root, divisions) overlap out of order instead of waiting between two row gathers.
  for (int l = 0; l < m; ++l) deformation_at(ids[l]);
  // One SIMD lane per particle (NeoHookean / J2Plasticity::evaluate_lanes: the arithmetic of
  // their evaluate(), to a few ulp, and a lane's numbers depend on its own F and history only, so
  // a particle gets the same bits in any block: tests/unit/test_material_lanes.cpp); unused
  // lanes get F = I (and a history of their own, which they leave as it is).
  alignas(64) double F3[3][3][kStressLanes], P3[3][3][kStressLanes], M[kStressLanes], W[kStressLanes],
      S2[kStressLanes], D[kStressLanes] = {};
  for (int l = 0; l < kStressLanes; ++l) {
    const Mat3 Fl = l < m ? materials::embed_plane_strain<dim>(F[ids[l]]) : Mat3::Identity();
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) F3[i][k][l] = Fl(i, k);
  }
  if constexpr (Law::has_history) {
    // In place on commit (the law allows aliasing): no copy, no swap.
    History spare;
    const History* old[kStressLanes];
    History* updated[kStressLanes];
    for (int l = 0; l < kStressLanes; ++l) {
      old[l] = l < m ? &history_[ids[l]] : &spare;
      updated[l] = l < m ? (commit ? &history_[ids[l]] : &history_new_[ids[l]]) : &spare;
    }
    law_.template evaluate_lanes<kStressLanes>(F3, old, updated, P3, M, with_energy ? W : nullptr, D, S2);
  } else {
    law_.template evaluate_lanes<kStressLanes>(F3, P3, M, with_energy ? W : nullptr, S2);
  }
  for (int l = 0; l < m; ++l) {
    Mat3 Pl;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) Pl(i, k) = P3[i][k][l];
    commit_stress<with_energy>(ids[l], Pl, S2[l], with_energy ? W[l] : 0.0, D[l], M[l], commit, energy, dissipation,
                               bad, wave, strain);
  }
}

template <int dim, class Law>
template <bool with_energy>
double TotalLagrangianSolid<dim, Law>::deformation_and_stress_pass(bool commit)
{
  const std::size_t n = x.size();
  const double* V = nodes_.volume.data();
  const Point* X = nodes_.X.data();
  PaddedVec* y = weighted_displacement_.data();
  double energy = 0.0, dissipation = 0.0;
  double wave = 0.0;    // max_a rho0 c_L^2 (the stable step, sph/stable_step.h)
  double strain = 0.0;  // max_a |Delta ln lambda_min| of a committed step (its strain-increment bound)
  std::int64_t bad = -1;
#pragma omp parallel reduction(+ : energy, dissipation) reduction(max : bad, wave, strain)
  {
#pragma omp for schedule(static)
    for (std::size_t a = 0; a < n; ++a) y[a].template head<dim>() = V[a] * (x[a] - X[a]);
    // (implicit barrier: row a reads y_b of every neighbour)
#pragma omp for schedule(static)
    for (std::size_t b = 0; b < stress_blocks(n); ++b)
      deformation_and_stress_block<with_energy>(Consecutive{b * kStressLanes}, block_size(b, n), commit, energy,
                                                dissipation, bad, wave, strain);
  }
  bad_particle_ = bad;
  lagrangian_modulus_max_ = wave;
  if (commit) strain_increment_max_ = strain;
  if constexpr (Law::has_history)
    if (commit) plastic_dissipation_ += dissipation;
  return energy;
}

template <int dim, class Law>
double TotalLagrangianSolid<dim, Law>::deformation_and_stress(bool commit, bool with_energy)
{
  return with_energy ? deformation_and_stress_pass<true>(commit) : deformation_and_stress_pass<false>(commit);
}

template <int dim, class Law>
double TotalLagrangianSolid<dim, Law>::strain_energy() const
{
  const std::size_t n = x.size();
  std::vector<double> W(n);
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) W[a] = committed_response(a).energy_density;
  return volume_weighted_sum(nodes_.volume, W);
}

template <int dim, class Law>
SPHFEM_ALWAYS_INLINE typename TotalLagrangianSolid<dim, Law>::Point
TotalLagrangianSolid<dim, Law>::internal_acceleration_at(std::size_t a) const
{
  // Eq. (17): T_a = -V_a [P_a L_a s_a + sum_b P_b L_b ghat_ab] with ghat_ab = V_b w_ab, i.e.
  // -T_a = Q_a s_a + V_a sum_b Q_b w_ab with Q_b = V_b P_b L_b, gathered over row a: dim packet
  // FMAs per pair on the padded columns of Q_b. (Momentum: the pair terms V_a V_b Q_b w_ab and
  // V_b V_a Q_a w_ba cancel since w_ba = -w_ab exactly.)
  const PaddedMat* Qc = Q.data();
  const PaddedVec S = reference_row_gather<PaddedVec>(grad_, a, reference_position_.data(), Qc);
  const Point minus_T = Qc[a].template topRows<dim>() * grad_.self_sum[a] + nodes_.volume[a] * S.template head<dim>();
  return minus_T / mass[a];  // a = -T_a / m_a
}

template <int dim, class Law>
void TotalLagrangianSolid<dim, Law>::accelerations()
{
  const std::size_t n = x.size();
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) acc[a] = internal_acceleration_at(a);
  if (hourglass_) hourglass_->add_accelerations(nodes_.X, grad_.rows, x, F, mass, acc);  // sph/hourglass.h
  if (gravity_) {
#pragma omp parallel for schedule(static)
    for (std::size_t a = 0; a < n; ++a) acc[a] += g_;  // Eq. (10)
  }
  if (any_fixed_) {
    for (std::size_t a = 0; a < n; ++a)
      if (fixed_[a]) acc[a].setZero();
  }
  if constexpr (dim == 3)
    if (mms_) {
      mms_->add_accelerations(time_, mass, acc);  // free particles: b0 and the free-face traction at t
      // Driven particles are set to phi, dphi/dt after every drift: their kicks must not move v.
      for (std::int32_t a : mms_driven_) acc[a].setZero();
    }
}

template <int dim, class Law>
void TotalLagrangianSolid<dim, Law>::step_to(double t, double dt)
{
  time_ = t;
  last_dt_ = dt;  // the strain-increment bound's step length (current_stable_dt)
  if (strain_bound_set_) ++strain_bound_steps_;  // the step the run loop planned from that bound
  if (halo_) return fused_step_distributed(dt);  // MPI, more than one rank (setup_distributed)
  if (!hourglass_ && !mms_) return fused_step(dt);
  // The general composition (hourglass control, manufactured source): one parallel loop per pass.
  const std::size_t n = x.size();
  const double half = 0.5 * dt;
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    v[a] += half * acc[a];  // Eq. (12), v^{n+1/2}
    x[a] += dt * v[a];      // Eq. (12), x^{n+1}
  }
  if (wall_) wall_->enforce(x, v, wall_held_.empty() ? nullptr : &wall_held_);  // sph/rigid_wall.h
  if constexpr (dim == 3)
    if (mms_) mms_->drive(t, x, v);  // the driven layer at t_{n+1}, before F reads it
  deformation_and_stress(true, false);  // the energy is evaluated at output times only
  accelerations();
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) v[a] += half * acc[a];  // v^{n+1}, for diagnostics
  update_contact_rate();
}

template <int dim, class Law>
void TotalLagrangianSolid<dim, Law>::update_contact_rate()
{
  if (!wall_) return;
  const RigidWall<dim>& wall = *wall_;
  const double length = contact_length_;
  double rate = 0.0;
  if (halo_) {
    for (const std::int32_t a : halo_->owned()) rate = std::max(rate, wall.contact_rate(x[a], v[a], length));
    rate = parallel::max(rate);
  } else {
    const std::size_t n = x.size();
#pragma omp parallel for schedule(static) reduction(max : rate)
    for (std::size_t a = 0; a < n; ++a) rate = std::max(rate, wall.contact_rate(x[a], v[a], length));
  }
  contact_rate_ = rate;
}

template <int dim, class Law>
void TotalLagrangianSolid<dim, Law>::fused_step(double dt)
{
  // The passes of step_to in one parallel region: two barriers instead of four fork/joins and
  // the implicit barriers after each. Every loop keeps schedule(static) over the same n, so each
  // thread owns the same particles in every loop and every sum runs in the order of the separate
  // passes (bitwise the same results, any thread count). Per particle, in the order of the passes:
  //   1. kick v^{n+1/2}, drift x^{n+1} (Eq. 12), rigid wall, y_a = V_a u_a   (reads only a)
  //   2. F_a, P_a, Q_a (Eq. 16, 18), history committed in place             (reads y_b of row a)
  //   3. a_a = -T_a / m_a (Eq. 17) + g (Eq. 10), 0 on fixed nodes, kick v^{n+1} (reads Q_b of row a)
  const std::size_t n = x.size();
  const double half = 0.5 * dt;
  const double* V = nodes_.volume.data();
  const Point* X = nodes_.X.data();
  PaddedVec* y = weighted_displacement_.data();
  const RigidWall<dim>* wall = wall_ ? &*wall_ : nullptr;
  const char* held = wall_held_.empty() ? nullptr : wall_held_.data();
  const char* fixed = any_fixed_ ? fixed_.data() : nullptr;
  const bool gravity = gravity_;
  double energy = 0.0, dissipation = 0.0;  // energy: unused between outputs (with_energy = false)
  double wave = 0.0;                       // max_a rho0 c_L^2 (the stable step, sph/stable_step.h)
  double strain = 0.0;                     // max_a |Delta ln lambda_min| of the step (sph/stable_step.h)
  double contact = 0.0;                    // max_a RigidWall::contact_rate at x^{n+1}, v^{n+1}
  const double contact_length = contact_length_;
  std::int64_t bad = -1;
#pragma omp parallel reduction(+ : energy, dissipation) reduction(max : bad, wave, strain, contact)
  {
#pragma omp for schedule(static)
    for (std::size_t a = 0; a < n; ++a) {
      v[a] += half * acc[a];  // Eq. (12), v^{n+1/2}
      x[a] += dt * v[a];      // Eq. (12), x^{n+1}
      if (wall) wall->enforce_at(x[a], v[a], held && held[a]);  // sph/rigid_wall.h
      y[a].template head<dim>() = V[a] * (x[a] - X[a]);
    }
    // (implicit barrier: row a reads y_b of every neighbour)
#pragma omp for schedule(static)
    for (std::size_t b = 0; b < stress_blocks(n); ++b)
      deformation_and_stress_block<false>(Consecutive{b * kStressLanes}, block_size(b, n), true, energy, dissipation,
                                          bad, wave, strain);
    // (implicit barrier: row a reads Q_b of every neighbour)
#pragma omp for schedule(static) nowait
    for (std::size_t a = 0; a < n; ++a) {
      Point aa = internal_acceleration_at(a);
      if (gravity) aa += g_;                     // Eq. (10)
      if (fixed && fixed[a]) aa.setZero();
      acc[a] = aa;
      v[a] += half * aa;  // v^{n+1}, for diagnostics
      if (wall) contact = std::max(contact, wall->contact_rate(x[a], v[a], contact_length));  // next step's bound
    }
  }
  bad_particle_ = bad;
  lagrangian_modulus_max_ = wave;
  strain_increment_max_ = strain;
  contact_rate_ = contact;
  if constexpr (Law::has_history) plastic_dissipation_ += dissipation;
}

template <int dim, class Law>
void TotalLagrangianSolid<dim, Law>::setup_distributed()
{
  // What the distributed step does not carry yet is refused before anything runs (exit 2).
  if (mms_)
    throw CaseError(fmt::format("{}: [manufactured] under MPI ({}): not supported yet; run it on one rank",
                                scene_.file, parallel::describe()));
  // Every rank computes the same partition (METIS with a fixed seed on the node-set cells) and the
  // halo from the full reference rows, without communication.
  const parallel::Partition part = parallel::partition_node_set<dim>(nodes_, parallel::size());
  halo_ = std::make_shared<parallel::Halo>(grad_.rows.offset, grad_.rows.index, part.node_owner, parallel::rank());
  piece_ = parallel::make_output_piece<dim>(nodes_, part, parallel::rank());  // each rank's frame piece
}

template <int dim, class Law>
void TotalLagrangianSolid<dim, Law>::fused_step_distributed(double dt)
{
  // fused_step on this rank's owned rows: per particle the same bodies in the same order of passes,
  // so x, v, F, P of an owned particle are bitwise those of the one-rank run (a row's sum runs over
  // its fixed neighbour order whatever the partition). Between the passes the halo values are
  // exchanged by the master thread (MPI_THREAD_FUNNELED) while the other threads, then the master,
  // compute the interior rows (no halo neighbour); the boundary rows follow the exchange:
  //   1. kick, drift, wall, y_a over the owned rows                  -> start(y)
  //   2. F, P, Q over the interior rows; finish(y); the boundary rows -> start(Q)
  //   3. force, gravity, fixed, kick over the interior rows; finish(Q); the boundary rows
  // Hourglass control (sph/hourglass.h) reads x_b and F_b of row a besides: after finish(Q) the
  // master also receives x and F of the halo (two more fields, not overlapped: the control is off
  // by default), and the force of a row adds f_a / m_a where accelerations() does, before gravity.
  parallel::Halo& halo = *halo_;
  const HourglassControl<dim>* hg = hourglass_ ? &*hourglass_ : nullptr;
  const std::int32_t* owned = halo.owned().data();
  const std::int32_t* interior = halo.interior().data();
  const std::int32_t* boundary = halo.boundary().data();
  const std::int64_t n_owned = static_cast<std::int64_t>(halo.owned().size());
  const std::int64_t n_interior = static_cast<std::int64_t>(halo.interior().size());
  const std::int64_t n_boundary = static_cast<std::int64_t>(halo.boundary().size());
  const double half = 0.5 * dt;
  const double* V = nodes_.volume.data();
  const Point* X = nodes_.X.data();
  PaddedVec* y = weighted_displacement_.data();
  PaddedMat* Qd = Q.data();
  const RigidWall<dim>* wall = wall_ ? &*wall_ : nullptr;
  const char* held = wall_held_.empty() ? nullptr : wall_held_.data();
  const char* fixed = any_fixed_ ? fixed_.data() : nullptr;
  const bool gravity = gravity_;
  double energy = 0.0, dissipation = 0.0, wave = 0.0, strain = 0.0, contact = 0.0;
  const double contact_length = contact_length_;
  std::int64_t bad = -1;
  auto force_and_kick = [&](std::size_t a, double& contact_max) __attribute__((always_inline)) {
    Point aa = internal_acceleration_at(a);
    if (hg) aa += hg->force_at(a, nodes_.X, grad_.rows, x, F) / mass[a];
    if (gravity) aa += g_;  // Eq. (10)
    if (fixed && fixed[a]) aa.setZero();
    acc[a] = aa;
    v[a] += half * aa;  // v^{n+1}, for diagnostics
    if (wall) contact_max = std::max(contact_max, wall->contact_rate(x[a], v[a], contact_length));  // next step's bound
  };
#pragma omp parallel reduction(+ : energy, dissipation) reduction(max : bad, wave, strain, contact)
  {
#pragma omp for schedule(static)
    for (std::int64_t i = 0; i < n_owned; ++i) {
      const std::size_t a = static_cast<std::size_t>(owned[i]);
      v[a] += half * acc[a];  // Eq. (12), v^{n+1/2}
      x[a] += dt * v[a];      // Eq. (12), x^{n+1}
      if (wall) wall->enforce_at(x[a], v[a], held && held[a]);  // sph/rigid_wall.h
      y[a].template head<dim>() = V[a] * (x[a] - X[a]);
    }
    // (implicit barrier: every owned y_a is written before it is sent)
#pragma omp master
    halo.start(y);
#pragma omp for schedule(static) nowait
    for (std::size_t b = 0; b < stress_blocks(n_interior); ++b)
      deformation_and_stress_block<false>(Listed{interior + b * kStressLanes}, block_size(b, n_interior), true, energy,
                                          dissipation, bad, wave, strain);
#pragma omp master
    halo.finish();
#pragma omp barrier
#pragma omp for schedule(static)
    for (std::size_t b = 0; b < stress_blocks(n_boundary); ++b)
      deformation_and_stress_block<false>(Listed{boundary + b * kStressLanes}, block_size(b, n_boundary), true, energy,
                                          dissipation, bad, wave, strain);
    // (implicit barrier: every owned Q_a is written before it is sent)
#pragma omp master
    halo.start(Qd);
#pragma omp for schedule(static) nowait
    for (std::int64_t i = 0; i < n_interior; ++i) force_and_kick(static_cast<std::size_t>(interior[i]), contact);
#pragma omp master
    {
      halo.finish();
      if (hg) exchange_hourglass_fields();  // halo entries only: the interior rows read owned x, F
    }
#pragma omp barrier
#pragma omp for schedule(static) nowait
    for (std::int64_t i = 0; i < n_boundary; ++i) force_and_kick(static_cast<std::size_t>(boundary[i]), contact);
  }
  // One reduction for the five maxima (exact in any order): the stable step's modulus and the two
  // rates of its strain-increment bound (so every rank takes the one-rank step), the unstable
  // particle, and the stop signal (so every rank stops after the same step).
  double m[5] = {wave, static_cast<double>(bad), signal_source_ ? static_cast<double>(*signal_source_) : 0.0,
                 strain, contact};
  parallel::max_in_place(m, 5);
  lagrangian_modulus_max_ = m[0];
  bad_particle_ = static_cast<std::int64_t>(m[1]);
  if (m[2] != 0.0) agreed_signal_ = static_cast<std::sig_atomic_t>(m[2]);
  strain_increment_max_ = m[3];
  contact_rate_ = m[4];
  // This rank's share; summed across ranks at the outputs (not bitwise the one-rank sum: its order
  // changes with the partition, docs/method.md).
  if constexpr (Law::has_history) plastic_dissipation_ += dissipation;
}

template <int dim, class Law>
void TotalLagrangianSolid<dim, Law>::exchange_hourglass_fields()
{
  // The hourglass force of row a reads x_b and F_b (sph/hourglass.h): the halo's current values,
  // written into the halo entries of x and F (which nothing else on this rank reads).
  halo_->start(x.data());
  halo_->finish();
  halo_->start(F.data());
  halo_->finish();
}

template <int dim, class Law>
void TotalLagrangianSolid<dim, Law>::start_distributed()
{
  // deformation_and_stress(false), check_state(0, 0), accelerations() of the serial start, on the
  // owned rows with the halo exchanged before each neighbour pass (once: no overlap).
  parallel::Halo& halo = *halo_;
  const std::vector<std::int32_t>& owned = halo.owned();
  const std::int64_t n_owned = static_cast<std::int64_t>(owned.size());
  for (std::int64_t i = 0; i < n_owned; ++i) {
    const std::size_t a = static_cast<std::size_t>(owned[i]);
    weighted_displacement_[a].template head<dim>() = nodes_.volume[a] * (x[a] - nodes_.X[a]);
  }
  halo.start(weighted_displacement_.data());
  halo.finish();
  double energy = 0.0, dissipation = 0.0, wave = 0.0, strain = 0.0;  // strain: not committed here
  std::int64_t bad = -1;
#pragma omp parallel for schedule(static) reduction(+ : energy, dissipation) reduction(max : bad, wave, strain)
  for (std::size_t b = 0; b < stress_blocks(n_owned); ++b)
    deformation_and_stress_block<true>(Listed{owned.data() + b * kStressLanes}, block_size(b, n_owned), false, energy,
                                       dissipation, bad, wave, strain);
  double m[2] = {wave, static_cast<double>(bad)};
  parallel::max_in_place(m, 2);
  lagrangian_modulus_max_ = m[0];
  bad_particle_ = static_cast<std::int64_t>(m[1]);
  check_state(0, 0.0);
  halo.start(Q.data());
  halo.finish();
  if (hourglass_) exchange_hourglass_fields();
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n_owned; ++i) {
    const std::size_t a = static_cast<std::size_t>(owned[i]);
    acc[a] = internal_acceleration_at(a);
    if (hourglass_) acc[a] += hourglass_->force_at(a, nodes_.X, grad_.rows, x, F) / mass[a];  // sph/hourglass.h
    if (gravity_) acc[a] += g_;  // Eq. (10)
    if (any_fixed_ && fixed_[a]) acc[a].setZero();
  }
  update_contact_rate();
}

template <int dim, class Law>
void TotalLagrangianSolid<dim, Law>::gather_to_root()
{
  // One record per owned particle: x, v, F and (J2) the history, as bytes (plain data). Rank 0
  // writes the others' records into its own arrays: it reads x_b, v_b, F_b, history_b of a
  // non-owned b nowhere in its step (its halo fields y, Q are received every step), so the
  // outputs see the one-rank state and the step is unchanged.
  const std::vector<std::int32_t>& owned = halo_->owned();
  constexpr std::size_t hist = Law::has_history ? sizeof(History) : 0;
  constexpr std::size_t rec = 2 * sizeof(Point) + sizeof(Mat) + hist;
  std::vector<unsigned char> mine(owned.size() * rec);
  for (std::size_t i = 0; i < owned.size(); ++i) {
    unsigned char* o = mine.data() + i * rec;
    const std::size_t a = static_cast<std::size_t>(owned[i]);
    std::memcpy(o, &x[a], sizeof(Point));
    std::memcpy(o + sizeof(Point), &v[a], sizeof(Point));
    std::memcpy(o + 2 * sizeof(Point), &F[a], sizeof(Mat));
    if constexpr (Law::has_history) std::memcpy(o + 2 * sizeof(Point) + sizeof(Mat), &history_[a], hist);
  }
  const std::vector<unsigned char> all = parallel::gather_owned_bytes(owned, mine.data(), rec, x.size(), 0);
  if (all.empty()) return;  // not rank 0
  for (std::size_t a = 0; a < x.size(); ++a) {
    const unsigned char* o = all.data() + a * rec;
    std::memcpy(static_cast<void*>(&x[a]), o, sizeof(Point));
    std::memcpy(static_cast<void*>(&v[a]), o + sizeof(Point), sizeof(Point));
    std::memcpy(static_cast<void*>(&F[a]), o + 2 * sizeof(Point), sizeof(Mat));
    if constexpr (Law::has_history) std::memcpy(static_cast<void*>(&history_[a]), o + 2 * sizeof(Point) + sizeof(Mat), hist);
  }
}

template <int dim, class Law>
std::pair<double, double> TotalLagrangianSolid<dim, Law>::exchange_outputs()
{
  // The frame piece's vertices owned elsewhere: copied from their owners (bitwise their values).
  // Writing them here is safe for the step as in gather_to_root: a non-owned particle's x, v, F and
  // history are read nowhere in it.
  piece_->fill(x.data());
  piece_->fill(v.data());
  piece_->fill(F.data());
  if constexpr (Law::has_history) piece_->fill(history_.data());
  // Rank 0's history rows: x, v and the energy density of every particle, one record each (rank 0
  // then sums V_a W_a in node order, the loop of strain_energy()).
  const std::vector<std::int32_t>& owned = halo_->owned();
  constexpr std::size_t rec = 2 * sizeof(Point) + sizeof(double);
  std::vector<unsigned char> mine(owned.size() * rec);
  double eps_max = 0.0;
  for (std::size_t i = 0; i < owned.size(); ++i) {
    unsigned char* o = mine.data() + i * rec;
    const std::size_t a = static_cast<std::size_t>(owned[i]);
    const double w = committed_response(a).energy_density;
    std::memcpy(o, &x[a], sizeof(Point));
    std::memcpy(o + sizeof(Point), &v[a], sizeof(Point));
    std::memcpy(o + 2 * sizeof(Point), &w, sizeof(double));
    if constexpr (Law::has_history) eps_max = std::max(eps_max, history_[a].equivalent_plastic_strain);
  }
  eps_max = parallel::max(eps_max);
  const std::vector<unsigned char> all = parallel::gather_owned_bytes(owned, mine.data(), rec, x.size(), 0);
  if (all.empty()) return {0.0, eps_max};  // not rank 0
  const std::size_t n = x.size();
  std::vector<double> W(n);
  for (std::size_t a = 0; a < n; ++a) {
    const unsigned char* o = all.data() + a * rec;
    std::memcpy(static_cast<void*>(&x[a]), o, sizeof(Point));
    std::memcpy(static_cast<void*>(&v[a]), o + sizeof(Point), sizeof(Point));
    std::memcpy(&W[a], o + 2 * sizeof(Point), sizeof(double));
  }
  return {volume_weighted_sum(nodes_.volume, W), eps_max};  // strain_energy()'s sum
}

template <int dim, class Law>
RunOptions TotalLagrangianSolid<dim, Law>::distributed_options(const RunOptions& options)
{
  RunOptions opt = options;
  if (!halo_) return opt;
  opt.quiet = options.quiet || parallel::rank() != 0;
  signal_source_ = options.interrupt;
  opt.interrupt = &agreed_signal_;  // what the run loop reads: the same on every rank after each step
  return opt;
}

template <int dim, class Law>
mms::Errors TotalLagrangianSolid<dim, Law>::manufactured_errors() const
{
  if constexpr (dim == 3) {
    const auto& driven = mms_->driven();
    std::vector<mms::Vec3> points;
    std::vector<double> weights;
    std::vector<mms::Mat3> stress;
    for (std::size_t a = 0; a < x.size(); ++a)
      if (!driven[a]) {
        points.push_back(nodes_.X[a]);
        weights.push_back(nodes_.volume[a]);
        stress.push_back(P[a]);  // the particle's P_a of Eq. (18), the stress Eq. (17) uses
      }
    return mms_->errors(time_, x, points, weights, stress);
  } else {
    throw std::logic_error("manufactured_errors: 3-D only");
  }
}

template <int dim, class Law>
void TotalLagrangianSolid<dim, Law>::write_manufactured_state(const std::string& path) const
{
  // The free particles' state at the end (docs/outputs.md): the temporal study compares runs at
  // two dt with it (against phi the spatial error dominates).
  const auto& driven = mms_->driven();
  std::string text = fmt::format("# time_s = {:.17g}\nid,x_m,y_m,z_m,P00_Pa,P01_Pa,P02_Pa,P10_Pa,P11_Pa,P12_Pa,P20_Pa,"
                                 "P21_Pa,P22_Pa\n",
                                 time_);
  for (std::size_t a = 0; a < x.size(); ++a) {
    if (driven[a]) continue;
    text += fmt::format("{}", a);
    for (int d = 0; d < dim; ++d) text += fmt::format(",{:.17g}", x[a][d]);
    for (int i = 0; i < dim; ++i)
      for (int j = 0; j < dim; ++j) text += fmt::format(",{:.17g}", P[a](i, j));
    text += "\n";
  }
  io::write_text_atomic(path, text);
}

template <int dim, class Law>
double TotalLagrangianSolid<dim, Law>::current_stable_dt() const
{
  if (scene_.time.step > 0.0) return scene_.time.step;  // a fixed step (stability studies)
  // dt = alpha beta h0 / c_L,max (sph/stable_step.h), c_L,max^2 = max_a rho0 c_L^2 / rho0 from
  // the last stress pass (the state x^n the next step starts from). A non-finite state (det F <= 0
  // somewhere) has been reported by check_state; keep the step finite until then.
  const double c_L = std::sqrt(lagrangian_modulus_max_ / scene_.material.density);
  double dt = std::isfinite(c_L) && c_L > 0.0 ? courant_ * step_factor_ * kernel_.h() / c_L : dt_;
  // The strain-increment bound (sph/stable_step.h, "strain increment"): the last step's largest
  // |Delta ln lambda_min| scaled to epsilon, dt <= epsilon dt_last / increment, and the wall
  // contact's, dt <= 1 / max_a (u_a / (g_a + epsilon dx)). An accuracy bound, not a stability one.
  double strain_dt = std::numeric_limits<double>::infinity();
  if (strain_increment_max_ > 0.0 && last_dt_ > 0.0) strain_dt = strain_increment_limit_ * last_dt_ / strain_increment_max_;
  if (contact_rate_ > 0.0) strain_dt = std::min(strain_dt, 1.0 / contact_rate_);
  strain_bound_set_ = strain_dt < dt;
  return strain_bound_set_ ? strain_dt : dt;
}

template <int dim, class Law>
io::StepLimit TotalLagrangianSolid<dim, Law>::step_limit() const
{
  // The argmax of commit_stress's reduction, the same expression at the committed state (the law
  // re-evaluated from its committed history, as committed_response does for the outputs); once per
  // run, over the owned particles under MPI (F is current on its owner only).
  const double rho0 = scene_.material.density, h0 = kernel_.h();
  io::StepLimit best;
  auto consider = [&](std::size_t a) {
    const Mat3 F3 = materials::embed_plane_strain<dim>(F[a]);
    const double modulus = committed_response(a).wave_modulus;
    const double inverse_stretch2 = materials::inverse_stretch_squared_bound(F3);
    io::StepLimit s;
    s.rate = operator_weight_[a] * materials::lagrangian_wave_modulus(F3, modulus);
    s.index = static_cast<long>(a);
    for (int d = 0; d < dim; ++d) s.X[d] = nodes_.X[a][d];
    s.weight = operator_weight_[a];
    s.stretch_min = 1.0 / std::sqrt(inverse_stretch2);
    s.wave_speed = std::sqrt(inverse_stretch2 * modulus / rho0);
    s.length = h0;
    s.stable_dt = courant_ * step_factor_ * h0 / std::sqrt(s.rate / rho0);  // current_stable_dt's rule
    best.consider(s);
  };
  if (halo_)
    for (const std::int32_t a : halo_->owned()) consider(static_cast<std::size_t>(a));
  else
    for (std::size_t a = 0; a < x.size(); ++a) consider(a);
  return io::select_global(best);
}

template <int dim, class Law>
void TotalLagrangianSolid<dim, Law>::check_state(long step, double time) const
{
  if (bad_particle_ < 0) return;
  const std::size_t a = static_cast<std::size_t>(bad_particle_);
  double J = materials::embed_plane_strain<dim>(F[a]).determinant();
  if (halo_) J = parallel::broadcast(J, halo_->owner()[a]);  // F_a is current on its owner only
  throw InstabilityError(fmt::format("unstable at step {} (t = {:.6e} s): particle {} has {} (det F = {:.3e}) at "
                                     "X = ({})",
                                     step, time, a, std::isfinite(J) ? "det F <= 0" : "a non-finite F", J,
                                     fmt::join(nodes_.X[a].data(), nodes_.X[a].data() + dim, ", ")));
}

template <int dim, class Law>
materials::StressResponse TotalLagrangianSolid<dim, Law>::committed_response(std::size_t a) const
{
  const Mat3 F3 = materials::embed_plane_strain<dim>(F[a]);
  History tmp;  // re-evaluation from the committed state reproduces the committed stress and energy
  if constexpr (Law::has_history)
    return law_.evaluate(F3, history_[a], tmp);
  else
    return law_.evaluate(F3, tmp, tmp);
}

template <int dim, class Law>
std::vector<Mat3> TotalLagrangianSolid<dim, Law>::cauchy_stress() const
{
  std::vector<Mat3> s(x.size());
  for (std::size_t a = 0; a < x.size(); ++a)
    s[a] = materials::cauchy_from_piola(committed_response(a).P, materials::embed_plane_strain<dim>(F[a]));
  return s;
}

template <int dim, class Law>
std::vector<Mat3> TotalLagrangianSolid<dim, Law>::deformation_gradient3() const
{
  std::vector<Mat3> out(x.size());
  for (std::size_t a = 0; a < x.size(); ++a) out[a] = materials::embed_plane_strain<dim>(F[a]);
  return out;
}

template <int dim, class Law>
nlohmann::json TotalLagrangianSolid<dim, Law>::run(const RunOptions& options)
{
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  const std::size_t n = x.size();
  // Under MPI (halo_) every rank holds a recorder and writes its piece of each frame
  // (parallel/output_piece.h); rank 0's alone writes history.csv and the summary, from x and v of
  // every particle gathered to it at each output (exchange_outputs), so history and summary are
  // those of a one-rank run; the run loop of every rank reads rank 0's figures
  // (parallel/root_figures.h).
  const bool distributed = static_cast<bool>(halo_);
  const RunOptions opt = distributed_options(options);
  std::optional<io::SolidRecorder<dim>> recorder;
  io::make_directories(opt.out_dir);
  recorder.emplace(opt.out_dir, "sph", scene_, nodes_, mass, piece_.get());
  io::SolidRecorder<dim>* rec = recorder->writes_history() ? &*recorder : nullptr;  // rank 0's
  parallel::RootRecorderFigures figures;
  auto sched = StepSchedule::make(dt_, scene_.output.interval, scene_.time.end, opt.max_steps);
  sched.energy_check = !mms_;

  if (!opt.quiet) {
    fmt::print("sph: {} particles, {:.1f} neighbours per particle (h = {:.4g} m, {} kernel, {}), first dt = {:.4e} s "
               "(dt = alpha beta h0 / c_L,max every step: alpha = {}, beta = {:.4g}, c = {:.4g} m/s at F = I), about "
               "{} steps at the first dt, {} threads\n",
               n, grad_.rows.mean_row_size(), kernel_.h(), scene_.sph.kernel, scene_.sph.correction, sched.dt,
               courant_, step_factor_, wave_speed_, sched.n_steps, omp_get_max_threads());
    fmt::print("sph: passes: {}\n", fmt::join(passes_, " -> "));
    if (mms_)
      fmt::print("sph: manufactured run: the energy blow-up check is off (the source does work on the body); the "
                 "NaN and det F checks stay\n");
  }

  // State: initial, or restored from the checkpoint (--restart, io/run_checkpoint.h).
  // Under MPI every rank restores the whole state, rank 0 its recorder; a checkpoint is gathered
  // on every rank and written by rank 0 (total_lagrangian_checkpoint.cpp).
  const io::RunCheckpoints checkpoints(
      opt, scene_, "sph", sched,
      [&](io::StateArchive& ar) {
        checkpoint(ar);
        if (rec) rec->checkpoint(ar);
      },
      [&] {
        if (distributed) return start_distributed();
        deformation_and_stress(false);
        check_state(0, 0.0);
        accelerations();
        update_contact_rate();
      },
      distributed ? io::CheckpointRanks{parallel::rank(), parallel::size(), [this] { gather_checkpoint_state(); }}
                  : io::CheckpointRanks{});
  if (distributed && opt.restart) figures.update(rec);  // the restored recorder's figures on every rank
  auto record_state = [&](io::SolidRecorder<dim>& r, long step, double t, bool last_frame, double dissipation) {
    std::vector<Mat3> F3, sigma;
    std::vector<double> eps;
    io::SolidState<dim> s;
    if (distributed) {  // collective; the frame's fields at the piece's particles only
      const auto [energy, eps_max] = exchange_outputs();
      s = io::SolidState<dim>::at(step, t, x, v, energy, dissipation);
      s.max_equivalent_plastic_strain = eps_max;
      F3.assign(n, Mat3::Zero());
      sigma.assign(n, Mat3::Zero());
      if constexpr (Law::has_history) eps.assign(n, 0.0);
      for (const std::int32_t b : piece_->nodes()) {
        const std::size_t a = static_cast<std::size_t>(b);
        F3[a] = materials::embed_plane_strain<dim>(F[a]);
        sigma[a] = materials::cauchy_from_piola(committed_response(a).P, F3[a]);  // cauchy_stress()
        if constexpr (Law::has_history) eps[a] = history_[a].equivalent_plastic_strain;
      }
    } else {
      s = io::SolidState<dim>::at(step, t, x, v, strain_energy(), dissipation);
      F3 = deformation_gradient3();
      sigma = cauchy_stress();
      if constexpr (Law::has_history) {
        eps.resize(n);
        for (std::size_t a = 0; a < n; ++a) eps[a] = history_[a].equivalent_plastic_strain;
      }
    }
    s.deformation_gradient = &F3;
    s.cauchy_stress = &sigma;
    if constexpr (Law::has_history) s.equivalent_plastic_strain = &eps;
    mms::Errors errors;
    if (mms_) {
      errors = manufactured_errors();
      s.manufactured = &errors;
    }
    r.record(s, true, last_frame);
  };
  auto write = [&](long step, double t, bool last_frame) {
    // Collective under MPI: the dissipation summed, the outputs exchanged (record_state).
    const double dissipation = distributed ? parallel::sum(plastic_dissipation_) : plastic_dissipation_;
    record_state(*recorder, step, t, last_frame, dissipation);
    if (distributed) figures.update(rec);
  };
  const auto t_setup = clock::now();
  if (!opt.restart) write(0, 0.0, false);

  // Under MPI every rank's loop reads rank 0's figures.
  const LoopResult loop =
      distributed ? run_solid_steps(*this, sched, figures, opt, scene_.output.progress_every, write, "sph",
                                    "particle-step", n, checkpoints.hooks())
                  : run_solid_steps(*this, sched, *rec, opt, scene_.output.progress_every, write, "sph",
                                    "particle-step", n, checkpoints.hooks());
  if (mms_) write_manufactured_state(opt.out_dir + "/sph/manufactured_final.csv");
  nlohmann::json mpi_fields;
  if (distributed) {  // collective: the partition and halo figures over the ranks (docs/outputs.md)
    const parallel::Halo& h = *halo_;
    const double owned = static_cast<double>(h.owned().size()), recv = static_cast<double>(h.received_nodes());
    // Per step each rank receives y_b (before Eq. 16) and Q_b (before Eq. 17) of its halo, padded,
    // and with hourglass control x_b and F_b.
    const double bytes = recv * static_cast<double>(sizeof(PaddedVec) + sizeof(PaddedMat) +
                                                    (hourglass_ ? sizeof(Point) + sizeof(Mat) : 0));
    double mx[6] = {owned, -owned, recv, bytes, static_cast<double>(h.peers()), loop.step_s};
    parallel::max_in_place(mx, 6);
    mpi_fields = {{"ranks", parallel::size()},
                  {"partition", "METIS_PartMeshDual on the node-set cells, node owner = lowest cell owner"},
                  {"owned_particles_max", mx[0]},
                  {"owned_particles_min", -mx[1]},
                  {"halo_particles_max", mx[2]},
                  {"halo_bytes_per_step_max", mx[3]},
                  {"halo_bytes_per_step_total", parallel::sum(bytes)},
                  {"peers_max", mx[4]},
                  {"step_s_max_rank", mx[5]},
                  {"peak_rss_bytes_max_rank", parallel::max(static_cast<double>(io::peak_rss_bytes()))}};
  }
  const io::StepLimit limit = step_limit();  // collective under MPI
  if (!rec) {  // ranks other than 0: the status only (rank 0 writes the summary)
    nlohmann::json j{{"solver", "sph"}, {"status", loop.status}};
    if (!loop.message.empty()) j["error"] = loop.message;
    if (loop.status == "unstable") throw InstabilityError(loop.message);
    return j;
  }
  rec->flush();
  const double wall = std::chrono::duration<double>(clock::now() - t_start).count();
  nlohmann::json j = rec->summary_fields();
  j["solver"] = "sph";
  j["ranks"] = parallel::size();
  if (distributed) j["mpi"] = mpi_fields;
  add_loop_fields(j, loop, wall, std::chrono::duration<double>(t_setup - t_start).count());
  j["ns_per_node_step"] = loop.ns_per(n);
  j["cpu_ns_per_node_step"] = loop.cpu_ns_per(n);
  j["neighbours_mean"] = grad_.rows.mean_row_size();
  j["smoothing_length_m"] = kernel_.h();
  j["courant"] = courant_;
  j["strain_increment"] = strain_increment_limit_;
  j["steps_set_by_strain_increment"] = strain_bound_steps_;
  j["step_factor_beta"] = step_factor_;
  j["operator_weight_max"] = *std::max_element(operator_weight_.begin(), operator_weight_.end());
  if (limit.index >= 0) {  // where the step of the final state is set (io/step_limit.h, docs/outputs.md)
    nlohmann::json tags = nlohmann::json::array();
    for (NodeTag t : {NodeTag::base, NodeTag::top, NodeTag::lateral, NodeTag::axis})
      if (nodes_.has(static_cast<std::size_t>(limit.index), t)) tags.push_back(node_tag_name(t));
    j["step_limit"] = {{"particle", limit.index},
                       {"reference_position_m", std::vector<double>(limit.X.begin(), limit.X.begin() + dim)},
                       {"tags", tags},
                       {"operator_weight", limit.weight},
                       {"stretch_min", limit.stretch_min},
                       {"lagrangian_wave_speed_m_s", limit.wave_speed},
                       {"stable_dt_s", limit.stable_dt}};
  }
  j["kernel"] = scene_.sph.kernel;
  j["correction"] = scene_.sph.correction;
  j["passes"] = passes_;
  if (mms_) {
    j["manufactured"]["driven_particles"] = mms_driven_.size();
    j["manufactured"]["free_particles"] = mms_->free_count();
    j["manufactured"]["traction_faces"] = mms_->traction_faces();
    j["manufactured"]["driven_layer_m"] = scene_.manufactured.layer * kernel_.h();
    j["manufactured"]["stress_points"] = "free particles, weights V_a";
  }
  j["gradient_storage_bytes"] = grad_.bytes();
  io::finish_run(opt, "sph", j, loop, wall,
                 fmt::format("{:.1f} ns/particle-step, energy error {:.3e}, {}", loop.ns_per(n), rec->energy_error(),
                             rec->momentum_report()));
  return j;
}

}  // namespace sphfem::sph

namespace sphfem::sph {

template <int dim>
nlohmann::json run_sph_solid(const Scene& scene, const RunOptions& options)
{
  const NodeSet<dim> nodes = build_node_set<dim>(scene);
  const materials::SolidMaterial material = materials::make_solid_material(scene.material);
  return std::visit(
      [&](const auto& law) {
        using Law = std::decay_t<decltype(law)>;
        TotalLagrangianSolid<dim, Law> solver(scene, nodes, law);
        return solver.run(options);
      },
      material);
}

template nlohmann::json run_sph_solid<2>(const Scene&, const RunOptions&);
template nlohmann::json run_sph_solid<3>(const Scene&, const RunOptions&);
template class TotalLagrangianSolid<2, materials::NeoHookean>;
template class TotalLagrangianSolid<3, materials::NeoHookean>;
template class TotalLagrangianSolid<2, materials::J2Plasticity>;
template class TotalLagrangianSolid<3, materials::J2Plasticity>;

}  // namespace sphfem::sph
