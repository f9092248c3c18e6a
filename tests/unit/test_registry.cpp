// The registry (include/sph/registry.hpp): every component of every kind has
// a unique name and a description, its keys live in its own table, and the
// scene schema takes its choices from here.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>

#include "sph/kernel.hpp"
#include "sph/registry.hpp"
#include "sph/scene.hpp"

namespace {

using namespace sph;

template <class Entries>
void expect_named_and_described(const Entries& entries, const char* kind) {
  std::set<std::string> seen;
  for (const auto& e : entries) {
    EXPECT_FALSE(e.name.empty()) << kind;
    EXPECT_FALSE(e.description.empty()) << kind << " " << e.name;
    EXPECT_TRUE(seen.insert(e.name).second) << kind << " " << e.name << " is listed twice";
  }
  EXPECT_FALSE(entries.empty()) << kind;
}

bool starts_with(const std::string& text, const std::string& prefix) {
  return text.rfind(prefix, 0) == 0;
}

TEST(Registry, EveryEntryHasAUniqueNameAndADescription) {
  expect_named_and_described(problem_generators(), "problem");
  expect_named_and_described(kernel_entries(), "kernel");
  expect_named_and_described(effect_entries(), "effect");
  expect_named_and_described(integrator_entries(), "integrator");
  expect_named_and_described(equation_of_state_entries(), "eos");
}

// A component's keys are its own: an effect's under effects.NAME, an
// integrator's under integrator.NAME, a problem's under problem.
TEST(Registry, EachComponentsKeysLiveInItsOwnTable) {
  for (const auto& e : effect_entries())
    for (const KeySpec& key : e.keys())
      EXPECT_TRUE(starts_with(key.path, "effects." + e.name + ".")) << key.path;
  for (const auto& e : integrator_entries())
    for (const KeySpec& key : e.keys())
      EXPECT_TRUE(starts_with(key.path, "integrator." + e.name + ".")) << key.path;
  for (const auto& g : problem_generators())
    for (const KeySpec& key : g.keys()) EXPECT_TRUE(starts_with(key.path, "problem.")) << key.path;
}

// The kernel module's own list and the registry's name the same kernels, and
// each registered name builds a kernel in every dimension.
TEST(Registry, KernelsAreTheKernelModulesKernels) {
  EXPECT_EQ(names_of(kernel_entries()), Kernel::names());
  for (const auto& k : kernel_entries())
    for (int d = 1; d <= 3; ++d) EXPECT_EQ(Kernel::from_name(k.name, d).name(), k.name);
}

TEST(Registry, AnUnknownNameListsTheKnownOnes) {
  try {
    find_component(integrator_entries(), "verlet", "integrator");
    ADD_FAILURE() << "found 'verlet'";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("unknown integrator 'verlet'"), std::string::npos) << what;
    for (const auto& name : names_of(integrator_entries()))
      EXPECT_NE(what.find(name), std::string::npos) << what;
  }
}

// Every registered effect and integrator can be chosen by a scene and
// resolves to its typed settings.
TEST(Registry, EveryEffectAndIntegratorResolvesFromAScene) {
  const std::string tube = "[problem]\ngenerator = \"shock_tube\"\nresolution = 64\n";
  for (const auto& e : effect_entries()) {
    const Scene s =
        load_scene_text(tube + "[effects]\nenabled = [\"" + e.name + "\"]\n", "one", "<test>");
    EXPECT_EQ(s.effects.enabled, std::vector<std::string>{e.name});
    const int present = static_cast<int>(s.effects.viscosity.has_value()) +
                        static_cast<int>(s.effects.conductivity.has_value()) +
                        static_cast<int>(s.effects.gravity.has_value());
    EXPECT_EQ(present, 1) << e.name;
  }
  for (const auto& i : integrator_entries()) {
    const Scene s =
        load_scene_text(tube + "[integrator]\nname = \"" + i.name + "\"\n", "one", "<test>");
    ASSERT_NE(s.integrator, nullptr);
    EXPECT_EQ(s.integrator->name, i.name);
  }
}

}  // namespace
