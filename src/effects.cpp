#include "sph/effects.hpp"

#include "sph/choices.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace sph {

const std::vector<std::string>& known_effects() {
  static const std::vector<std::string> names{"artificial_viscosity", "artificial_conductivity",
                                              "external_gravity"};
  return names;
}

const std::vector<std::string>& viscosity_switch_names() {
  static const std::vector<std::string> names{"none", "morris_monaghan", "cullen_dehnen"};
  return names;
}

ViscositySwitch viscosity_switch_from_name(const std::string& name) {
  return choice_from_name<ViscositySwitch>(viscosity_switch_names(), name, "viscosity switch");
}

const std::vector<std::string>& conductivity_switch_names() {
  static const std::vector<std::string> names{"none", "price_2008"};
  return names;
}

ConductivitySwitch conductivity_switch_from_name(const std::string& name) {
  return choice_from_name<ConductivitySwitch>(conductivity_switch_names(), name,
                                              "conductivity switch");
}

template <int D>
void allocate_effect_fields(Particles<D>& p, const EffectSettings& effects) {
  // A time-dependent α starts at alpha (the scene's initial value); with no
  // switch no α field exists at all.
  const ViscositySettings& vs = effects.viscosity_settings;
  if (effects.viscosity && vs.time_dependent() && p.alpha.size() != p.size())
    p.alpha.setConstant(p.size(), vs.alpha);
  // A switched α_u,i starts at its floor: conduction only where |∇²u| asks
  // for it (a cold ambient gas would otherwise keep α_u = α_u,max until the
  // shock arrives, τ = h / (l v_sig) being long where v_sig is small).
  if (effects.conductivity && effects.conductivity_settings.switched() &&
      p.alpha_u.size() != p.size())
    p.alpha_u.setConstant(p.size(), effects.conductivity_settings.alpha_u_min);
}

template <int D>
void effective_viscosity(const Particles<D>& p, const ViscositySettings& s,
                         ScalarArray& alpha_effective) {
  const Eigen::Index n = p.size();
  alpha_effective.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    double a = s.time_dependent() ? p.alpha[i] : s.alpha;
    if (s.balsara) {
      const double div = std::abs(p.velocity_divergence[i]);
      const double curl = p.velocity_curl[i];
      const double floor = 1e-4 * p.sound_speed[i] / p.smoothing_length[i];
      const double denominator = div + curl + floor;
      a *= denominator > 0.0 ? div / denominator : 1.0;
    }
    alpha_effective[i] = a;
  }
}

template <int D>
void effective_conductivity(const Particles<D>& p, const EffectSettings& effects,
                            ScalarArray& alpha_u_effective) {
  const ConductivitySettings& cs = effects.conductivity_settings;
  const ViscositySettings& vs = effects.viscosity_settings;
  const Eigen::Index n = p.size();
  alpha_u_effective.resize(n);
  const bool limited = cs.switched() && effects.viscosity && vs.time_dependent() && vs.alpha_max > 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    double a = cs.switched() ? p.alpha_u[i] : cs.alpha_u;
    if (limited) a = std::min(a, cs.alpha_u * std::max(0.0, 1.0 - p.alpha[i] / vs.alpha_max));
    alpha_u_effective[i] = a;
  }
}

namespace {

// α ← α_eq + (α - α_eq) e^{-B dt} for dα/dt = A - B α.
double relax_exactly(double alpha, double A, double B, double dt) {
  const double equilibrium = A / B;
  return equilibrium + (alpha - equilibrium) * std::exp(-B * std::abs(dt));
}

}  // namespace

template <int D>
void advance_effect_switches(Particles<D>& p, const EffectSettings& effects, double dt) {
  const Eigen::Index n = p.size();
  const ViscositySettings& s = effects.viscosity_settings;
  if (effects.viscosity && s.switch_kind == ViscositySwitch::morris_monaghan) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const double c = std::max(p.sound_speed[i], 1e-300);
      const double rate_decay = s.decay * c / p.smoothing_length[i];  // 1/τ
      const double source = std::max(-p.velocity_divergence[i], 0.0);
      p.alpha[i] = relax_exactly(p.alpha[i], s.alpha_min * rate_decay + source * s.alpha_max,
                                 rate_decay + source, dt);
    }
  }
  if (effects.viscosity && s.cullen_dehnen()) {
    const bool first = p.velocity_divergence_previous.size() != n;
    if (first) p.velocity_divergence_previous = p.velocity_divergence;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double h = p.smoothing_length[i];
      const double vsig = std::max(p.signal_velocity[i], 1e-300);
      const double div_rate =
          dt != 0.0 ? (p.velocity_divergence[i] - p.velocity_divergence_previous[i]) / dt : 0.0;
      const double A = p.viscosity_limiter[i] * std::max(-div_rate, 0.0);
      const double alpha_loc =
          std::max(s.alpha_min, s.alpha_max * h * h * A / (vsig * vsig + h * h * A));
      if (p.alpha[i] < alpha_loc)
        p.alpha[i] = alpha_loc;
      else
        p.alpha[i] = alpha_loc + (p.alpha[i] - alpha_loc) * std::exp(-std::abs(dt) * s.decay * vsig / h);
    }
    p.velocity_divergence_previous = p.velocity_divergence;
  }
  const ConductivitySettings& cs = effects.conductivity_settings;
  if (effects.conductivity && cs.switched()) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const double h = p.smoothing_length[i];
      const double rate_decay = cs.decay * std::max(p.signal_velocity[i], 1e-300) / h;
      const double u = p.internal_energy[i];
      const double source = u > 0.0 ? h * std::abs(p.energy_laplacian[i]) / std::sqrt(u) : 0.0;
      p.alpha_u[i] = relax_exactly(p.alpha_u[i], cs.alpha_u_min * rate_decay + source * cs.alpha_u,
                                   rate_decay + source, dt);
    }
  }
}

template <int D>
void apply_external_gravity(Particles<D>& p, const std::array<double, 3>& g) {
  Vec<D> a;
  for (int k = 0; k < D; ++k) a[k] = g[k];
  p.acceleration.colwise() += a;
}

template <int D>
double gravity_potential_energy(const Particles<D>& p, const std::array<double, 3>& g) {
  Vec<D> a;
  for (int k = 0; k < D; ++k) a[k] = g[k];
  return -(p.mass.transpose() * (a.transpose() * p.position).transpose())(0);
}

#define SPH_INSTANTIATE(D)                                                                   \
  template void allocate_effect_fields<D>(Particles<D>&, const EffectSettings&);             \
  template void effective_viscosity<D>(const Particles<D>&, const ViscositySettings&,        \
                                       ScalarArray&);                                        \
  template void effective_conductivity<D>(const Particles<D>&, const EffectSettings&,      \
                                          ScalarArray&);                                   \
  template void advance_effect_switches<D>(Particles<D>&, const EffectSettings&, double);   \
  template void apply_external_gravity<D>(Particles<D>&, const std::array<double, 3>&);      \
  template double gravity_potential_energy<D>(const Particles<D>&, const std::array<double, 3>&);
SPH_INSTANTIATE(1)
SPH_INSTANTIATE(2)
SPH_INSTANTIATE(3)
#undef SPH_INSTANTIATE

}  // namespace sph
