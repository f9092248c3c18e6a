// A run restarted from one of its snapshots ends bit for bit where the
// uninterrupted run ends (leapfrog with a fixed step count).
#include <gtest/gtest.h>

#include <fstream>

#include "../support/scene_runner.hpp"
#include "sph/right_hand_side.hpp"
#include "sph/snapshot.hpp"

namespace {

using namespace sph;
using namespace sph::testing_support;

TEST(Restart, LeapfrogContinuesBitForBit) {
  const std::vector<std::string> overrides{"problem.resolution=200", "time.end=0.06",
                                           "output.every=0.02", "integrator.fixed_dt=0.0005"};
  const Scene scene = named_scene("sod", overrides);
  TempFolder whole("restart_whole"), part("restart_part");
  const RunResult uninterrupted = run_in(scene, whole.path());
  ASSERT_EQ(uninterrupted.snapshots.size(), 4u);
  const RunResult resumed = run_in(scene, part.path(), uninterrupted.snapshots[1]);
  ASSERT_FALSE(resumed.snapshots.empty());
  const Snapshot<1> a = read_snapshot<1>(uninterrupted.snapshots.back());
  const Snapshot<1> b = read_snapshot<1>(resumed.snapshots.back());
  EXPECT_EQ(a.info.time, b.info.time);
  EXPECT_EQ(a.info.step, b.info.step);
  EXPECT_TRUE(a.particles.position == b.particles.position);
  EXPECT_TRUE(a.particles.velocity == b.particles.velocity);
  EXPECT_TRUE(a.particles.internal_energy == b.particles.internal_energy);
  EXPECT_TRUE(a.particles.density == b.particles.density);
  EXPECT_TRUE(a.particles.smoothing_length == b.particles.smoothing_length);
  EXPECT_EQ(resumed.snapshots.back().filename(), uninterrupted.snapshots.back().filename());
}

TEST(Restart, WithTheSwitchesAndAdaptiveSteps) {
  // Each switch carries state between steps (α_i; for Cullen & Dehnen also
  // the last ∇·v; α_u,i): the snapshot stores it, so the continuation is bit
  // for bit.
  const std::vector<std::vector<std::string>> switches{
      {"effects.artificial_viscosity.switch=morris_monaghan"},
      {"effects.artificial_viscosity.switch=cullen_dehnen",
       "effects.artificial_conductivity.switch=price_2008"}};
  for (const auto& chosen : switches) {
    std::vector<std::string> overrides{"problem.resolution=200", "time.end=0.06",
                                       "output.every=0.03"};
    overrides.insert(overrides.end(), chosen.begin(), chosen.end());
    const Scene scene = named_scene("sod", overrides);
    const auto [a, b] = uninterrupted_and_resumed<1>(scene, "restart_switch");
    EXPECT_TRUE(a.particles.position == b.particles.position) << chosen[0];
    EXPECT_TRUE(a.particles.internal_energy == b.particles.internal_energy) << chosen[0];
    EXPECT_TRUE(a.particles.alpha == b.particles.alpha) << chosen[0];
    EXPECT_EQ(a.particles.alpha.size(), a.particles.size());
    EXPECT_TRUE(a.particles.alpha_u == b.particles.alpha_u) << chosen[0];
  }
}

// Pressure-energy SPH keeps no state of its own (P̄ is a kernel sum of the
// particles' u), so a continuation from its snapshot is bit for bit too.
TEST(Restart, PressureEnergyContinuesBitForBit) {
  const Scene scene =
      named_scene("sod", {"problem.resolution=200", "time.end=0.06", "output.every=0.03",
                          "density.formulation=\"pressure_energy\""});
  const auto [a, b] = uninterrupted_and_resumed<1>(scene, "restart_pe");
  EXPECT_TRUE(a.particles.position == b.particles.position);
  EXPECT_TRUE(a.particles.velocity == b.particles.velocity);
  EXPECT_TRUE(a.particles.internal_energy == b.particles.internal_energy);
  EXPECT_TRUE(a.particles.pressure == b.particles.pressure);
}

TEST(Restart, RefusesASnapshotOfAnotherDimension) {
  const Scene one_d = named_scene("sod", {"problem.resolution=80", "time.end=0.01"});
  TempFolder first("restart_dim_a"), second("restart_dim_b");
  const RunResult r = run_in(one_d, first.path());
  const Scene two_d = named_scene("sod", {"problem.dimension=2", "problem.resolution=48"});
  EXPECT_THROW(run_in(two_d, second.path(), r.snapshots.back()), ConfigError);
  EXPECT_FALSE(std::filesystem::exists(second.path()));
}

}  // namespace

namespace {

using namespace sph;
using namespace sph::testing_support;

TEST(Restart, InItsOwnFolderKeepsTheEarlierOutputs) {
  const Scene scene =
      named_scene("sod", {"problem.resolution=80", "time.end=0.04", "output.every=0.01"});
  TempFolder out("restart_in_place");
  const RunResult first = run_in(scene, out.path());
  ASSERT_EQ(first.snapshots.size(), 5u);
  const auto rows = [&] {
    std::ifstream in(out.path() / "statistics.csv");
    int n = 0;
    for (std::string line; std::getline(in, line);) ++n;
    return n;
  };
  const int rows_before = rows();
  // Continue from snapshot 2 in the same folder (run_in passes --overwrite).
  const RunResult second = run_in(scene, out.path(), out.path() / "snapshot_0002.h5");
  EXPECT_TRUE(std::filesystem::exists(out.path() / "snapshot_0001.h5"));
  EXPECT_TRUE(std::filesystem::exists(out.path() / "snapshot_0002.h5"));
  EXPECT_TRUE(std::filesystem::exists(out.path() / "snapshot_0004.h5"));
  EXPECT_EQ(rows(), rows_before);  // the same rows again: none lost, none repeated
  EXPECT_EQ(second.snapshots.back().filename(), "snapshot_0004.h5");
}

TEST(Restart, RefusesTheDiagnosticSnapshotOfAFailedRun) {
  const Scene failing = named_scene("sod", {"problem.resolution=80", "time.dt_floor=0.01"});
  TempFolder out("restart_failure"), again("restart_failure_again");
  EXPECT_THROW(run_in(failing, out.path()), StateError);
  ASSERT_TRUE(std::filesystem::exists(out.path() / "failure.h5"));
  const Scene scene = named_scene("sod", {"problem.resolution=80"});
  EXPECT_THROW(run_in(scene, again.path(), out.path() / "failure.h5"), ConfigError);
}

}  // namespace
