// One registry of named components: problems, kernels, effects, integrators
// and equations of state. Each entry has a name, a one-line description, its
// scene keys and a factory; src/registry.cpp lists every entry of every kind,
// in one place, by hand (no static self-registration). The scene module
// builds its schema from the chosen entries' keys; `sph list`, `sph kernels`,
// error messages and tests take names from here.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "sph/config.hpp"
#include "sph/eos.hpp"
#include "sph/problems.hpp"

namespace sph {

struct Scene;
struct EffectSettings;
template <int D>
class RightHandSide;
template <int D>
class Integrator;

struct KernelEntry {
  std::string name;
  std::string description;  // the kernel's data and factory: Kernel::from_name
};

struct EquationOfStateEntry {
  std::string name;
  std::string description;
  EquationOfState::Kind kind;
};

struct EffectEntry {
  std::string name;
  std::string description;
  Schema (*keys)();  // its [effects.NAME] keys
  // Reads the validated keys into its member of EffectSettings; throws
  // ConfigError (naming `source`) for values that are invalid together.
  void (*read)(const Config& config, const std::string& source, EffectSettings& effects);
};

struct IntegratorEntry {
  std::string name;
  std::string description;
  Schema (
      *keys)();  // its own [integrator.NAME] keys (the shared integrator.* keys are the scene's)
  double memory_factor;  // its memory per particle relative to leapfrog's (budget.cpp)
  std::unique_ptr<Integrator<1>> (*make_1d)(const Scene&, RightHandSide<1>&);
  std::unique_ptr<Integrator<2>> (*make_2d)(const Scene&, RightHandSide<2>&);
  std::unique_ptr<Integrator<3>> (*make_3d)(const Scene&, RightHandSide<3>&);
};

const std::vector<ProblemGenerator>& problem_generators();
const std::vector<KernelEntry>& kernel_entries();
const std::vector<EffectEntry>& effect_entries();
const std::vector<IntegratorEntry>& integrator_entries();
const std::vector<EquationOfStateEntry>& equation_of_state_entries();

// The names of a list of entries, in its order.
template <class Entry>
std::vector<std::string> names_of(const std::vector<Entry>& entries) {
  std::vector<std::string> names;
  for (const auto& e : entries) names.push_back(e.name);
  return names;
}

// The entry called `name`; throws ConfigError "unknown WHAT 'name'; known: ...".
template <class Entry>
const Entry& find_component(const std::vector<Entry>& entries, const std::string& name,
                            const std::string& what) {
  for (const auto& e : entries)
    if (e.name == name) return e;
  std::string known;
  for (const auto& e : entries) known += (known.empty() ? "" : ", ") + e.name;
  throw ConfigError("unknown " + what + " '" + name + "'; known: " + known);
}

std::vector<std::string> problem_generator_names();
const ProblemGenerator& find_generator(const std::string& name);

// The factories each module defines beside its code (listed in registry.cpp).
ProblemGenerator shock_tube_generator();
ProblemGenerator sound_wave_generator();
ProblemGenerator uniform_box_generator();
ProblemGenerator sedov_generator();
ProblemGenerator noh_generator();
ProblemGenerator file_generator();
EffectEntry artificial_viscosity_entry();
EffectEntry artificial_conductivity_entry();
EffectEntry external_gravity_entry();
IntegratorEntry leapfrog_entry();
IntegratorEntry arkode_entry();

}  // namespace sph
