// The shared node set: volumes sum to the solid volume within the mesh's geometric error, the
// tags are where they should be, and every cell is positively oriented (issue 2).
#include <gtest/gtest.h>

#include <cmath>

#include "cases/node_set.h"

using namespace sphfem;

TEST(NodeSet, BoxVolumesSumToBoxVolumeExactly)
{
  const auto ns = make_box<3>(Eigen::Vector3d(0.1, -0.2, 0.3), Eigen::Vector3d(1.0, 2.0, 0.5), 0.1);
  EXPECT_NEAR(ns.total_volume(), 1.0, 1e-13);  // exact quadrature of a polynomial, round-off only
  EXPECT_EQ(ns.size(), 11u * 21u * 6u);
  EXPECT_EQ(ns.cells.size(), 10u * 20u * 5u);
  // Interior node volume = dx^3, face node = dx^3 / 2.
  EXPECT_NEAR(ns.volume[1 + 11 * (1 + 21 * 1)], 1e-3, 1e-16);
  EXPECT_NEAR(ns.volume[1 + 11 * (0 + 21 * 1)], 0.5e-3, 1e-16);
  std::size_t base = 0, top = 0;
  for (std::size_t i = 0; i < ns.size(); ++i) {
    base += ns.has(i, NodeTag::base);
    top += ns.has(i, NodeTag::top);
    if (ns.has(i, NodeTag::base)) {
      EXPECT_DOUBLE_EQ(ns.X[i].y(), -0.2);
    }
  }
  EXPECT_EQ(base, 11u * 6u);
  EXPECT_EQ(top, 11u * 6u);
}

TEST(NodeSet, CylinderVolumeIsTheInscribedPolygonPrism)
{
  // The outer ring of the butterfly mesh has its 4n nodes on the circle and straight cell edges,
  // so the section is exactly the inscribed regular 4n-gon: V = L N/2 R^2 sin(2 pi/N), N = 4n, and
  // the relative error 1 - sin(t)/t, t = 2 pi/N, falls as O(spacing^2).
  const double R = 0.32, L = 3.24, exact = M_PI * R * R * L;
  const double spacing[3] = {0.08, 0.04, 0.02};
  const int n[3] = {4, 8, 16};  // round(R / spacing), even
  double err[3];
  for (int k = 0; k < 3; ++k) {
    const auto ns = make_cylinder(R, L, spacing[k]);
    const double t = 2.0 * M_PI / (4 * n[k]);
    EXPECT_NEAR(ns.total_volume(), L * 0.5 * (4 * n[k]) * R * R * std::sin(t), 1e-12 * exact);  // round-off
    err[k] = std::abs(ns.total_volume() - exact) / exact;
  }
  EXPECT_NEAR(std::log2(err[0] / err[1]), 2.0, 0.05);  // (1 - sin t / t) ~ t^2 / 6
  EXPECT_NEAR(std::log2(err[1] / err[2]), 2.0, 0.05);
}

TEST(NodeSet, CylinderTagsAndSymmetry)
{
  const double R = 0.32, L = 3.24;
  const auto ns = make_cylinder(R, L, 0.08);
  std::size_t axis_top = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < ns.size(); ++i) {
    const auto& X = ns.X[i];
    const double r = std::hypot(X.x(), X.z());
    if (ns.has(i, NodeTag::lateral)) {
      EXPECT_NEAR(r, R, 1e-14);
    }
    if (ns.has(i, NodeTag::base)) {
      EXPECT_NEAR(X.y(), 0.0, 1e-15);
    }
    if (ns.has(i, NodeTag::top)) {
      EXPECT_NEAR(X.y(), L, 1e-14);
    }
    if (ns.has(i, NodeTag::axis)) {
      EXPECT_LT(r, 1e-14);
    }
    axis_top += ns.has(i, NodeTag::axis) && ns.has(i, NodeTag::top);
    EXPECT_LE(r, R + 1e-14);
    centroid += ns.volume[i] * X;
  }
  centroid /= ns.total_volume();
  EXPECT_EQ(axis_top, 1u);
  EXPECT_NEAR(centroid.x(), 0.0, 1e-12);  // the mesh is symmetric about the axis
  EXPECT_NEAR(centroid.z(), 0.0, 1e-12);
  EXPECT_NEAR(centroid.y(), 0.5 * L, 1e-12);
}

TEST(NodeSet, InvertedCellIsRejectedWithItsIndex)
{
  auto ns = make_box<2>(Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1), 0.5);
  std::swap(ns.cells[2][0], ns.cells[2][1]);
  try {
    ns.finalise();
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cell 2"), std::string::npos) << e.what();
  }
}
