#include <gtest/gtest.h>
#include "sph/kernel.hpp"
#include <numbers>
TEST(KernelSmoke, CubicSpline3DNormalisationIsOneOverPi) {
  EXPECT_NEAR(sph::Kernel::from_name("cubic_spline", 3).normalisation(), 1.0 / std::numbers::pi, 1e-14);
}
