// The optional physics a scene names in effects.enabled, and nothing else:
//   artificial_viscosity     pair term (hydro.cpp), Monaghan (1997); optional
//                            Balsara (1995, J. Comput. Phys. 121, 357) limiter
//                            and a time-dependent α_i: Morris & Monaghan
//                            (1997, J. Comput. Phys. 136, 41) or Cullen &
//                            Dehnen (2010, MNRAS 408, 669) with its limiter
//   artificial_conductivity  pair term (hydro.cpp), Price (2008, J. Comput.
//                            Phys. 227, 10040); optionally switched: α_u,i
//                            grows with |∇²u| (Price 2008 eq. 34) and is held
//                            down where the viscosity switch is on (Borrow et
//                            al. 2022, MNRAS 511, 2367, SPHENIX eq. 28)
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

enum class ViscositySwitch { none, morris_monaghan, cullen_dehnen };
const std::vector<std::string>& viscosity_switch_names();  // in the order of the enum
ViscositySwitch viscosity_switch_from_name(const std::string& name);

struct ViscositySettings {
  double alpha = 1.0;
  double beta = 2.0;
  bool balsara = false;
  ViscositySwitch switch_kind = ViscositySwitch::none;
  double alpha_min = 0.1;
  double alpha_max = 1.0;
  // Decay rate constant: τ = h / (decay c) for Morris & Monaghan (1997),
  // τ = h / (decay v_sig) for Cullen & Dehnen (2010), whose 2ℓ = 0.1.
  double decay = 0.1;

  bool time_dependent() const { return switch_kind != ViscositySwitch::none; }
  bool cullen_dehnen() const { return switch_kind == ViscositySwitch::cullen_dehnen; }
  bool needs_velocity_gradients() const { return balsara || time_dependent(); }
};

enum class ConductivitySwitch { none, price_2008 };
const std::vector<std::string>& conductivity_switch_names();  // in the order of the enum
ConductivitySwitch conductivity_switch_from_name(const std::string& name);

struct ConductivitySettings {
  double alpha_u = 1.0;  // constant α_u, or the ceiling of the switched α_u,i
  ConductivitySwitch switch_kind = ConductivitySwitch::none;
  double alpha_u_min = 0.0;
  double decay = 0.1;  // τ = h / (decay v_sig)
  bool switched() const { return switch_kind != ConductivitySwitch::none; }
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
// time-dependent viscosity starts at the scene's alpha, α_u,i at alpha_u_min).
template <int D>
void allocate_effect_fields(Particles<D>& particles, const EffectSettings& effects);

// Effective α_i for this pass: α_i (or the constant α) times the Balsara
// factor |∇·v| / (|∇·v| + |∇×v| + 1e-4 c/h) when the limiter is on.
template <int D>
void effective_viscosity(const Particles<D>& particles, const ViscositySettings& settings,
                         ScalarArray& alpha_effective);

// Effective α_u,i for this pass: the constant α_u, or the switched α_u,i held
// below α_u (1 - α_i / α_max) when a viscosity switch runs (SPHENIX eq. 28):
// conduction at contacts, not on top of the viscosity in shocks.
template <int D>
void effective_conductivity(const Particles<D>& particles, const EffectSettings& effects,
                            ScalarArray& alpha_u_effective);

// Advances every time-dependent coefficient over a step of length dt (the
// state at the end of the step has just been evaluated):
//  - Morris & Monaghan (1997): dα/dt = -(α - α_min)/τ + max(-∇·v, 0)(α_max - α),
//    linear in α, so advanced exactly: unconditionally stable.
//  - Cullen & Dehnen (2010) eqs. 13-18: A_i = ξ_i max(-d(∇·v)/dt, 0) with
//    d(∇·v)/dt from the last two evaluations, α_loc = α_max h² A / (v_sig² + h² A);
//    α_i jumps up to α_loc at once and decays towards it with τ = h/(decay v_sig).
//  - Price (2008) conductivity switch: dα_u/dt = -(α_u - α_u,min)/τ + S (α_u,max - α_u),
//    S = h |∇²u| / sqrt(u) (the source bounded by α_u,max as Rosswog et al. 2000
//    bound α), advanced exactly like the Morris & Monaghan α.
template <int D>
void advance_effect_switches(Particles<D>& particles, const EffectSettings& effects, double dt);

// Adds the uniform acceleration (body term: no pair loop).
template <int D>
void apply_external_gravity(Particles<D>& particles, const std::array<double, 3>& g);

// -Σ m g·x: the potential energy of the uniform field, for energy accounting.
template <int D>
double gravity_potential_energy(const Particles<D>& particles, const std::array<double, 3>& g);

}  // namespace sph
