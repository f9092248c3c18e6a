// The time-step criteria, per particle, and the global step as their
// minimum. Every integrator and test asks here; physics never sees dt.
//   Courant:  dt_i = C_cour h_i / v_sig,i   (Monaghan 1997, J. Comput. Phys.
//             136, 298; v_sig,i the signal speed of the force pass)
//   force:    dt_i = C_force sqrt(h_i / |a_i|)   (Monaghan 1992, ARA&A 30,
//             543; Phantom, Price et al. 2018, PASA 35, e031, uses the same
//             two criteria with C_cour = 0.3 and C_force = 0.25)
// External accelerations (a body effect) enter through |a_i|, which already
// holds them when the criteria are evaluated. A criterion with nothing to
// limit (v_sig = 0, a = 0) is infinite.
#pragma once

#include <cmath>
#include <limits>

#include "sph/particles.hpp"

namespace sph {

struct TimeStepSettings {
  double cfl = 0.3;            // C_cour in dt = C_cour h / v_sig
  double force_factor = 0.25;  // C_force in dt = C_force sqrt(h / |a|)
};

// The step particle i may take: the smaller of its Courant and force steps.
template <int D>
double particle_time_step(const Particles<D>& p, Eigen::Index i, const TimeStepSettings& s) {
  double dt = std::numeric_limits<double>::infinity();
  const double h = p.smoothing_length[i];
  if (p.signal_velocity[i] > 0.0) dt = std::min(dt, s.cfl * h / p.signal_velocity[i]);
  const double a = p.acceleration.col(i).norm();
  if (a > 0.0) dt = std::min(dt, s.force_factor * std::sqrt(h / a));
  return dt;
}

// Every particle's step, for diagnostics and individual time steps.
template <int D>
ScalarArray particle_time_steps(const Particles<D>& p, const TimeStepSettings& s) {
  ScalarArray dt(p.size());
  for (Eigen::Index i = 0; i < p.size(); ++i) dt[i] = particle_time_step(p, i, s);
  return dt;
}

// The global step: the minimum over particles.
template <int D>
double global_time_step(const Particles<D>& p, const TimeStepSettings& s) {
  double dt = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < p.size(); ++i) dt = std::min(dt, particle_time_step(p, i, s));
  return dt;
}

}  // namespace sph
