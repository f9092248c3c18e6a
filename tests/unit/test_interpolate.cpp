// interpolate.hpp: maps made with the run's kernel reproduce a uniform
// density, conserve mass across periodic edges, and slice 3D boxes.
#include <gtest/gtest.h>

#include <cmath>

#include "../support/messages.hpp"
#include "sph/config.hpp"
#include "sph/interpolate.hpp"

namespace {

template <int D>
sph::Particles<D> lattice(int per_axis, double density, double eta) {
  const int n = static_cast<int>(std::pow(per_axis, D));
  sph::Particles<D> p(n);
  const double spacing = 1.0 / per_axis;
  for (int i = 0; i < n; ++i) {
    int rest = i;
    for (int k = 0; k < D; ++k) {
      p.position(k, i) = (rest % per_axis + 0.5) * spacing;
      rest /= per_axis;
    }
    p.mass[i] = density / n;
    p.density[i] = density;
    p.pressure[i] = 3.0;
    p.smoothing_length[i] = eta * spacing;
  }
  return p;
}

template <int D>
sph::PixelMap map_of(const sph::Particles<D>& p, const char* kernel, const char* field, int pixels,
                     double z = NAN) {
  return sph::interpolate_map<D>(p, sph::Domain<D>{}, sph::Kernel::from_name(kernel, D), field,
                                 pixels, z);
}

TEST(InterpolateMap, UniformLatticeIn2DIsFlatInEveryField) {
  const auto p = lattice<2>(16, 2.0, 1.2);
  const sph::PixelMap rho = map_of<2>(p, "cubic_spline", "density", 40);
  ASSERT_EQ(rho.nx, 40);
  ASSERT_EQ(rho.ny, 40);
  for (double v : rho.values) EXPECT_NEAR(v, 2.0, 0.02);
  const sph::PixelMap pressure = map_of<2>(p, "cubic_spline", "pressure", 40);
  for (double v : pressure.values) EXPECT_NEAR(v, 3.0, 0.03);
}

// One particle on a periodic corner: its mass, summed over the pixels,
// is all there, split over the four corners of the map.
TEST(InterpolateMap, MassIsConservedAcrossPeriodicEdges) {
  sph::Particles<2> p(1);
  p.position.col(0) << 0.01, 0.99;
  p.mass[0] = 0.7;
  p.density[0] = 1.0;
  p.smoothing_length[0] = 0.1;
  const sph::PixelMap map = map_of<2>(p, "wendland_c4", "density", 200);
  double mass = 0;
  for (double v : map.values) mass += v / (200.0 * 200.0);
  EXPECT_NEAR(mass, 0.7, 0.7e-3);
  EXPECT_GT(map.values[0], 0.0);                // (0, 0) corner
  EXPECT_GT(map.values[199], 0.0);              // (1, 0) corner
  EXPECT_GT(map.values[199 * 200 + 199], 0.0);  // (1, 1) corner
}

TEST(InterpolateMap, SliceOf3DLatticeIsFlatAndOutsideSliceIsRefused) {
  const auto p = lattice<3>(10, 1.0, 1.2);
  const sph::PixelMap mid = map_of<3>(p, "quintic_spline", "density", 25);
  EXPECT_DOUBLE_EQ(mid.slice_z, 0.5);
  for (double v : mid.values) EXPECT_NEAR(v, 1.0, 0.01);
  const std::string message = sph::testing_support::config_error_of(
      [&] { map_of<3>(p, "quintic_spline", "density", 25, 1.5); });
  EXPECT_TRUE(sph::testing_support::contains(message, "z = 1.5")) << message;
  EXPECT_TRUE(sph::testing_support::contains(message, "[0, 1]")) << message;
}

TEST(InterpolateMap, UnknownFieldNamesTheKnownOnes) {
  const auto p = lattice<2>(4, 1.0, 1.2);
  const std::string message =
      sph::testing_support::config_error_of([&] { map_of<2>(p, "cubic_spline", "colour", 10); });
  EXPECT_TRUE(sph::testing_support::contains(message, "'colour'")) << message;
  EXPECT_TRUE(sph::testing_support::contains(message, "internal_energy")) << message;
}

}  // namespace
