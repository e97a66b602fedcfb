// Frictionless rigid plane (scene.boundary.wall*): kinematic node-on-plane contact, the same
// constraint as the FE reference's rigid wall, applied to particles.
//
// After the drift x^{n+1} = x^n + dt v^{n+1/2} of Eq. (12), a particle with gap g = (x - p).n < 0
// (p a point of the plane, n its unit normal pointing into the body) is put back on the plane,
// x <- x - g n, and the normal component of v^{n+1/2} that points into the wall is removed,
// v <- v - min(v.n, 0) n. Tangential motion is free (frictionless), and a particle on the plane is
// released as soon as the internal forces give it v.n > 0 (unilateral: no adhesion).
// Bilateral variant (boundary.wall_contact = "bilateral", a study of cases/taylor_bar/README.md):
// the particles flagged `held` (the base face) are put on the plane and lose their normal velocity
// whatever its sign, x <- x - g n, v <- v - (v.n) n, so they slide on it but never leave it.
//
// Energy: the projection is equivalent to replacing v.n by -g^n/dt over the drift (the particle
// lands exactly on the plane) and then stopping it, so the wall only ever removes normal kinetic
// energy of particles moving into it (a perfectly inelastic impact of the contacting particle's
// mass) and never adds any. The loss is the normal kinetic energy of the particles that are
// stopped: at the first impact of a bar this is 1/2 m_layer v^2 of the lumped contact layer, O(h/L)
// of the kinetic energy, and it vanishes with refinement.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>

namespace sphfem::sph {

template <int dim>
class RigidWall {
 public:
  using Point = Eigen::Matrix<double, dim, 1>;

  /// point and normal as in the case file (3 components; 2-D uses x and y); normal into the body.
  RigidWall(const std::array<double, 3>& point, const std::array<double, 3>& normal)
  {
    for (int d = 0; d < dim; ++d) {
      p_[d] = point[d];
      n_[d] = normal[d];
    }
    const double len = n_.norm();
    if (!(len > 0.0)) throw std::invalid_argument("RigidWall: the normal has no in-plane component");
    n_ /= len;
  }

  /// Signed distance of x from the plane, positive on the body side.
  double gap(const Point& x) const { return (x - p_).dot(n_); }
  const Point& normal() const { return n_; }
  const Point& point() const { return p_; }

  /// Puts particles that crossed the plane back on it and removes their normal velocity into the
  /// wall (after the drift); particles with held[a] != 0 (when given) are kept on the plane
  /// (bilateral). Returns the number of particles it acted on.
  std::size_t enforce(std::vector<Point>& x, std::vector<Point>& v, const std::vector<char>* held = nullptr) const
  {
    const std::size_t n = x.size();
    const char* h = held ? held->data() : nullptr;
    std::size_t contacts = 0;
#pragma omp parallel for schedule(static) reduction(+ : contacts)
    for (std::size_t a = 0; a < n; ++a) contacts += enforce_at(x[a], v[a], h && h[a]);
    return contacts;
  }

  /// The same for one particle (the fused TL-SPH step calls it inside its drift loop); `held`:
  /// kept on the plane (bilateral). Returns whether it acted.
  bool enforce_at(Point& x, Point& v, bool held) const
  {
    const double g = gap(x);
    if (held) {
      x -= g * n_;
      v -= v.dot(n_) * n_;
      return true;
    }
    if (g >= 0.0) return false;
    x -= g * n_;
    // An axis-aligned plane (the usual case) lands the particle exactly on it; for an oblique
    // one the projection can leave a rounding-size gap < 0: step to the body side until it reads >= 0.
    double nudge = 4.0 * std::numeric_limits<double>::epsilon() *
                   (x.template lpNorm<Eigen::Infinity>() + p_.template lpNorm<Eigen::Infinity>());
    for (int it = 0; it < 60 && gap(x) < 0.0; ++it, nudge *= 2.0) x += nudge * n_;
    const double vn = v.dot(n_);
    if (vn < 0.0) v -= vn * n_;
    return true;
  }

  /// The contact's strain-increment rate (sph/stable_step.h, "strain increment"): a particle at
  /// gap g >= 0 approaching the plane with normal speed u = -v.n > 0 reaches it within a step dt
  /// when u dt > g, and the wall then stops it inside that step, imposing on its support a
  /// compression of about (u dt - g) / dx. Keeping that at most epsilon needs dt <= (g + epsilon dx) / u:
  /// this returns u / (g + epsilon_dx), 0 for a particle moving away or sliding. A state-based
  /// step cannot see an impact before it happens (at F = I the step is the undeformed body's).
  double contact_rate(const Point& x, const Point& v, double epsilon_dx) const
  {
    const double u = -v.dot(n_);
    return u > 0.0 ? u / (std::max(0.0, gap(x)) + epsilon_dx) : 0.0;
  }

 private:
  Point p_ = Point::Zero(), n_ = Point::Zero();
};

}  // namespace sphfem::sph
