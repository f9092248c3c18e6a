// Noh implosion, Noh (1987), J. Comput. Phys. 72, 78, section 6, for any
// gamma and D = 1, 2, 3 (planar, cylindrical, spherical).
//
// Ahead of the shock the gas is still in free fall at unit speed; converging
// flow compresses it as rho0 (1 + t/r)^(D-1) (mass conservation of the
// inflow). The shock moves out at u_s = (gamma-1)/2, which is what the jump
// conditions allow for gas brought to rest behind it; the jump in density is
// then (gamma+1)/(gamma-1) on top of the pre-shock value
// rho0 (1 + 1/u_s)^(D-1) = rho0 ((gamma+1)/(gamma-1))^(D-1).
#include <cmath>
#include <stdexcept>

#include "sph/analytic.hpp"

namespace sph::analytic {

Noh::Noh(int dimension, double gamma, double rho0)
    : dimension_(dimension), gamma_(gamma), rho0_(rho0) {
  if (dimension < 1 || dimension > 3) {
    throw std::invalid_argument("Noh: dimension must be 1, 2 or 3");
  }
  if (!(gamma > 1.0) || !std::isfinite(gamma)) {
    throw std::invalid_argument("Noh: gamma must be > 1");
  }
  if (!(rho0 > 0.0) || !std::isfinite(rho0)) {
    throw std::invalid_argument("Noh: rho0 must be positive");
  }
}

double Noh::shock_radius(double t) const {
  return 0.5 * (gamma_ - 1.0) * t;
}

GasState Noh::sample(double r, double t) const {
  r = std::abs(r);
  if (!(t > 0.0)) return {rho0_, -1.0, 0.0};
  const double compression = (gamma_ + 1.0) / (gamma_ - 1.0);
  if (r < shock_radius(t)) {
    // Momentum jump in the shock frame: p2 = rho1 (1 + u_s) * 1, with
    // 1 + u_s = (gamma+1)/2; equivalently e2 = 1/2, the inflow's kinetic energy.
    const double rho1 = rho0_ * std::pow(compression, dimension_ - 1);
    return {rho1 * compression, 0.0, 0.5 * (gamma_ + 1.0) * rho1};
  }
  return {rho0_ * std::pow(1.0 + t / r, dimension_ - 1), -1.0, 0.0};
}

}  // namespace sph::analytic
