// A scene: one TOML file in problems/ that names a problem generator, its
// parameters, and the numerical choices (kernel, integrator, effects, output).
// This module owns the keys every scene shares (problem, time, output,
// kernel, density, the shared integrator and eos keys) and adds the keys of
// each chosen component from the registry (registry.hpp): the generator's
// problem.* keys, the integrator's [integrator.NAME] table, each enabled
// effect's [effects.NAME] table. A table of a component that is not chosen
// is an error. The result is a typed Scene; loading is strict (config.hpp):
// nothing is written before a scene has loaded cleanly.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "sph/config.hpp"
#include "sph/density.hpp"
#include "sph/effects.hpp"
#include "sph/eos.hpp"
#include "sph/kernel.hpp"
#include "sph/timestep.hpp"

namespace sph {

struct IntegratorEntry;
struct ProblemGenerator;

struct Scene {
  std::string name;    // file stem, e.g. "sod"
  std::string source;  // file path or "<snapshot>"
  Config config;

  std::string generator;                      // its name, for messages
  const ProblemGenerator* problem = nullptr;  // the registry's entry, set by resolve
  int dimension = 1;
  double resolution = 100.0;
  double jitter = 0.0;
  long seed = 1;

  double t_end = 1.0;
  double dt_floor = 1e-12;
  long max_steps = 10000000;
  std::vector<double> output_times;  // sorted, all <= t_end, ending at t_end
  long statistics_every = 1;

  Kernel kernel = Kernel::from_name("cubic_spline", 1);  // for this scene's dimension
  double eta = 1.2;
  double h_tolerance = 1e-6;
  long h_max_iterations = 50;
  double list_skin = 0.15;                                // density.list_skin
  Formulation formulation = Formulation::density_energy;  // density.formulation
  double rebalance = 1.2;                                 // parallel.rebalance

  const IntegratorEntry* integrator = nullptr;  // the registry's entry, set by resolve
  TimeStepSettings time_steps;                  // integrator.cfl, integrator.force_factor
  double fixed_dt = 0.0;                        // > 0: a fixed step (integrator.fixed_dt)

  EquationOfState eos;

  EffectSettings effects;
};

// The full schema for a document: the common keys, the generator's keys and
// the keys of the effects it enables. Throws ConfigError for an unknown
// generator or effect, or a parameter table of an effect not enabled.
Schema scene_schema(const toml::table& document, const std::string& source_name);

// Finds a scene by path, or by name in problems/ (searched next to the
// executable's source tree and in the working directory).
std::filesystem::path find_scene_file(const std::string& name_or_path);
std::filesystem::path problems_directory();

// Loads, applies `--set` overrides, validates and resolves.
Scene load_scene(const std::filesystem::path& path, const std::vector<std::string>& overrides = {});
// The same from TOML text.
Scene load_scene_text(const std::string& text, const std::string& name,
                      const std::string& source_name,
                      const std::vector<std::string>& overrides = {});
// A scene stored in a snapshot, which may be older than this program: keys
// that have moved since (ARKODE's integrator.method, rtol, atol, max_steps,
// now in [integrator.arkode]) are moved, or dropped when their component is
// not the chosen one, before it is resolved.
Scene load_stored_scene(const std::string& text, const std::string& name,
                        const std::string& source_name);

}  // namespace sph
