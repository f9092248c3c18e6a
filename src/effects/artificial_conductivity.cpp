#include "sph/effects/artificial_conductivity.hpp"

#include <algorithm>
#include <cmath>

#include "sph/choices.hpp"
#include "sph/effects.hpp"
#include "sph/effects/relaxation.hpp"
#include "sph/registry.hpp"

namespace sph {

const std::vector<std::string>& conductivity_switch_names() {
  static const std::vector<std::string> names{"none", "price_2008"};
  return names;
}

ConductivitySwitch conductivity_switch_from_name(const std::string& name) {
  return choice_from_name<ConductivitySwitch>(conductivity_switch_names(), name,
                                              "conductivity switch");
}

template <int D>
void ArtificialConductivity<D>::request(GradientRequest& request) const {
  if (settings_.switched()) request.energy_laplacian = true;
}

template <int D>
void ArtificialConductivity<D>::allocate(Particles<D>& p) const {
  if (settings_.switched() && p.alpha_u.size() != p.size())
    p.alpha_u.setConstant(p.size(), settings_.alpha_u_min);
}

template <int D>
typename ArtificialConductivity<D>::PairTerms ArtificialConductivity<D>::pair_terms(
    const Particles<D>& p, const EffectSet<D>& effects) {
  const Settings& cs = settings_;
  if (!cs.switched()) return ConstantConductivityPairTerm{cs.alpha_u};
  const Eigen::Index n = p.size();
  alpha_u_effective_.resize(n);
  const ViscositySettings* vs = effects.viscosity ? &effects.viscosity->settings() : nullptr;
  const bool limited = vs && vs->time_dependent() && vs->alpha_max > 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    double a = p.alpha_u[i];
    if (limited) a = std::min(a, cs.alpha_u * std::max(0.0, 1.0 - p.alpha[i] / vs->alpha_max));
    alpha_u_effective_[i] = a;
  }
  return SwitchedConductivityPairTerm{alpha_u_effective_.data()};
}

template <int D>
void ArtificialConductivity<D>::advance(Particles<D>& p, const ActiveSet& active,
                                        const StepLengths& step) const {
  const Settings& cs = settings_;
  if (!cs.switched()) return;
  for (Eigen::Index k = 0; k < active.size(); ++k) {
    const Eigen::Index i = active.index(k);
    const double dt = step.of(i);
    const double h = p.smoothing_length[i];
    const double rate_decay = cs.decay * std::max(p.signal_velocity[i], 1e-300) / h;
    const double u = p.internal_energy[i];
    const double source = u > 0.0 ? h * std::abs(p.energy_laplacian[i]) / std::sqrt(u) : 0.0;
    p.alpha_u[i] = relax_exactly(p.alpha_u[i], cs.alpha_u_min * rate_decay + source * cs.alpha_u,
                                 rate_decay + source, dt);
  }
}

template class ArtificialConductivity<1>;
template class ArtificialConductivity<2>;
template class ArtificialConductivity<3>;

namespace {

Schema conductivity_keys() {
  return {
      real_key("effects.artificial_conductivity.alpha_u", 1.0,
               "conductivity parameter alpha_u (Price 2008); the ceiling when switched", 0.0, 10.0),
      string_key("effects.artificial_conductivity.switch", "none",
                 "time-dependent alpha_u,i (Price 2008), held down where the viscosity "
                 "switch is on",
                 conductivity_switch_names()),
      real_key("effects.artificial_conductivity.alpha_u_min", 0.0, "switch: floor of alpha_u,i",
               0.0, 10.0),
      real_key("effects.artificial_conductivity.decay", 0.1,
               "switch: decay constant l in tau = h / (l v_sig)", 0.0, 10.0, true)};
}

void read_conductivity(const Config& c, const std::string& source, EffectSettings& effects) {
  ConductivitySettings k;
  k.alpha_u = c.real("effects.artificial_conductivity.alpha_u");
  k.switch_kind = conductivity_switch_from_name(c.string("effects.artificial_conductivity.switch"));
  k.alpha_u_min = c.real("effects.artificial_conductivity.alpha_u_min");
  k.decay = c.real("effects.artificial_conductivity.decay");
  if (k.switched())
    require_floor_below_ceiling(source, "effects.artificial_conductivity.alpha_u_min",
                                k.alpha_u_min, "alpha_u", k.alpha_u);
  effects.conductivity = k;
}

}  // namespace

EffectEntry artificial_conductivity_entry() {
  return {"artificial_conductivity",
          "pair term: Price (2008) conductivity, optionally switched (Price 2008, SPHENIX)",
          &conductivity_keys, &read_conductivity};
}

}  // namespace sph
