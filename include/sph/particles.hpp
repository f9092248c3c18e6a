// The state of the gas, as a structure of arrays: one Eigen column (or row
// of a D×N matrix) per field. Fields that only an effect needs are empty
// (size 0) unless that effect is enabled (see effects.hpp).
#pragma once

#include <array>
#include <cstdint>
#include <type_traits>
#include <vector>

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

  // Calls visit(field) for every field above, in declaration order (the
  // distributed run packs particles with it: a new field travels with them).
  template <class Visit>
  void for_each_field(Visit&& visit) {
    visit(position), visit(velocity), visit(internal_energy), visit(mass), visit(id);
    visit(smoothing_length), visit(density), visit(pressure), visit(sound_speed), visit(omega);
    visit(acceleration), visit(du_dt), visit(signal_velocity);
    visit(alpha), visit(velocity_divergence), visit(velocity_curl);
    visit(velocity_divergence_previous), visit(viscosity_limiter), visit(alpha_u);
    visit(energy_laplacian), visit(time_bin);
  }

  // Their names, in the same order.
  static constexpr std::array<const char*, 21> field_names{"position",
                                                           "velocity",
                                                           "internal_energy",
                                                           "mass",
                                                           "id",
                                                           "smoothing_length",
                                                           "density",
                                                           "pressure",
                                                           "sound_speed",
                                                           "omega",
                                                           "acceleration",
                                                           "du_dt",
                                                           "signal_velocity",
                                                           "alpha",
                                                           "velocity_divergence",
                                                           "velocity_curl",
                                                           "velocity_divergence_previous",
                                                           "viscosity_limiter",
                                                           "alpha_u",
                                                           "energy_laplacian",
                                                           "time_bin"};

  // Reorders every allocated field: new row r is old row order[r].
  void reorder(const std::vector<std::int32_t>& order) {
    const auto n = static_cast<Eigen::Index>(order.size());
    for_each_field([&](auto& field) {
      if (field.size() == 0) return;
      using Field = std::decay_t<decltype(field)>;
      Field sorted;
      if constexpr (Field::ColsAtCompileTime == 1) {
        // One value per particle. (Field(rows, n) would be a vector of rows * n
        // values: for a million particles, terabytes.)
        sorted.resize(n);
        for (Eigen::Index r = 0; r < n; ++r) sorted[r] = field[order[r]];
      } else {  // a column per particle
        sorted.resize(field.rows(), n);
        for (Eigen::Index r = 0; r < n; ++r) sorted.col(r) = field.col(order[r]);
      }
      field = std::move(sorted);
    });
  }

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
