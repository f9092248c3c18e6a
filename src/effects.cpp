#include "sph/effects.hpp"

#include <cmath>

namespace sph {

const std::vector<std::string>& known_effects() {
  static const std::vector<std::string> names{"artificial_viscosity", "artificial_conductivity",
                                              "external_gravity"};
  return names;
}

template <int D>
void allocate_effect_fields(Particles<D>& p, const EffectSettings& effects) {
  // A time-dependent α starts at alpha (the scene's initial value); with no
  // switch no α field exists at all.
  if (effects.viscosity && effects.viscosity_settings.time_dependent() &&
      p.alpha.size() != p.size())
    p.alpha.setConstant(p.size(), effects.viscosity_settings.alpha);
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
void advance_viscosity_switch(Particles<D>& p, const ViscositySettings& s, double dt) {
  if (!s.time_dependent()) return;
  const Eigen::Index n = p.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double c = std::max(p.sound_speed[i], 1e-300);
    const double rate_decay = s.decay * c / p.smoothing_length[i];  // 1/τ
    const double source = std::max(-p.velocity_divergence[i], 0.0);
    // dα/dt = A - B α with A = α_min/τ + S α_max, B = 1/τ + S.
    const double A = s.alpha_min * rate_decay + source * s.alpha_max;
    const double B = rate_decay + source;
    const double equilibrium = A / B;
    p.alpha[i] = equilibrium + (p.alpha[i] - equilibrium) * std::exp(-B * std::abs(dt));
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
  template void advance_viscosity_switch<D>(Particles<D>&, const ViscositySettings&, double); \
  template void apply_external_gravity<D>(Particles<D>&, const std::array<double, 3>&);      \
  template double gravity_potential_energy<D>(const Particles<D>&, const std::array<double, 3>&);
SPH_INSTANTIATE(1)
SPH_INSTANTIATE(2)
SPH_INSTANTIATE(3)
#undef SPH_INSTANTIATE

}  // namespace sph
