// Every named component, by kind. Adding one: write its module (a problem in
// src/problems/, an effect in src/effects/, an integrator in src/integrate/)
// with a factory function, declare it in registry.hpp, and add one line here.
#include "sph/registry.hpp"

#include "sph/kernel.hpp"

namespace sph {

const std::vector<ProblemGenerator>& problem_generators() {
  static const std::vector<ProblemGenerator> generators{
      shock_tube_generator(), sound_wave_generator(), uniform_box_generator(),
      sedov_generator(),      noh_generator(),        file_generator(),
  };
  return generators;
}

const std::vector<KernelEntry>& kernel_entries() {
  static const std::vector<KernelEntry> kernels{
      {"cubic_spline", "M4 B-spline (Schoenberg 1946), support 2h"},
      {"quartic_spline", "M5 B-spline, support 2.5h"},
      {"quintic_spline", "M6 B-spline, support 3h"},
      {"wendland_c2", "Wendland (1995) C2, support 2h"},
      {"wendland_c4", "Wendland (1995) C4, support 2h"},
      {"wendland_c6", "Wendland (1995) C6, support 2h"},
  };
  return kernels;
}

const std::vector<EffectEntry>& effect_entries() {
  static const std::vector<EffectEntry> effects{
      artificial_viscosity_entry(),
      artificial_conductivity_entry(),
      external_gravity_entry(),
  };
  return effects;
}

const std::vector<IntegratorEntry>& integrator_entries() {
  static const std::vector<IntegratorEntry> integrators{leapfrog_entry(), arkode_entry()};
  return integrators;
}

const std::vector<EquationOfStateEntry>& equation_of_state_entries() {
  static const std::vector<EquationOfStateEntry> entries{
      {"ideal_gas", "P = (gamma - 1) rho u", EquationOfState::Kind::ideal_gas},
      {"isothermal", "P = c_s^2 rho, u fixed", EquationOfState::Kind::isothermal},
  };
  return entries;
}

std::vector<std::string> problem_generator_names() {
  return names_of(problem_generators());
}

const ProblemGenerator& find_generator(const std::string& name) {
  return find_component(problem_generators(), name, "problem generator");
}

}  // namespace sph
