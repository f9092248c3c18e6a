// The solver a scene names, built in one place for the run and for every
// test: its kernel, equation of state, density settings and effects in a
// right-hand side over the box, driven by its integrator (the registry's
// factory). Nothing else constructs these from a scene.
#pragma once

#include <memory>

#include "sph/domain.hpp"
#include "sph/integrate.hpp"
#include "sph/right_hand_side.hpp"
#include "sph/scene.hpp"

namespace sph {

template <int D>
class Solver {
 public:
  Solver(const Scene& scene, const Domain<D>& domain);
  Solver(const Solver&) = delete;  // the integrator holds the right-hand side
  Solver& operator=(const Solver&) = delete;

  RightHandSide<D>& rhs() { return rhs_; }
  const RightHandSide<D>& rhs() const { return rhs_; }
  Integrator<D>& integrator() { return *integrator_; }
  const Integrator<D>& integrator() const { return *integrator_; }

 private:
  RightHandSide<D> rhs_;
  std::unique_ptr<Integrator<D>> integrator_;
};

// The right-hand side alone, as the solver builds it (for tests of one pass).
template <int D>
RightHandSide<D> make_right_hand_side(const Scene& scene, const Domain<D>& domain);

}  // namespace sph
