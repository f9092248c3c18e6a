// The optional physics a scene names in effects.enabled, and nothing else.
// Each effect is one header in include/sph/effects/ and one source in
// src/effects/ (its settings, its scene keys, its physics), following the
// contract in effects/contract.hpp:
//   artificial_viscosity     pair term, with an evolved α_i when switched
//   artificial_conductivity  pair term, with an evolved α_u,i when switched
//   external_gravity         body term
// This header is the list of them: the settings a scene resolves to, and the
// set of effect objects a right-hand side holds. Adding an effect adds one
// member to each (in the order its pair term joins the force loop) and one
// line to the registry (src/registry.cpp).
#pragma once

#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <variant>
#include <vector>

#include "sph/effects/artificial_conductivity.hpp"
#include "sph/effects/artificial_viscosity.hpp"
#include "sph/effects/external_gravity.hpp"

namespace sph {

// Each effect's settings, present when the scene enables it.
struct EffectSettings {
  std::optional<ViscositySettings> viscosity;
  std::optional<ConductivitySettings> conductivity;
  std::optional<GravitySettings> gravity;
  std::vector<std::string> enabled;  // as the scene named them
};

// An effect's pair-term variant with NoPairTerm added in front: what the
// force loop gets for it when it is off.
template <class Variant>
struct WithNoPairTerm;
template <class... T>
struct WithNoPairTerm<std::variant<T...>> {
  using type = std::variant<NoPairTerm, T...>;
};
template <>
struct WithNoPairTerm<std::variant<NoPairTerm>> {
  using type = std::variant<NoPairTerm>;
};

// The enabled effects of one run, built once from their settings.
template <int D>
struct EffectSet {
  std::optional<ArtificialViscosity<D>> viscosity;
  std::optional<ArtificialConductivity<D>> conductivity;
  std::optional<ExternalGravity<D>> gravity;

  EffectSet() = default;
  explicit EffectSet(const EffectSettings& settings) {
    if (settings.viscosity) viscosity.emplace(*settings.viscosity);
    if (settings.conductivity) conductivity.emplace(*settings.conductivity);
    if (settings.gravity) gravity.emplace(*settings.gravity);
  }

  // Calls f(effect) for every enabled effect, in the order above.
  template <class F>
  void for_each(F&& f) {
    std::apply([&](auto&... effect) { ((effect ? f(*effect) : void()), ...); }, members());
  }
  template <class F>
  void for_each(F&& f) const {
    std::apply([&](const auto&... effect) { ((effect ? f(*effect) : void()), ...); }, members());
  }

  // The pair terms of this pass, one variant per effect (NoPairTerm when it
  // is off), in the order above: the force loop's template arguments.
  auto pair_terms(const Particles<D>& p) {
    return std::apply([&](auto&... effect) { return std::make_tuple(terms_of(effect, p)...); },
                      members());
  }

 private:
  auto members() { return std::tie(viscosity, conductivity, gravity); }
  auto members() const { return std::tie(viscosity, conductivity, gravity); }

  template <class E>
  auto terms_of(std::optional<E>& effect, const Particles<D>& p) {
    using Terms = typename WithNoPairTerm<typename E::PairTerms>::type;
    if (!effect) return Terms(NoPairTerm{});
    return std::visit([](const auto& term) { return Terms(term); }, effect->pair_terms(p, *this));
  }
};

// The pair terms of one pass: a tuple with one variant per effect.
template <int D>
using PairTermSet =
    decltype(std::declval<EffectSet<D>&>().pair_terms(std::declval<const Particles<D>&>()));

}  // namespace sph
