// Relaxed glasses (src/problems/glass.cpp), checked by sums made here, not by
// the code's own density pass: a brute-force periodic kernel sum at a fixed h.
//
// Bounds. The start, a lattice shaken by half a spacing, is a random packing:
// its density scatter is about N_ngb^(-1/2), 10-17% for the 40-110
// neighbours here. A glass is what relaxation by pressure forces reaches: a
// packing with no direction, as uniform as the kernel's own discretisation
// error allows (well under 1% for these kernels). So the scatter must fall
// tenfold and below 1%, and no two particles may be closer than half a mean
// spacing: pressure forces keep neighbours apart, and a random packing has
// many pairs closer than that. The glass is checked with the kernels the
// scenes run with (the cubic spline and the quintic, at their default eta):
// it was relaxed with Wendland C4, so a scene's sums see it from outside.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sph/kernel.hpp"
#include "sph/problems.hpp"

namespace {

using namespace sph;

struct GlassCheck {
  double scatter = 0.0;  // rms of rho / mean - 1, brute force at fixed h
  double closest = 0.0;  // smallest separation, in mean spacings
  double min_x = 1.0, max_x = 0.0;
};

template <int D>
GlassCheck check(const VecArray<D>& x, const Kernel& kernel, double eta) {
  const Eigen::Index n = x.cols();
  const double spacing = std::pow(1.0 / static_cast<double>(n), 1.0 / D);
  const double h = eta * spacing;
  GlassCheck c;
  c.closest = 1e300;
  std::vector<double> rho(n, 0.0);
  for (Eigen::Index i = 0; i < n; ++i) {
    c.min_x = std::min(c.min_x, x.col(i).minCoeff());
    c.max_x = std::max(c.max_x, x.col(i).maxCoeff());
    for (Eigen::Index j = 0; j < n; ++j) {
      Vec<D> d = x.col(i) - x.col(j);
      for (int k = 0; k < D; ++k) d[k] -= std::round(d[k]);  // unit periodic box
      const double r = d.norm();
      rho[i] += kernel.W(r, h) / static_cast<double>(n);
      if (j != i) c.closest = std::min(c.closest, r / spacing);
    }
  }
  double mean = 0.0;
  for (double v : rho) mean += v / static_cast<double>(n);
  double sum = 0.0;
  for (double v : rho) sum += (v / mean - 1.0) * (v / mean - 1.0);
  c.scatter = std::sqrt(sum / static_cast<double>(n));
  return c;
}

template <int D>
void expect_glass(const std::string& kernel_name) {
  const Kernel kernel = Kernel::from_name(kernel_name, D);  // the sums' kernel
  const double eta = Kernel::default_eta(kernel_name, D);
  const int per_axis = glass_tile(D);
  const Glass<D> glass = relaxed_glass<D>(per_axis, 1);
  ASSERT_EQ(glass.positions.cols(), static_cast<Eigen::Index>(std::pow(per_axis, D)));
  const GlassCheck c = check<D>(glass.positions, kernel, eta);
  std::cout << "[glass " << D << "D " << kernel_name << "] " << glass.steps << " steps, scatter "
            << glass.initial_scatter << " -> " << glass.scatter << " (brute force " << c.scatter
            << "), closest pair " << c.closest << " spacings\n";
  EXPECT_LT(glass.scatter, 0.1 * glass.initial_scatter);
  EXPECT_LT(c.scatter, 0.01);
  EXPECT_GT(c.closest, 0.5);
  EXPECT_GE(c.min_x, 0.0);
  EXPECT_LT(c.max_x, 1.0);
  // The shaken start itself fails the spacing bound: the test can tell.
  GlassSettings none;
  none.max_steps = 0;
  const GlassCheck start = check<D>(relaxed_glass<D>(per_axis, 1, none).positions, kernel, eta);
  EXPECT_LT(start.closest, 0.5);
  EXPECT_GT(start.scatter, 0.05);
}

TEST(Glass, TwoDimensionalCubicSplineGlassIsUniformAndKeepsParticlesApart) {
  expect_glass<2>("cubic_spline");
}
TEST(Glass, TwoDimensionalQuinticGlassIsUniformAndKeepsParticlesApart) {
  expect_glass<2>("quintic_spline");
}
TEST(Glass, ThreeDimensionalCubicSplineGlassIsUniformAndKeepsParticlesApart) {
  expect_glass<3>("cubic_spline");
}
TEST(Glass, ThreeDimensionalQuinticGlassIsUniformAndKeepsParticlesApart) {
  expect_glass<3>("quintic_spline");
}

// The same seed gives the same glass, bit for bit (runs are reproducible);
// another seed gives another glass.
TEST(Glass, IsReproducibleFromItsSeed) {
  const auto a = relaxed_glass<2>(16, 7).positions;
  const auto b = relaxed_glass<2>(16, 7).positions;
  const auto c = relaxed_glass<2>(16, 8).positions;
  EXPECT_TRUE(a == b);
  EXPECT_FALSE(a == c);
}

// A glass lattice tiles the glass: each cell holds a scaled copy.
TEST(Glass, CrystalLatticeTilesTheGlassInEveryCell) {
  const VecArray<2> tile = relaxed_glass<2>(16, 1).positions;
  const Vec<2> lower(0.0, 0.0), upper(4.0, 2.0);
  const VecArray<2> x =
      crystal_lattice<2>(Lattice::glass, lower, upper, Eigen::Vector2i(2, 1), &tile);
  ASSERT_EQ(x.cols(), 2 * tile.cols());
  // Cells are 2 x 2: the second cell's points are the first's moved by (2, 0).
  for (Eigen::Index k = 0; k < tile.cols(); ++k) {
    EXPECT_NEAR(x(0, k), 2.0 * tile(0, k), 1e-12);
    EXPECT_NEAR(x(1, k), 2.0 * tile(1, k), 1e-12);
    EXPECT_NEAR(x(0, tile.cols() + k), 2.0 * tile(0, k) + 2.0, 1e-12);
    EXPECT_NEAR(x(1, tile.cols() + k), 2.0 * tile(1, k), 1e-12);
  }
  EXPECT_THROW(crystal_lattice<2>(Lattice::glass, lower, upper, Eigen::Vector2i(2, 1)),
               std::logic_error);
}

}  // namespace
