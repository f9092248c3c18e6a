#include "sph/right_hand_side.hpp"

#include <limits>
#include <sstream>

#include "sph/hydro.hpp"

namespace sph {

template <int D>
RightHandSide<D>::RightHandSide(Domain<D> domain, Kernel kernel, DensitySettings density,
                                EquationOfState eos, const EffectSettings& effects)
    : domain_(std::move(domain)),
      kernel_(std::move(kernel)),
      density_settings_(density),
      eos_(eos),
      effects_(effects) {
  effects_.for_each([&](const auto& effect) { effect.request(gradients_); });
  if (effects.viscosity) signal_beta_ = effects.viscosity->beta;
}

template <int D>
void RightHandSide<D>::evaluate(Particles<D>& p) {
  if (distribution_) {
    distribution_->evaluate(*this, p);
    return;
  }
  for (Eigen::Index i = 0; i < p.size(); ++i) domain_.wrap(p.position.col(i));
  density_stats_ = compute_density(p, domain_, kernel_, density_settings_, cells_, &gathered_,
                                   nullptr, &gather_cache_);
  density_iterations_ += density_stats_.iterations;
  density_kernel_evaluations_ += density_stats_.kernel_evaluations;
  eos_.apply(p);
  symmetric_from_gathered(gathered_, neighbours_);
  PressureEnergyFactors factors;
  const bool pressure_energy = density_settings_.formulation == Formulation::pressure_energy;
  if (pressure_energy) {
    // P̄ replaces the EOS pressure before the effects read it.
    compute_pressure_sums(p, domain_, kernel_, neighbours_, eos_.gamma, pressure_weight_,
                          pressure_h_term_);
    factors = {pressure_weight_.data(), pressure_h_term_.data(), eos_.gamma - 1.0};
  }
  effects_.for_each([&](const auto& effect) { effect.allocate(p); });
  const bool laplacian_in_forces = gradients_.laplacian_only();
  if (gradients_.any() && !laplacian_in_forces)
    compute_velocity_gradients(p, domain_, kernel_, neighbours_, gradients_);
  compute_forces(p, domain_, kernel_, neighbours_, signal_beta_, effects_.pair_terms(p), nullptr,
                 pressure_energy ? &factors : nullptr, laplacian_in_forces);
  const ActiveSet all = ActiveSet::all(p.size());
  effects_.for_each([&](const auto& effect) { effect.apply(p, all); });
  ++evaluations_;
  particle_updates_ += p.size();
  pair_interactions_ += neighbours_.total();
}

template <int D>
void RightHandSide<D>::evaluate_active(Particles<D>& p, const std::vector<std::int32_t>& list,
                                       const PassHooks<D>* hooks) {
  if (distribution_ && !hooks) {
    distribution_->evaluate_active(*this, p, list);
    return;
  }
  // The scene refuses this (individual steps, ranks): an inactive
  // neighbour's P̄ would be stale.
  if (density_settings_.formulation == Formulation::pressure_energy)
    throw std::logic_error("pressure-energy SPH evaluates every particle at once (evaluate())");
  const ActiveSet active = ActiveSet::of(list, p.size());
  for (Eigen::Index i = 0; i < p.size(); ++i) domain_.wrap(p.position.col(i));
  density_stats_ = compute_density(p, domain_, kernel_, density_settings_, cells_, &gathered_,
                                   &active, &gather_cache_);
  density_iterations_ += density_stats_.iterations;
  density_kernel_evaluations_ += density_stats_.kernel_evaluations;
  if (hooks) hooks->after_density(p, density_stats_, gathered_);
  // Every particle: the inactive ones keep rho, h and Omega of their last
  // evaluation but carry a predicted u, so their pressure follows it.
  eos_.apply(p);
  if (hooks && hooks->global_step)
    symmetric_rows_with_halo(gathered_, list, p.size(), *hooks->halo_entries, neighbours_);
  else
    active_symmetric_neighbours(p.position, p.smoothing_length, kernel_.support(), domain_, list,
                                &gathered_, neighbours_);
  effects_.for_each([&](const auto& effect) { effect.allocate(p); });
  // ∇²u alone is summed in the force pass; a halo needs none of it (only
  // its owner's switch reads it, after the step).
  const bool laplacian_in_forces = gradients_.laplacian_only();
  if (gradients_.any() && !laplacian_in_forces) {
    std::function<void()> after_sums;
    if (hooks) after_sums = [&] { hooks->after_gradient_sums(p); };
    compute_velocity_gradients(p, domain_, kernel_, neighbours_, gradients_, &active, after_sums);
  }
  compute_forces(p, domain_, kernel_, neighbours_, signal_beta_, effects_.pair_terms(p), &active,
                 nullptr, laplacian_in_forces);
  effects_.for_each([&](const auto& effect) { effect.apply(p, active); });
  ++evaluations_;
  particle_updates_ += active.size();
  pair_interactions_ += neighbours_.total();
}

template <int D>
void RightHandSide<D>::find_active_neighbours(Particles<D>& p,
                                              const std::vector<std::int32_t>& list) {
  if (distribution_) {
    distribution_->find_neighbours(*this, p, list);
    return;
  }
  find_local_neighbours(p, list);
}

template <int D>
void RightHandSide<D>::find_local_neighbours(const Particles<D>& p,
                                             const std::vector<std::int32_t>& list) {
  active_symmetric_neighbours(p.position, p.smoothing_length, kernel_.support(), domain_, list,
                              nullptr, neighbours_);
}

template <int D>
void RightHandSide<D>::advance_effects(Particles<D>& p, double dt) {
  const ActiveSet all = ActiveSet::all(p.size());
  effects_.for_each([&](const auto& effect) { effect.advance(p, all, StepLengths{dt}); });
}

template <int D>
void RightHandSide<D>::advance_effects(Particles<D>& p, const std::vector<std::int32_t>& list,
                                       const ScalarArray& dt) {
  const ActiveSet active = ActiveSet::of(list, p.size());
  const StepLengths steps{0.0, &dt};
  effects_.for_each([&](const auto& effect) { effect.advance(p, active, steps); });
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

namespace {

// The gas's own totals. Kept out of line: inlined beside the effects' loop
// below, the compiler's vectoriser paired the sums differently and changed
// their last bits.
template <int D>
[[gnu::noinline]] Totals gas_totals(const Particles<D>& p) {
  Totals t;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const double m = p.mass[i];
    t.mass += m;
    t.kinetic += 0.5 * m * p.velocity.col(i).squaredNorm();
    t.thermal += m * p.internal_energy[i];
    for (int k = 0; k < D; ++k) t.momentum[k] += m * p.velocity(k, i);
  }
  return t;
}

}  // namespace

template <int D>
Totals compute_totals(const Particles<D>& p, const EffectSet<D>& effects) {
  Totals t = gas_totals(p);
  effects.for_each([&](const auto& effect) { t.potential += effect.potential_energy(p); });
  return t;
}

template class RightHandSide<1>;
template class RightHandSide<2>;
template class RightHandSide<3>;
template Totals compute_totals<1>(const Particles<1>&, const EffectSet<1>&);
template Totals compute_totals<2>(const Particles<2>&, const EffectSet<2>&);
template Totals compute_totals<3>(const Particles<3>&, const EffectSet<3>&);

}  // namespace sph
