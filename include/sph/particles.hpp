// The state of the gas, as a structure of arrays: one Eigen column (or row
// of a D×N matrix) per field. Fields that only an effect needs are empty
// (size 0) unless that effect is enabled (see effects.hpp).
#pragma once

#include "sph/types.hpp"

namespace sph {

template <int D>
struct Particles {
  // Evolved state.
  VecArray<D> position;
  VecArray<D> velocity;
  ScalarArray internal_energy;  // specific, u
  // Fixed per particle.
  ScalarArray mass;
  IdArray id;
  // Derived each evaluation.
  ScalarArray smoothing_length;  // h (support radius H·h)
  ScalarArray density;
  ScalarArray pressure;
  ScalarArray sound_speed;
  ScalarArray omega;  // grad-h factor Ω_i (Price 2012)
  VecArray<D> acceleration;
  ScalarArray du_dt;
  ScalarArray signal_velocity;  // max over neighbours, for the time step

  // Optional, per effect (size 0 unless the effect is on).
  ScalarArray alpha;  // artificial-viscosity parameter per particle
  ScalarArray velocity_divergence;
  ScalarArray velocity_curl;                 // |∇×v|
  ScalarArray velocity_divergence_previous;  // Cullen & Dehnen: ∇·v of the last step
  ScalarArray viscosity_limiter;             // Cullen & Dehnen ξ_i (their eq. 18)
  ScalarArray alpha_u;                       // switched conductivity parameter per particle
  ScalarArray energy_laplacian;              // ∇²u, the conductivity switch's source
  // Individual time steps only: the bin of each particle's last step.
  IdArray time_bin;

  Particles() = default;
  explicit Particles(Eigen::Index n) { resize(n); }

  Eigen::Index size() const { return mass.size(); }

  void resize(Eigen::Index n) {
    position.setZero(D, n);
    velocity.setZero(D, n);
    internal_energy.setZero(n);
    mass.setZero(n);
    id.setZero(n);
    smoothing_length.setZero(n);
    density.setZero(n);
    pressure.setZero(n);
    sound_speed.setZero(n);
    omega.setOnes(n);
    acceleration.setZero(D, n);
    du_dt.setZero(n);
    signal_velocity.setZero(n);
  }
};

}  // namespace sph
