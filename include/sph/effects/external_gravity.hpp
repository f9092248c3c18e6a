// External gravity (effect "external_gravity"): a body term, the uniform
// acceleration g added to every particle after the force loop, with the
// potential energy -Σ m g·x of the uniform field for energy accounting.
#pragma once

#include <array>
#include <variant>

#include "sph/effects/contract.hpp"
#include "sph/particles.hpp"

namespace sph {

template <int D>
struct EffectSet;

struct GravitySettings {
  std::array<double, 3> acceleration{0.0, 0.0, 0.0};
};

template <int D>
class ExternalGravity {
 public:
  using Settings = GravitySettings;
  using PairTerms = std::variant<NoPairTerm>;
  explicit ExternalGravity(const Settings& settings) : settings_(settings) {}
  const Settings& settings() const { return settings_; }

  void request(GradientRequest&) const {}
  void allocate(Particles<D>&) const {}
  PairTerms pair_terms(const Particles<D>&, const EffectSet<D>&) { return NoPairTerm{}; }
  void apply(Particles<D>& particles, const ActiveSet& active) const;
  void advance(Particles<D>&, const ActiveSet&, const StepLengths&) const {}
  double potential_energy(const Particles<D>& particles) const;

 private:
  Settings settings_;
};

}  // namespace sph
