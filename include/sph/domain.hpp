// The simulation box: bounds and, per axis, a periodic or open boundary.
// Owns the minimum-image convention. A Domain is a value: a future MPI rank
// can own one for its sub-box.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <limits>
#include <string>

namespace sph {

enum class Boundary { periodic, open };

template <int D>
struct Domain {
  Eigen::Matrix<double, D, 1> lower = Eigen::Matrix<double, D, 1>::Zero();
  Eigen::Matrix<double, D, 1> upper = Eigen::Matrix<double, D, 1>::Ones();
  std::array<Boundary, D> boundary{};  // value-initialised: periodic

  Eigen::Matrix<double, D, 1> size() const { return upper - lower; }
  bool periodic(int axis) const { return boundary[axis] == Boundary::periodic; }
  bool any_periodic() const {
    for (int k = 0; k < D; ++k)
      if (periodic(k)) return true;
    return false;
  }

  // r_a - r_b, wrapped to the nearest image on periodic axes. Written so that
  // separation(a, b) == -separation(b, a) bit for bit: pair forces stay
  // exactly antisymmetric.
  Eigen::Matrix<double, D, 1> separation(const Eigen::Matrix<double, D, 1>& a,
                                         const Eigen::Matrix<double, D, 1>& b) const;

  // Put a position back into the box on periodic axes.
  void wrap(Eigen::Ref<Eigen::Matrix<double, D, 1>> x) const {
    for (int k = 0; k < D; ++k) {
      if (!periodic(k)) continue;
      const double length = upper[k] - lower[k];
      x[k] -= length * std::floor((x[k] - lower[k]) / length);
      if (x[k] >= upper[k]) x[k] = lower[k];  // floor rounding at the top edge
    }
  }

  bool contains(const Eigen::Matrix<double, D, 1>& x) const {
    for (int k = 0; k < D; ++k)
      if (!periodic(k) && (x[k] < lower[k] || x[k] > upper[k])) return false;
    return true;
  }
};

// The minimum-image rule, with the box's lengths computed once: the pair
// loops keep one and apply it per component inside vector loops. Positions
// are kept inside the box, so one shift of a box length suffices; the
// comparisons are selects (not std::round, a libm call, nor branches).
template <int D>
struct MinimumImage {
  std::array<double, D> length{};
  std::array<double, D> half{};  // half the length; +inf on an open axis (never shifted)

  explicit MinimumImage(const Domain<D>& domain) {
    for (int k = 0; k < D; ++k) {
      length[k] = domain.upper[k] - domain.lower[k];
      half[k] = domain.periodic(k) ? 0.5 * length[k] : std::numeric_limits<double>::infinity();
    }
  }
  // Component k of a difference of positions, wrapped. Written as one
  // subtraction of a selected shift (d - (-L) is d + L exactly) so that loops
  // calling it vectorise; nested selects of d - L, d + L and d did not.
  double operator()(double d, int k) const { return wrap(d, half[k], length[k]); }
  // The same with the axis's half and length in hand (hoisted out of a loop).
  static double wrap(double d, double half, double length) {
    const double shift = d > half ? length : (d < -half ? -length : 0.0);
    return d - shift;
  }
};

template <int D>
Eigen::Matrix<double, D, 1> Domain<D>::separation(const Eigen::Matrix<double, D, 1>& a,
                                                  const Eigen::Matrix<double, D, 1>& b) const {
  const MinimumImage<D> image(*this);
  Eigen::Matrix<double, D, 1> d;
  for (int k = 0; k < D; ++k) d[k] = image(a[k] - b[k], k);
  return d;
}

}  // namespace sph
