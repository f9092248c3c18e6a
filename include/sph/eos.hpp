// Equations of state: pressure and sound speed from density and specific
// internal energy. Applied once per particle per evaluation (no pair loop).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "sph/particles.hpp"

namespace sph {

struct EquationOfState {
  enum class Kind { ideal_gas, isothermal } kind = Kind::ideal_gas;
  double gamma = 5.0 / 3.0;  // ideal gas: P = (gamma - 1) rho u
  double sound_speed = 1.0;  // isothermal: P = c² rho

  // Internal energy that gives pressure P at density rho (for set-ups).
  double internal_energy(double rho, double P) const {
    return kind == Kind::ideal_gas ? P / ((gamma - 1.0) * rho) : sound_speed * sound_speed;
  }

  template <int D>
  void apply(Particles<D>& p) const {
    const Eigen::Index n = p.size();
    if (kind == Kind::ideal_gas) {
      for (Eigen::Index i = 0; i < n; ++i) {
        p.pressure[i] = (gamma - 1.0) * p.density[i] * p.internal_energy[i];
        p.sound_speed[i] = std::sqrt(gamma * (gamma - 1.0) * std::max(p.internal_energy[i], 0.0));
      }
    } else {
      for (Eigen::Index i = 0; i < n; ++i) {
        p.pressure[i] = sound_speed * sound_speed * p.density[i];
        p.sound_speed[i] = sound_speed;
      }
    }
  }
};

}  // namespace sph
