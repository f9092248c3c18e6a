// What every effect is, in one place. An effect is a class template E<D>
// built once per run from its settings (the scene's [effects.NAME] table,
// read by src/effects/NAME.cpp) and held by the right-hand side. It states
// what it contributes through these members, each of which may do nothing:
//
//   void request(GradientRequest&) const      what the gradient pass must compute for it
//   void allocate(Particles<D>&) const        its per-particle fields (none when off)
//   PairTerms pair_terms(const Particles<D>&, const EffectSet<D>&)
//                                             per pass: a std::variant of the pair
//                                             terms it adds to the force loop
//                                             (std::variant<NoPairTerm> for none)
//   void apply(Particles<D>&, const ActiveSet&) const
//                                             body term, after the force loop
//   void advance(Particles<D>&, const ActiveSet&, const StepLengths&) const
//                                             its evolved state, after each step
//                                             of the particles that took one
//   double potential_energy(const Particles<D>&) const   for energy accounting
//
// A pair term is a small value type: begin(i) loads what it needs of particle
// i once, add(pair, along, du) adds its share of one pair. Pair forces are
// central: a term adds to `along`, and particle i's acceleration gains
// -along dx; it adds its heating to du. (With no vector in its interface,
// the force loop runs the terms in SIMD lanes.) The force loop is a
// template over the pair-term types of the enabled effects (a fold, in the
// order of the effect list), instantiated once per combination and chosen
// once per pass by std::visit: an effect that is off is not in the loop.
#pragma once

#include <cstdint>

#include "sph/active_set.hpp"
#include "sph/types.hpp"

namespace sph {

// What the velocity-gradient pass computes beyond ∇·v and |∇×v|, and whether
// it runs at all.
struct GradientRequest {
  bool velocity_gradients = false;     // ∇·v and |∇×v|
  bool cullen_dehnen_limiter = false;  // ξ_i of Cullen & Dehnen (2010) eq. 18
  bool energy_laplacian = false;       // ∇²u for the conductivity switch
  bool any() const { return velocity_gradients || cullen_dehnen_limiter || energy_laplacian; }
  // ∇²u alone: the force pass sums it (compute_forces), and no gradient
  // pass runs.
  bool laplacian_only() const {
    return energy_laplacian && !velocity_gradients && !cullen_dehnen_limiter;
  }
};

// One pair i-j as the force loop sees it; every pair term reads from here.
// F_i, F_j are (dW/dr)/r at h_i and at h_j, so ∇_i W(h_i) = F_i dx, with
// dx = x_i - x_j (minimum image).
struct Pair {
  std::int32_t j;
  double r;
  double Fi, Fj;
  double mj;
  double rhoi, rhoj;
  double ci, cj;
  double ui, uj;
  double Pi, Pj;
  double vdotr;     // v_ij · dx
  double approach;  // max(-v_ij · r̂, 0)
};

// The pair term of an effect that has none: compiles away.
struct NoPairTerm {
  void begin(Eigen::Index) {}
  void add(const Pair&, double&, double&) const {}
};

}  // namespace sph
