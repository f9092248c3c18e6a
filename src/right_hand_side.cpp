#include "sph/right_hand_side.hpp"

#include <limits>
#include <sstream>

#include "sph/hydro.hpp"

namespace sph {

template <int D>
RightHandSide<D>::RightHandSide(Domain<D> domain, Kernel kernel, DensitySettings density,
                                EquationOfState eos, EffectSettings effects)
    : domain_(std::move(domain)),
      kernel_(std::move(kernel)),
      density_settings_(density),
      eos_(eos),
      effects_(std::move(effects)) {}

template <int D>
void RightHandSide<D>::evaluate(Particles<D>& p) {
  density_stats_ = compute_density(p, domain_, kernel_, density_settings_, cells_, &gathered_);
  density_iterations_ += density_stats_.iterations;
  density_kernel_evaluations_ += density_stats_.kernel_evaluations;
  eos_.apply(p);
  symmetric_from_gathered(gathered_, neighbours_);
  PairEffectInputs inputs;
  allocate_effect_fields(p, effects_);
  const ViscositySettings& vs = effects_.viscosity_settings;
  GradientRequest request;
  request.cullen_dehnen_limiter = effects_.viscosity && vs.cullen_dehnen();
  request.energy_laplacian = effects_.conductivity && effects_.conductivity_settings.switched();
  if ((effects_.viscosity && vs.needs_velocity_gradients()) || request.energy_laplacian)
    compute_velocity_gradients(p, domain_, kernel_, neighbours_, request);
  if (effects_.viscosity) {
    effective_viscosity(p, vs, alpha_effective_);
    inputs.alpha = &alpha_effective_;
    inputs.beta = vs.beta;
  }
  if (effects_.conductivity && effects_.conductivity_settings.switched()) {
    effective_conductivity(p, effects_, alpha_u_effective_);
    inputs.alpha_u = &alpha_u_effective_;
  }
  inputs.alpha_u_constant = effects_.conductivity_settings.alpha_u;
  compute_forces(p, domain_, kernel_, neighbours_, effects_, inputs);
  if (effects_.gravity) apply_external_gravity(p, effects_.gravity_acceleration);
  ++evaluations_;
  pair_interactions_ += neighbours_.total();
}

template <int D>
double RightHandSide<D>::time_step(const Particles<D>& p, const TimeStepSettings& s) const {
  double dt = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const double h = p.smoothing_length[i];
    if (p.signal_velocity[i] > 0.0) dt = std::min(dt, s.cfl * h / p.signal_velocity[i]);
    const double a = p.acceleration.col(i).norm();
    if (a > 0.0) dt = std::min(dt, s.force_factor * std::sqrt(h / a));
  }
  return dt;
}

template <int D>
void RightHandSide<D>::end_of_step(Particles<D>& p, double dt) {
  advance_effect_switches(p, effects_, dt);
}

template <int D>
void RightHandSide<D>::check_state(const Particles<D>& p, double time, std::int64_t step) const {
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const char* what = nullptr;
    double value = 0;
    if (!std::isfinite(p.density[i]) || p.density[i] <= 0.0) {
      what = "density";
      value = p.density[i];
    } else if (!std::isfinite(p.internal_energy[i]) || p.internal_energy[i] < 0.0) {
      what = "internal energy";
      value = p.internal_energy[i];
    } else if (!p.position.col(i).allFinite() || !p.velocity.col(i).allFinite()) {
      what = "position or velocity";
      value = std::numeric_limits<double>::quiet_NaN();
    } else if (!domain_.contains(p.position.col(i))) {
      what = "position (outside the open box)";
      value = p.position.col(i).norm();
    }
    if (what) {
      std::ostringstream out;
      out.precision(10);
      out << "non-physical " << what << " " << value << " of particle " << p.id[i] << " (index "
          << i << ") at step " << step << ", time " << time;
      throw StateError(out.str());
    }
  }
}

template <int D>
Totals compute_totals(const Particles<D>& p, const EffectSettings& effects) {
  Totals t;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const double m = p.mass[i];
    t.mass += m;
    t.kinetic += 0.5 * m * p.velocity.col(i).squaredNorm();
    t.thermal += m * p.internal_energy[i];
    for (int k = 0; k < D; ++k) t.momentum[k] += m * p.velocity(k, i);
  }
  if (effects.gravity) t.potential = gravity_potential_energy(p, effects.gravity_acceleration);
  return t;
}

template class RightHandSide<1>;
template class RightHandSide<2>;
template class RightHandSide<3>;
template Totals compute_totals<1>(const Particles<1>&, const EffectSettings&);
template Totals compute_totals<2>(const Particles<2>&, const EffectSettings&);
template Totals compute_totals<3>(const Particles<3>&, const EffectSettings&);

}  // namespace sph
