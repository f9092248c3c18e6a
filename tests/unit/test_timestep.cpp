// The time-step module (include/sph/timestep.hpp): each particle's step is
// the smaller of its Courant and force steps, and the global step is their
// minimum.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "sph/timestep.hpp"

namespace {

using namespace sph;

Particles<2> three_particles() {
  Particles<2> p(3);
  p.smoothing_length << 0.1, 0.2, 0.4;
  p.signal_velocity << 2.0, 1.0, 0.0;        // the last has no signal speed
  p.acceleration.col(0) = Vec<2>(3.0, 4.0);  // |a| = 5
  p.acceleration.col(1) = Vec<2>(0.0, 0.0);  // no force criterion
  p.acceleration.col(2) = Vec<2>(0.0, 0.1);
  return p;
}

TEST(TimeStep, EachParticleTakesTheSmallerOfItsCourantAndForceSteps) {
  const Particles<2> p = three_particles();
  const TimeStepSettings s{0.3, 0.25};
  const ScalarArray dt = particle_time_steps(p, s);
  // Particle 0: Courant 0.3·0.1/2 = 0.015, force 0.25·sqrt(0.1/5) = 0.0354.
  EXPECT_DOUBLE_EQ(dt[0], 0.3 * 0.1 / 2.0);
  // Particle 1: no acceleration, so only the Courant step 0.3·0.2/1.
  EXPECT_DOUBLE_EQ(dt[1], 0.3 * 0.2 / 1.0);
  // Particle 2: no signal speed, so only the force step 0.25·sqrt(0.4/0.1).
  EXPECT_DOUBLE_EQ(dt[2], 0.25 * std::sqrt(0.4 / 0.1));
  // A larger force factor makes the force step of particle 0 the larger one
  // still; a tiny one makes it the limit.
  EXPECT_DOUBLE_EQ(particle_time_step(p, 0, {0.3, 0.01}), 0.01 * std::sqrt(0.1 / 5.0));
}

TEST(TimeStep, TheGlobalStepIsTheSmallestParticleStep) {
  const Particles<2> p = three_particles();
  const TimeStepSettings s{0.3, 0.25};
  EXPECT_EQ(global_time_step(p, s), particle_time_steps(p, s).minCoeff());
  EXPECT_DOUBLE_EQ(global_time_step(p, s), 0.015);
}

TEST(TimeStep, NothingToLimitIsAnInfiniteStep) {
  Particles<1> p(2);
  p.smoothing_length.setConstant(0.1);
  EXPECT_EQ(global_time_step(p, TimeStepSettings{}), std::numeric_limits<double>::infinity());
}

}  // namespace
