// A scene: one TOML file in problems/ that names a problem generator, its
// parameters, and the numerical choices (kernel, integrator, effects, output).
// This module declares the scene schema and turns a validated document into a
// typed Scene. Loading is strict (see config.hpp): nothing is written before a
// scene has loaded cleanly.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "sph/config.hpp"
#include "sph/effects.hpp"

namespace sph {

struct Scene {
  std::string name;  // file stem, e.g. "sod"
  std::string source;  // file path or "<snapshot>"
  Config config;

  std::string generator;
  int dimension = 1;
  double resolution = 100.0;
  double jitter = 0.0;
  long seed = 1;

  double t_end = 1.0;
  double dt_floor = 1e-12;
  long max_steps = 10000000;
  std::vector<double> output_times;  // sorted, all <= t_end, ending at t_end
  long statistics_every = 1;

  std::string kernel_name = "cubic_spline";
  double eta = 1.2;
  double h_tolerance = 1e-6;
  long h_max_iterations = 50;

  std::string integrator = "leapfrog";
  double cfl = 0.3;
  double force_factor = 0.25;
  double fixed_dt = 0.0;
  std::string method = "bogacki_shampine_3";
  double rtol = 1e-4;
  double atol = 1e-8;
  long arkode_max_steps = 100000;  // per output interval

  std::string eos = "ideal_gas";
  double gamma = 5.0 / 3.0;
  double isothermal_sound_speed = 1.0;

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
// The same from TOML text (a snapshot's stored scene).
Scene load_scene_text(const std::string& text, const std::string& name,
                      const std::string& source_name,
                      const std::vector<std::string>& overrides = {});

}  // namespace sph
