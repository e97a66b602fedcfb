// Verlet lists against brute force (rows sorted before comparing, as in Cabana's tests), with and
// without periodic axes; boundary rows kept only next to the fluid; Morton reordering (issue 6, item 3).
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include <omp.h>

#include "sph/fluid/neighbour_list.h"

using namespace sphfem::sph;
using namespace sphfem::sph::fluid;

namespace {

template <int dim>
std::vector<Eigen::Matrix<double, dim, 1>> cloud(std::size_t n, double size, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, size);
  std::vector<Eigen::Matrix<double, dim, 1>> x(n);
  for (auto& p : x)
    for (int d = 0; d < dim; ++d) p[d] = u(rng);
  return x;
}

std::vector<std::int32_t> sorted_row(const NeighbourRows& r, std::size_t i)
{
  std::vector<std::int32_t> v(r.index.begin() + r.offset[i], r.index.begin() + r.offset[i + 1]);
  std::sort(v.begin(), v.end());
  return v;
}

template <int dim>
void check_against_brute_force(const std::array<bool, dim>& periodic)
{
  PeriodicBox<dim> box;
  box.periodic = periodic;
  box.lower.setZero();
  box.length.setConstant(1.0);
  auto x = cloud<dim>(dim == 2 ? 600 : 900, 1.0, 7);
  for (auto& p : x) box.wrap(p);
  const double radius = dim == 2 ? 0.11 : 0.21;
  NeighbourList<dim> list;
  list.build(x, radius, box, x.size());
  const NeighbourRows ref = brute_force_neighbours<dim>(x, radius, box);
  ASSERT_EQ(list.rows().rows(), x.size());
  for (std::size_t i = 0; i < x.size(); ++i) ASSERT_EQ(sorted_row(list.rows(), i), sorted_row(ref, i)) << i;
  // Rebuilding into the same object gives the same rows (persistent work arrays).
  list.build(x, radius, box, x.size());
  for (std::size_t i = 0; i < x.size(); i += 37) EXPECT_EQ(sorted_row(list.rows(), i), sorted_row(ref, i));
}

}  // namespace

TEST(FluidNeighbourList, MatchesBruteForce2D)
{
  check_against_brute_force<2>({false, false});
  check_against_brute_force<2>({true, false});
  check_against_brute_force<2>({true, true});
}

TEST(FluidNeighbourList, MatchesBruteForce3D)
{
  check_against_brute_force<3>({false, false, false});
  check_against_brute_force<3>({true, false, true});
  check_against_brute_force<3>({true, true, true});
}

TEST(FluidNeighbourList, PeriodicCellsFewerThanThree)
{
  // Periodic length between 2 and 3 radii: two cells per axis, no pair counted twice.
  PeriodicBox<2> box;
  box.periodic = {true, true};
  box.lower.setZero();
  box.length.setConstant(1.0);
  auto x = cloud<2>(300, 1.0, 3);
  NeighbourList<2> list;
  list.build(x, 0.45, box, x.size());
  const NeighbourRows ref = brute_force_neighbours<2>(x, 0.45, box);
  for (std::size_t i = 0; i < x.size(); ++i) ASSERT_EQ(sorted_row(list.rows(), i), sorted_row(ref, i));
  EXPECT_THROW(list.build(x, 0.55, box, x.size()), std::runtime_error);  // minimum image ambiguous
}

TEST(FluidNeighbourList, BoundaryRowsOnlyNextToTheFluid)
{
  // Particles [0, 200) "fluid" in the left half, [200, 800) "boundary" everywhere.
  auto x = cloud<2>(800, 1.0, 11);
  for (std::size_t i = 0; i < 200; ++i) x[i][0] *= 0.5;
  PeriodicBox<2> box;
  NeighbourList<2> list;
  const double radius = 0.08;
  list.build(x, radius, box, 200);
  const NeighbourRows ref = brute_force_neighbours<2>(x, radius, box);
  std::size_t empty = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const auto r = sorted_row(ref, i);
    const bool has_fluid = std::any_of(r.begin(), r.end(), [](std::int32_t j) { return j < 200; });
    if (i < 200 || has_fluid)
      ASSERT_EQ(sorted_row(list.rows(), i), r) << i;
    else {
      ASSERT_EQ(list.rows().row_size(i), 0u) << i;
      ++empty;
    }
  }
  EXPECT_GT(empty, 100u);  // the right half of the boundary has no fluid neighbour
}

// The rows are split between threads by work (fluid rows, boundary rows next to the fluid); the
// list must not depend on the split: 1, 2, 3 and 5 threads build the same rows, in the same order.
TEST(FluidNeighbourList, SameRowsForAnyThreadCount)
{
  auto x = cloud<3>(3000, 1.0, 5);
  for (std::size_t i = 0; i < 600; ++i) x[i][0] *= 0.3;  // "fluid" [0, 600) in a slab, boundary everywhere
  PeriodicBox<3> box;
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  NeighbourList<3> one;
  one.build(x, 0.12, box, 600);
  for (int threads : {2, 3, 5}) {
    omp_set_num_threads(threads);
    NeighbourList<3> many;
    many.build(x, 0.12, box, 600);
    EXPECT_EQ(many.rows().offset, one.rows().offset) << threads << " threads";
    EXPECT_EQ(many.rows().index, one.rows().index) << threads << " threads";
  }
  omp_set_num_threads(saved);
  EXPECT_GT(one.rows().index.size(), 0u);
}

TEST(FluidNeighbourList, WrapAndMinimumImage)
{
  PeriodicBox<3> box;
  box.periodic = {true, false, true};
  box.lower = Eigen::Vector3d(-1.0, 0.0, 2.0);
  box.length = Eigen::Vector3d(2.0, 5.0, 1.0);
  Eigen::Vector3d p(3.5, 7.0, 1.75);
  const Eigen::Vector3d shift = box.wrap(p);
  EXPECT_NEAR(p[0], -0.5, 1e-14);
  EXPECT_EQ(p[1], 7.0);  // not periodic
  EXPECT_NEAR(p[2], 2.75, 1e-14);
  EXPECT_NEAR(shift[0], -4.0, 1e-14);
  EXPECT_NEAR(shift[2], 1.0, 1e-14);
  Eigen::Vector3d d(1.9, 3.0, -0.6);
  box.minimum_image(d);
  EXPECT_NEAR(d[0], -0.1, 1e-14);
  EXPECT_EQ(d[1], 3.0);
  EXPECT_NEAR(d[2], 0.4, 1e-14);
}

TEST(FluidMortonOrder, IsAPermutationThatImprovesLocality)
{
  auto x = cloud<3>(4000, 1.0, 5);
  std::vector<std::int32_t> perm = morton_order<3>(x, 0, 3000, 0.05);
  std::vector<std::int32_t> sorted = perm;
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::int32_t> iota(x.size());
  std::iota(iota.begin(), iota.end(), 0);
  ASSERT_EQ(sorted, iota);
  for (std::size_t i = 3000; i < x.size(); ++i) EXPECT_EQ(perm[i], static_cast<std::int32_t>(i));
  // Mean index distance of neighbour pairs: random order ~ N/3; Morton order much smaller.
  auto mean_gap = [&](const std::vector<Eigen::Vector3d>& y) {
    NeighbourList<3> list;
    list.build(y, 0.06, PeriodicBox<3>{}, y.size());
    double s = 0;
    for (std::size_t i = 0; i < y.size(); ++i)
      for (auto k = list.rows().offset[i]; k < list.rows().offset[i + 1]; ++k)
        s += std::abs(static_cast<double>(list.rows().index[k]) - static_cast<double>(i));
    return s / static_cast<double>(list.rows().index.size());
  };
  std::vector<Eigen::Vector3d> y(3000);
  for (std::size_t i = 0; i < 3000; ++i) y[i] = x[perm[i]];
  std::vector<Eigen::Vector3d> z(x.begin(), x.begin() + 3000);
  EXPECT_LT(mean_gap(y), 0.2 * mean_gap(z));
}

// BoundaryRows::partners_only: the fluid rows are those of all_neighbours, and a kept boundary row is
// the all_neighbours row with its boundary particles left out, in the same order (the wall pass sums
// over it in that order); at 1 and 3 threads.
TEST(FluidNeighbourList, PartnersOnlyBoundaryRows)
{
  auto x = cloud<3>(3000, 1.0, 7);
  for (std::size_t i = 0; i < 600; ++i) x[i][0] *= 0.3;  // "fluid" [0, 600) in a slab, boundary everywhere
  PeriodicBox<3> box;
  const int saved = omp_get_max_threads();
  for (int threads : {1, 3}) {
    omp_set_num_threads(threads);
    NeighbourList<3> all, partners;
    all.build(x, 0.12, box, 600, BoundaryRows::all_neighbours);
    partners.build(x, 0.12, box, 600, BoundaryRows::partners_only);
    EXPECT_EQ(partners.boundary_rows(), BoundaryRows::partners_only);
    std::size_t kept = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const auto& ra = all.rows();
      std::vector<std::int32_t> expected(ra.index.begin() + ra.offset[i], ra.index.begin() + ra.offset[i + 1]);
      if (i >= 600)
        expected.erase(std::remove_if(expected.begin(), expected.end(), [](std::int32_t j) { return j >= 600; }),
                       expected.end());
      const auto& rp = partners.rows();
      const std::vector<std::int32_t> got(rp.index.begin() + rp.offset[i], rp.index.begin() + rp.offset[i + 1]);
      ASSERT_EQ(got, expected) << i << " (" << threads << " threads)";
      kept += i >= 600 && !got.empty();
    }
    EXPECT_GT(kept, 100u) << threads;  // boundary particles next to the slab
  }
  omp_set_num_threads(saved);
}
