// A run that fails stops with a message naming what and where, writes a
// diagnostic snapshot, and keeps the snapshots written before intact.
#include <gtest/gtest.h>

#include "../support/scene_runner.hpp"
#include "sph/right_hand_side.hpp"
#include "sph/snapshot.hpp"

namespace {

using namespace sph;
using namespace sph::testing_support;

TEST(Failure, TimeStepCollapseWritesADiagnosticSnapshot) {
  // A floor above the CFL step makes the first step a "collapse".
  const Scene scene = named_scene("sod", {"problem.resolution=80", "time.dt_floor=0.01"});
  TempFolder out("failure_collapse");
  try {
    run_in(scene, out.path());
    FAIL() << "the run should have stopped";
  } catch (const StateError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("time-step collapse"), std::string::npos) << message;
    EXPECT_NE(message.find("step 1"), std::string::npos) << message;
  }
  EXPECT_TRUE(std::filesystem::exists(out.path() / "failure.h5"));
  const Snapshot<1> initial = read_snapshot<1>(out.path() / "snapshot_0000.h5");
  EXPECT_EQ(initial.info.time, 0.0);
}

TEST(Failure, NonPhysicalStateNamesTheParticleStepAndTime) {
  Domain<1> domain;
  Particles<1> p(4);
  for (int i = 0; i < 4; ++i) {
    p.position(0, i) = 0.125 + 0.25 * i;
    p.mass[i] = 0.25;
    p.id[i] = 100 + i;
    p.density[i] = 1.0;
    p.internal_energy[i] = 1.0;
  }
  p.internal_energy[2] = std::nan("");
  RightHandSide<1> rhs(domain, Kernel::from_name("cubic_spline", 1), DensitySettings{},
                       EquationOfState{}, EffectSettings{});
  try {
    rhs.check_state(p, 0.25, 17);
    FAIL() << "NaN internal energy not caught";
  } catch (const StateError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("internal energy"), std::string::npos) << message;
    EXPECT_NE(message.find("particle 102"), std::string::npos) << message;
    EXPECT_NE(message.find("step 17"), std::string::npos) << message;
    EXPECT_NE(message.find("time 0.25"), std::string::npos) << message;
  }
  p.internal_energy[2] = 1.0;
  p.density[1] = -1.0;
  EXPECT_THROW(rhs.check_state(p, 0.0, 0), StateError);
}

TEST(Failure, ParticleLeavingAnOpenBoxIsNamed) {
  Domain<1> domain;
  domain.boundary[0] = Boundary::open;
  Particles<1> p(2);
  p.position(0, 0) = 0.5;
  p.position(0, 1) = 1.5;
  p.density.setOnes();
  p.internal_energy.setOnes();
  p.id << 7, 8;
  RightHandSide<1> rhs(domain, Kernel::from_name("cubic_spline", 1), DensitySettings{},
                       EquationOfState{}, EffectSettings{});
  try {
    rhs.check_state(p, 1.0, 3);
    FAIL();
  } catch (const StateError& e) {
    EXPECT_NE(std::string(e.what()).find("outside the open box"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("particle 8"), std::string::npos);
  }
}

}  // namespace
