// The optional physics a scene names in effects.enabled, and nothing else:
//   artificial_viscosity     pair term (hydro.cpp), Monaghan (1997); optional
//                            Balsara (1995, J. Comput. Phys. 121, 357) limiter
//                            and Morris & Monaghan (1997, J. Comput. Phys. 136,
//                            41) time-dependent α_i
//   artificial_conductivity  pair term (hydro.cpp), Price (2008)
//   external_gravity         body term: a uniform acceleration
// Each effect has the same small interface: its settings (read from the
// scene), what it needs per particle (allocated only when on), and what it
// does outside the pair loop. The pair terms themselves are template flags of
// the force loop.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "sph/particles.hpp"

namespace sph {

struct ViscositySettings {
  double alpha = 1.0;
  double beta = 2.0;
  bool balsara = false;
  std::string switch_kind = "none";  // "none" | "morris_monaghan"
  double alpha_min = 0.1;
  double alpha_max = 1.0;
  double decay = 0.1;  // ℓ in the decay time τ = h / (ℓ c), Morris & Monaghan (1997)

  bool time_dependent() const { return switch_kind != "none"; }
  bool needs_velocity_gradients() const { return balsara || time_dependent(); }
};

struct ConductivitySettings {
  double alpha_u = 1.0;
};

struct EffectSettings {
  bool viscosity = false;
  bool conductivity = false;
  bool gravity = false;
  ViscositySettings viscosity_settings;
  ConductivitySettings conductivity_settings;
  std::array<double, 3> gravity_acceleration{0.0, 0.0, 0.0};
  std::vector<std::string> enabled;  // as the scene named them
};

// Every effect name a scene may list.
const std::vector<std::string>& known_effects();

// Allocates the per-particle fields the enabled effects need (α_i for a
// time-dependent viscosity starts at the scene's alpha).
template <int D>
void allocate_effect_fields(Particles<D>& particles, const EffectSettings& effects);

// Effective α_i for this pass: α_i (or the constant α) times the Balsara
// factor |∇·v| / (|∇·v| + |∇×v| + 1e-4 c/h) when the limiter is on.
template <int D>
void effective_viscosity(const Particles<D>& particles, const ViscositySettings& settings,
                         ScalarArray& alpha_effective);

// Morris & Monaghan (1997): dα/dt = -(α - α_min)/τ + max(-∇·v, 0)(α_max - α),
// linear in α, so it is advanced exactly over a step: unconditionally stable.
template <int D>
void advance_viscosity_switch(Particles<D>& particles, const ViscositySettings& settings,
                              double dt);

// Adds the uniform acceleration (body term: no pair loop).
template <int D>
void apply_external_gravity(Particles<D>& particles, const std::array<double, 3>& g);

// -Σ m g·x: the potential energy of the uniform field, for energy accounting.
template <int D>
double gravity_potential_energy(const Particles<D>& particles, const std::array<double, 3>& g);

}  // namespace sph
