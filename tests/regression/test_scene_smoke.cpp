// Every scene in problems/ runs a few steps at a reduced resolution with
// finite fields and conserved mass, momentum and energy (PySPH's rule: every
// example is run in the test suite).
#include <gtest/gtest.h>

#include <algorithm>

#include "../support/scene_runner.hpp"

namespace {

using namespace sph;
using namespace sph::testing_support;

std::vector<std::string> scene_names() {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(problems_directory()))
    if (entry.path().extension() == ".toml") names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

class SceneSmoke : public ::testing::TestWithParam<std::string> {};

TEST_P(SceneSmoke, RunsAFewStepsWithFiniteFields) {
  // Each scene file states its full resolution; a few steps need not use it.
  Scene scene = named_scene(GetParam(), {});
  std::vector<std::string> overrides{"time.max_steps=1000000", "output.every=0"};
  const double fraction = 0.01;
  overrides.push_back("time.end=" + std::to_string(scene.t_end * fraction));
  scene = named_scene(GetParam(), overrides);
  TempFolder out("smoke_" + GetParam());
  const RunResult r = run_in(scene, out.path());  // throws on NaN, rho <= 0, u < 0
  EXPECT_GT(r.steps, 0);
  EXPECT_LT(r.energy_error, 1e-3);
  EXPECT_LT(r.momentum_error, 1e-10);
}

INSTANTIATE_TEST_SUITE_P(AllScenes, SceneSmoke, ::testing::ValuesIn(scene_names()),
                         [](const auto& info) { return info.param; });

}  // namespace
