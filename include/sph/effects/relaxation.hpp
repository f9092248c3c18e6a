// The exact solution over a step of the linear rate equation that the
// switches use (Morris & Monaghan 1997; Price 2008): dα/dt = A - B α, so
//   α(t + dt) = α_eq + (α - α_eq) e^{-B |dt|},  α_eq = A / B,
// stable for any step, which an explicit update of this stiff equation is not.
#pragma once

#include <cmath>

namespace sph {

inline double relax_exactly(double alpha, double A, double B, double dt) {
  const double equilibrium = A / B;
  return equilibrium + (alpha - equilibrium) * std::exp(-B * std::abs(dt));
}

}  // namespace sph
