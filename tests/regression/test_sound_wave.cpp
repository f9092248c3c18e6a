// problems/sound_wave.toml: after one period the linear wave is back in
// place, and `sph compare`'s exact solution agrees with the particles to a
// small fraction of the amplitude.
#include <gtest/gtest.h>

#include <set>

#include "../support/scene_runner.hpp"
#include "sph/problems.hpp"
#include "sph/registry.hpp"

namespace {

using namespace sph;
using namespace sph::testing_support;

TEST(SoundWaveScene, MatchesTheExactWaveAfterOnePeriod) {
  const Scene scene = named_scene("sound_wave", {"output.every=0"});
  ASSERT_EQ(scene.generator, "sound_wave");
  TempFolder out("sound_wave_scene");
  const RunResult r = run_in(scene, out.path());
  const double amplitude = scene.config.real("problem.amplitude");
  EXPECT_DOUBLE_EQ(r.end_time, 1.0);
  // Measured 9.8e-7 and 1.6% at resolution 64 with the quintic spline (eta 1.05).
  EXPECT_LT(metric(r, "L1_density"), 0.03 * amplitude);
  EXPECT_LT(metric(r, "L1_velocity_relative"), 0.03);
  EXPECT_LT(r.energy_error, 1e-10);
  // `sph compare` on the snapshot measures the same error as the run did.
  const SnapshotComparison again = compare_snapshot(out.path() / "snapshot_0001.h5");
  ASSERT_TRUE(again.comparison);
  EXPECT_DOUBLE_EQ(again.time, 1.0);
  EXPECT_DOUBLE_EQ(again.comparison->metrics.front().value, metric(r, "L1_density"));
}

// Every generator but "file" (whose scenes are docs/examples/, for files
// the user brings) has a scene in problems/.
TEST(Scenes, EveryGeneratorHasAScene) {
  std::set<std::string> used;
  for (const auto& entry : std::filesystem::directory_iterator(problems_directory()))
    if (entry.path().extension() == ".toml") used.insert(load_scene(entry.path()).generator);
  for (const auto& name : problem_generator_names()) {
    if (name == "file") continue;
    EXPECT_TRUE(used.count(name)) << "no scene in problems/ uses " << name;
  }
}

}  // namespace
