// Sedov–Taylor blast wave, standard case, after Kamm & Timmes (2007),
// "On efficient generation of numerically robust Sedov solutions",
// LA-UR-07-2849, with omega = 0 (uniform ambient density). Equation numbers
// are theirs.
//
// Their closed form gives lambda = r / R and the scaled density, velocity and
// pressure as functions of the similarity velocity V in [V_0, V_2]. Near the
// centre lambda ~ (c V - 1)^(-alpha_2) with a small exponent, so V is pinned
// to V_0 = 1/c far below double resolution; we therefore use y = log(c V - 1)
// as the independent variable and evaluate every factor by its logarithm.
// Both the energy integral (which fixes alpha, hence xi0) and the inversion
// lambda -> y are done in y, where the profile is smooth and the centre is
// at y -> -infinity.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "sph/analytic.hpp"

namespace sph::analytic {

namespace {

// Nodes and weights of n-point Gauss–Legendre quadrature on [-1, 1], by Newton
// iteration on P_n from the Chebyshev-like first guesses.
template <int N>
struct GaussLegendre {
  std::array<double, N> nodes{};
  std::array<double, N> weights{};
  GaussLegendre() {
    for (int i = 0; i < N; ++i) {
      double x = std::cos(std::numbers::pi * (i + 0.75) / (N + 0.5));
      double dp = 1.0;
      for (int iteration = 0; iteration < 100; ++iteration) {
        double p0 = 1.0, p1 = x;
        for (int k = 2; k <= N; ++k) {
          const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = N * (x * p1 - p0) / (x * x - 1.0);
        const double step = p1 / dp;
        x -= step;
        if (std::abs(step) < 1e-16) break;
      }
      nodes[i] = x;
      weights[i] = 2.0 / ((1.0 - x * x) * dp * dp);
    }
  }
};

// 8-point Gauss–Legendre rule on [a, b].
template <typename F>
double gauss_legendre_8(const F& f, double a, double b) {
  static const GaussLegendre<8> rule;
  const double mid = 0.5 * (a + b), half = 0.5 * (b - a);
  double sum = 0.0;
  for (int k = 0; k < 8; ++k) sum += rule.weights[k] * f(mid + half * rule.nodes[k]);
  return half * sum;
}

// Bisects [a, b] until the halves agree with the whole to `tolerance`, or the
// shared budget of rule evaluations runs out (round-off can make the
// criterion unreachable, e.g. for gamma close to 2).
template <typename F>
double adaptive_gauss_legendre(const F& f, double a, double b, double whole, double tolerance,
                               int& budget) {
  const double mid = 0.5 * (a + b);
  const double left = gauss_legendre_8(f, a, mid);
  const double right = gauss_legendre_8(f, mid, b);
  budget -= 2;
  if (budget <= 0 || std::abs(left + right - whole) <= tolerance) return left + right;
  return adaptive_gauss_legendre(f, a, mid, left, tolerance, budget) +
         adaptive_gauss_legendre(f, mid, b, right, tolerance, budget);
}

// Surface of the unit "sphere" in D dimensions: the planar case counts both
// sides of the plane (see the energy convention in the header).
double unit_surface(int dimension) {
  switch (dimension) {
    case 1:
      return 2.0;
    case 2:
      return 2.0 * std::numbers::pi;
    default:
      return 4.0 * std::numbers::pi;
  }
}

}  // namespace

SedovTaylor::SedovTaylor(int dimension, double gamma, double energy, double rho0)
    : dimension_(dimension), gamma_(gamma), energy_(energy), rho0_(rho0) {
  if (dimension < 1 || dimension > 3) {
    throw std::invalid_argument("SedovTaylor: dimension must be 1, 2 or 3");
  }
  if (!(gamma > 1.0) || !std::isfinite(gamma)) {
    throw std::invalid_argument("SedovTaylor: gamma must be > 1");
  }
  // V_2 < V* (Kamm & Timmes eq. 19) selects the standard solution; for
  // omega = 0 it fails only in 3D, at gamma >= 7.
  if (dimension == 3 && gamma >= 7.0) {
    throw std::invalid_argument("SedovTaylor: the standard solution needs gamma < 7 in 3D");
  }
  if (std::abs(gamma - 2.0) <= 1e-6) {
    throw std::invalid_argument(
        "SedovTaylor: gamma = 2 is the singular omega_3 case, not implemented");
  }
  if (!(energy > 0.0) || !(rho0 > 0.0) || !std::isfinite(energy) || !std::isfinite(rho0)) {
    throw std::invalid_argument("SedovTaylor: energy and rho0 must be positive");
  }

  const double j = dimension;
  const double g = gamma;
  const double xg2 = j + 2.0;
  const double denom2 = 2.0 * (g - 1.0) + j;
  const double denom3 = j * (2.0 - g);
  // Exponents, eqs. 42–47.
  a0_ = 2.0 / xg2;
  a2_ = -(g - 1.0) / denom2;
  a1_ = xg2 * g / (2.0 + j * (g - 1.0)) * (2.0 * j * (2.0 - g) / (g * xg2 * xg2) - a2_);
  a3_ = j / denom2;
  a4_ = xg2 * j * a1_ / denom3;
  a5_ = -2.0 * j / denom3;
  // Coefficients of x1..x4, eqs. 33–37.
  a_ = 0.25 * xg2 * (g + 1.0);
  b_ = (g + 1.0) / (g - 1.0);
  c_ = 0.5 * xg2 * g;
  d_ = xg2 * (g + 1.0) / (xg2 * (g + 1.0) - 2.0 * (2.0 + j * (g - 1.0)));
  e_ = 0.5 * (2.0 + j * (g - 1.0));
  // At the shock V_2 = 4 / ((D+2)(gamma+1)), so c V_2 - 1 = (gamma-1)/(gamma+1).
  y_shock_ = std::log((g - 1.0) / (g + 1.0));

  alpha_ = energy_integral();
  xi0_ = std::pow(alpha_, -1.0 / xg2);
}

SedovTaylor::Profile SedovTaylor::profile(double y) const {
  const double j = dimension_;
  const double w = std::exp(y);  // c V - 1
  const double v = (1.0 + w) / c_;
  // Logarithms of x1..x4 (eqs. 29–32); log x2 = log b + y exactly.
  const double log_x1 = std::log(a_ * v);
  const double log_x2 = std::log(b_) + y;
  const double x3 = d_ * (1.0 - e_ * v);
  const double log_x3 = std::log(x3);
  const double log_x4 = std::log(b_ * (1.0 - (1.0 + w) / gamma_));
  Profile p{};
  // Eqs. 38, 40, 41 with omega = 0.
  p.lambda = std::exp(-a0_ * log_x1 - a2_ * log_x2 - a1_ * log_x3);
  p.v = v;
  p.g = std::exp(a3_ * log_x2 + a4_ * log_x3 + a5_ * log_x4);
  p.h = std::exp(a0_ * j * log_x1 + (a4_ - 2.0 * a1_) * log_x3 + (1.0 + a5_) * log_x4);
  // d/dy = w d/dw applied to log(lambda); dV/dw = 1/c.
  p.dlog_lambda = -a0_ * w / (1.0 + w) - a2_ + a1_ * d_ * e_ * w / (c_ * x3);
  return p;
}

// alpha = E t^2 / (rho0 R^(D+2)) = S_D * integral over 0 < lambda < 1 of
//   [ (rho/rho0) (u t/R)^2 / 2 + (p t^2 / (rho0 R^2)) / (gamma-1) ] lambda^(D-1),
// with rho/rho0 = b g, u t/R = V lambda and p t^2/(rho0 R^2) = 8 h / ((D+2)^2 (gamma+1))
// (Kamm & Timmes eqs. 56–59). In y, d lambda = lambda dlog_lambda dy.
double SedovTaylor::energy_integral() const {
  const int j = dimension_;
  const double g = gamma_;
  const double pressure_scale = 8.0 / ((j + 2.0) * (j + 2.0) * (g + 1.0) * (g - 1.0));
  const auto integrand = [&](double y) {
    const Profile p = profile(y);
    const double kinetic = 0.5 * b_ * p.g * p.v * p.v * p.lambda * p.lambda;
    return (kinetic + pressure_scale * p.h) * std::pow(p.lambda, j) * p.dlog_lambda;
  };
  // Towards the centre the integrand decays at least like lambda^D ~ exp(D |alpha_2| y);
  // stop where that factor is e^-50, far below double precision. The profile
  // can be a thin shell behind the shock (gamma -> 1, or gamma -> 7 in 3D), so
  // the panels are graded geometrically towards the shock and each is refined
  // adaptively.
  const double length = 50.0 / (j * -a2_);
  constexpr int kGrading = 40;
  std::array<double, kGrading + 2> edges{};
  for (int k = 0; k <= kGrading; ++k) edges[k] = y_shock_ - length * std::ldexp(1.0, -k);
  edges[kGrading + 1] = y_shock_;
  std::array<double, kGrading + 1> coarse{};
  double estimate = 0.0;
  for (int k = 0; k <= kGrading; ++k) {
    coarse[k] = gauss_legendre_8(integrand, edges[k], edges[k + 1]);
    estimate += coarse[k];
  }
  int budget = 100000;
  double sum = 0.0;
  for (int k = 0; k <= kGrading; ++k) {
    sum += adaptive_gauss_legendre(integrand, edges[k], edges[k + 1], coarse[k],
                                   1e-14 * std::abs(estimate), budget);
  }
  return unit_surface(j) * sum;
}

// Solves log lambda(y) = log(lambda) by Newton's method on a bracket; log lambda
// is close to linear in y (slope -alpha_2 towards the centre).
double SedovTaylor::solve_for_y(double lambda) const {
  const double target = std::log(lambda);
  double hi = y_shock_;
  double lo = y_shock_ + 2.0 * target / -a2_ - 1.0;
  while (std::log(profile(lo).lambda) > target) lo = y_shock_ + 2.0 * (lo - y_shock_);
  double y = y_shock_ + target / -a2_;
  if (!(y > lo && y < hi)) y = 0.5 * (lo + hi);
  for (int iteration = 0; iteration < 200; ++iteration) {
    const Profile p = profile(y);
    const double f = std::log(p.lambda) - target;
    if (f == 0.0) break;
    (f < 0.0 ? lo : hi) = y;
    double next = y - f / p.dlog_lambda;
    if (!std::isfinite(next) || next <= lo || next >= hi) next = 0.5 * (lo + hi);
    const bool converged = std::abs(next - y) <= 1e-15 * std::max(1.0, std::abs(next));
    y = next;
    if (converged || hi - lo <= 1e-15 * std::max(1.0, std::abs(hi))) break;
  }
  return y;
}

double SedovTaylor::shock_radius(double t) const {
  return xi0_ * std::pow(energy_ * t * t / rho0_, 1.0 / (dimension_ + 2.0));
}

GasState SedovTaylor::sample(double r, double t) const {
  r = std::abs(r);
  const GasState ambient{rho0_, 0.0, 0.0};
  if (!(t > 0.0)) return ambient;
  const double radius = shock_radius(t);
  if (r > radius) return ambient;
  const double g = gamma_;
  // Strong-shock jump, eqs. 12–15.
  const double shock_speed = 2.0 / (dimension_ + 2.0) * radius / t;
  const double rho2 = b_ * rho0_;
  const double p2 = 2.0 * rho0_ * shock_speed * shock_speed / (g + 1.0);
  if (r == 0.0) {
    // Centre, V = V_0: the density vanishes, the pressure does not.
    const Profile p = profile(-std::numeric_limits<double>::infinity());
    return {0.0, 0.0, p2 * p.h};
  }
  const Profile p = profile(solve_for_y(r / radius));
  return {rho2 * p.g, p.v * r / t, p2 * p.h};
}

}  // namespace sph::analytic
