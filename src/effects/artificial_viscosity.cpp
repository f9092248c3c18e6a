#include "sph/effects/artificial_viscosity.hpp"

#include <cmath>

#include "sph/choices.hpp"
#include "sph/effects.hpp"
#include "sph/effects/relaxation.hpp"
#include "sph/registry.hpp"

namespace sph {

const std::vector<std::string>& viscosity_switch_names() {
  static const std::vector<std::string> names{"none", "morris_monaghan", "cullen_dehnen",
                                              "price_2018"};
  return names;
}

ViscositySwitch viscosity_switch_from_name(const std::string& name) {
  return choice_from_name<ViscositySwitch>(viscosity_switch_names(), name, "viscosity switch");
}

template <int D>
void ArtificialViscosity<D>::request(GradientRequest& request) const {
  if (settings_.needs_velocity_gradients()) request.velocity_gradients = true;
  if (settings_.cullen_dehnen()) request.cullen_dehnen_limiter = true;
}

template <int D>
void ArtificialViscosity<D>::allocate(Particles<D>& p) const {
  if (settings_.time_dependent() && p.alpha.size() != p.size())
    p.alpha.setConstant(p.size(), settings_.alpha);
}

template <int D>
typename ArtificialViscosity<D>::PairTerms ArtificialViscosity<D>::pair_terms(const Particles<D>& p,
                                                                              const EffectSet<D>&) {
  const Settings& s = settings_;
  const Eigen::Index n = p.size();
  alpha_effective_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    double a = s.time_dependent() ? p.alpha[i] : s.alpha;
    if (s.balsara) {
      const double div = std::abs(p.velocity_divergence[i]);
      const double curl = p.velocity_curl[i];
      const double floor = 1e-4 * p.sound_speed[i] / p.smoothing_length[i];
      const double denominator = div + curl + floor;
      a *= denominator > 0.0 ? div / denominator : 1.0;
    }
    alpha_effective_[i] = a;
  }
  return ViscosityPairTerm{alpha_effective_.data(), s.beta};
}

template <int D>
void ArtificialViscosity<D>::advance(Particles<D>& p, const ActiveSet& active,
                                     const StepLengths& step) const {
  const Eigen::Index n = p.size();
  const Settings& s = settings_;
  if (s.switch_kind == ViscositySwitch::morris_monaghan) {
    for (Eigen::Index k = 0; k < active.size(); ++k) {
      const Eigen::Index i = active.index(k);
      const double dt = step.of(i);
      const double c = std::max(p.sound_speed[i], 1e-300);
      const double rate_decay = s.decay * c / p.smoothing_length[i];  // 1/τ
      const double source = std::max(-p.velocity_divergence[i], 0.0);
      p.alpha[i] = relax_exactly(p.alpha[i], s.alpha_min * rate_decay + source * s.alpha_max,
                                 rate_decay + source, dt);
    }
  }
  if (s.cullen_dehnen()) {
    const bool first = p.velocity_divergence_previous.size() != n;
    if (first) p.velocity_divergence_previous = p.velocity_divergence;
    for (Eigen::Index k = 0; k < active.size(); ++k) {
      const Eigen::Index i = active.index(k);
      const double dt = step.of(i);
      const double h = p.smoothing_length[i];
      const double div_rate =
          dt != 0.0 ? (p.velocity_divergence[i] - p.velocity_divergence_previous[i]) / dt : 0.0;
      const double A = p.viscosity_limiter[i] * std::max(-div_rate, 0.0);
      // Cullen & Dehnen (2010) eqs. 13-14 measure A and the decay against
      // the pair signal velocity; Price et al. (2018) eqs. 44-46 against the
      // sound speed, with A weighted 10x and α_loc capped at α_max.
      double speed, alpha_loc;
      if (s.switch_kind == ViscositySwitch::price_2018) {
        speed = std::max(p.sound_speed[i], 1e-300);
        alpha_loc = std::min(s.alpha_max, 10.0 * h * h * A / (speed * speed));
      } else {
        speed = std::max(p.signal_velocity[i], 1e-300);
        alpha_loc = s.alpha_max * h * h * A / (speed * speed + h * h * A);
      }
      alpha_loc = std::max(s.alpha_min, alpha_loc);
      if (p.alpha[i] < alpha_loc)
        p.alpha[i] = alpha_loc;
      else
        p.alpha[i] =
            alpha_loc + (p.alpha[i] - alpha_loc) * std::exp(-std::abs(dt) * s.decay * speed / h);
      p.velocity_divergence_previous[i] = p.velocity_divergence[i];
    }
  }
}

template class ArtificialViscosity<1>;
template class ArtificialViscosity<2>;
template class ArtificialViscosity<3>;

namespace {

// Codes use alpha <= 1 and beta = 2 (FIELD-NOTES); the ceilings are ten
// times that, so a typo like 1e308 is refused, not run.
Schema viscosity_keys() {
  return {
      real_key("effects.artificial_viscosity.alpha", 1.0, "viscosity parameter alpha", 0.0, 10.0),
      real_key("effects.artificial_viscosity.beta", 2.0, "signal-velocity coefficient beta", 0.0,
               20.0),
      bool_key("effects.artificial_viscosity.balsara", false, "Balsara (1995) shear limiter"),
      string_key("effects.artificial_viscosity.switch", "none",
                 "time-dependent alpha_i (Morris & Monaghan 1997; Cullen & Dehnen 2010; "
                 "Price et al. 2018)",
                 viscosity_switch_names()),
      real_key("effects.artificial_viscosity.alpha_min", 0.1, "switch: floor of alpha_i", 0.0,
               10.0),
      real_key("effects.artificial_viscosity.alpha_max", 1.0, "switch: ceiling of alpha_i", 0.0,
               10.0),
      real_key("effects.artificial_viscosity.decay", 0.1,
               "switch: decay constant l in tau = h / (l c), h / (l v_sig) for cullen_dehnen", 0.0,
               10.0, true),
  };
}

void read_viscosity(const Config& c, const std::string& source, EffectSettings& effects) {
  ViscositySettings v;
  v.alpha = c.real("effects.artificial_viscosity.alpha");
  v.beta = c.real("effects.artificial_viscosity.beta");
  v.balsara = c.boolean("effects.artificial_viscosity.balsara");
  v.switch_kind = viscosity_switch_from_name(c.string("effects.artificial_viscosity.switch"));
  v.alpha_min = c.real("effects.artificial_viscosity.alpha_min");
  v.alpha_max = c.real("effects.artificial_viscosity.alpha_max");
  v.decay = c.real("effects.artificial_viscosity.decay");
  if (v.time_dependent())
    require_floor_below_ceiling(source, "effects.artificial_viscosity.alpha_min", v.alpha_min,
                                "alpha_max", v.alpha_max);
  effects.viscosity = v;
}

}  // namespace

EffectEntry artificial_viscosity_entry() {
  return {"artificial_viscosity",
          "pair term: Monaghan (1997) viscosity, optional Balsara limiter and alpha switch",
          &viscosity_keys, &read_viscosity};
}

}  // namespace sph
