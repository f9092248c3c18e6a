#include "sph/effects/external_gravity.hpp"

#include <algorithm>

#include "sph/effects.hpp"
#include "sph/registry.hpp"

namespace sph {

template <int D>
void ExternalGravity<D>::apply(Particles<D>& p, const ActiveSet& active) const {
  Vec<D> a;
  for (int k = 0; k < D; ++k) a[k] = settings_.acceleration[k];
  if (active.is_all()) {
    p.acceleration.colwise() += a;
    return;
  }
  for (Eigen::Index k = 0; k < active.size(); ++k) p.acceleration.col(active.index(k)) += a;
}

template <int D>
double ExternalGravity<D>::potential_energy(const Particles<D>& p) const {
  Vec<D> a;
  for (int k = 0; k < D; ++k) a[k] = settings_.acceleration[k];
  return -(p.mass.transpose() * (a.transpose() * p.position).transpose())(0);
}

template class ExternalGravity<1>;
template class ExternalGravity<2>;
template class ExternalGravity<3>;

namespace {

Schema gravity_keys() {
  return {real_list_key("effects.external_gravity.acceleration", "[0.0, 0.0, 0.0]",
                        "uniform acceleration (x, y, z)", 3)};
}

void read_gravity(const Config& c, const std::string&, EffectSettings& effects) {
  GravitySettings g;
  const auto a = c.real_list("effects.external_gravity.acceleration");
  std::copy(a.begin(), a.end(), g.acceleration.begin());
  effects.gravity = g;
}

}  // namespace

EffectEntry external_gravity_entry() {
  return {"external_gravity", "body term: a uniform acceleration", &gravity_keys, &read_gravity};
}

}  // namespace sph
