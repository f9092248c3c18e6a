// Exact Riemann solver for the ideal gas, Toro (2009) ch. 4. Equation numbers
// below refer to that chapter; the start guess is Toro's adaptive choice of
// section 9.5.1.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "sph/analytic.hpp"

namespace sph::analytic {

namespace {

bool finite_non_negative(double x) {
  return std::isfinite(x) && x >= 0.0;
}

void check_state(const GasState& s, const char* side) {
  if (!finite_non_negative(s.density) || !finite_non_negative(s.pressure) ||
      !std::isfinite(s.velocity)) {
    throw std::invalid_argument(
        std::string("RiemannSolver: ") + side +
        " state needs finite velocity and non-negative density and pressure");
  }
  if (s.density == 0.0 && s.pressure != 0.0) {
    throw std::invalid_argument(std::string("RiemannSolver: ") + side +
                                " state is vacuum (density 0) but has nonzero pressure");
  }
}

constexpr GasState kVacuum{0.0, 0.0, 0.0};

}  // namespace

RiemannSolver::RiemannSolver(GasState left, GasState right, double gamma)
    : left_(left), right_(right), gamma_(gamma) {
  if (!(gamma > 1.0) || !std::isfinite(gamma)) {
    throw std::invalid_argument("RiemannSolver: gamma must be > 1");
  }
  check_state(left, "left");
  check_state(right, "right");
  vacuum_left_ = left.density == 0.0;
  vacuum_right_ = right.density == 0.0;
  sound_left_ = vacuum_left_ ? 0.0 : std::sqrt(gamma * left.pressure / left.density);
  sound_right_ = vacuum_right_ ? 0.0 : std::sqrt(gamma * right.pressure / right.density);
  solve_star_region();
}

void RiemannSolver::pressure_function(double p, const GasState& side, double sound_speed, double& f,
                                      double& df) const {
  const double g = gamma_;
  if (p > side.pressure) {
    // Shock branch, eq. 4.6 (first line) with A_K, B_K of eq. 4.8.
    const double a_k = 2.0 / ((g + 1.0) * side.density);
    const double b_k = (g - 1.0) / (g + 1.0) * side.pressure;
    const double q = std::sqrt(a_k / (p + b_k));
    f = (p - side.pressure) * q;
    df = q * (1.0 - 0.5 * (p - side.pressure) / (b_k + p));
  } else {
    // Rarefaction branch, eq. 4.7 (first line); p > 0 here, so p_K > 0.
    const double ratio = p / side.pressure;
    f = 2.0 * sound_speed / (g - 1.0) * (std::pow(ratio, 0.5 * (g - 1.0) / g) - 1.0);
    df = std::pow(ratio, -0.5 * (g + 1.0) / g) / (side.density * sound_speed);
  }
}

double RiemannSolver::pressure_function_sum(double p, double& df) const {
  double fl = 0.0, dfl = 0.0, fr = 0.0, dfr = 0.0;
  pressure_function(p, left_, sound_left_, fl, dfl);
  pressure_function(p, right_, sound_right_, fr, dfr);
  df = dfl + dfr;
  return fl + fr + (right_.velocity - left_.velocity);  // eq. 4.5
}

double RiemannSolver::initial_guess() const {
  const double g = gamma_;
  const double du = right_.velocity - left_.velocity;
  const double pl = left_.pressure;
  const double pr = right_.pressure;
  const double p_min = std::min(pl, pr);
  const double p_max = std::max(pl, pr);
  // PVRS, eq. 9.28.
  const double p_pv =
      std::max(0.0, 0.5 * (pl + pr) - 0.125 * du * (left_.density + right_.density) *
                                          (sound_left_ + sound_right_));
  if (p_min > 0.0 && p_max <= 2.0 * p_min && p_pv >= p_min && p_pv <= p_max) return p_pv;
  if (p_pv < p_min) {
    // Two-rarefaction approximation, eq. 9.32 (exact for two rarefactions).
    const double z = 0.5 * (g - 1.0) / g;
    const double num = sound_left_ + sound_right_ - 0.5 * (g - 1.0) * du;
    const double den = sound_left_ / std::pow(pl, z) + sound_right_ / std::pow(pr, z);
    return std::pow(num / den, 1.0 / z);
  }
  // Two-shock approximation, eq. 9.42, linearised about the PVRS value.
  const double p0 = std::max(p_pv, 1e-6 * p_max);
  const auto g_k = [&](const GasState& s) {
    return std::sqrt(2.0 / ((g + 1.0) * s.density) / (p0 + (g - 1.0) / (g + 1.0) * s.pressure));
  };
  const double gl = g_k(left_);
  const double gr = g_k(right_);
  return (gl * pl + gr * pr - du) / (gl + gr);
}

void RiemannSolver::solve_star_region() {
  const double g = gamma_;
  if (vacuum_left_ || vacuum_right_) {
    // Toro 4.6.1 and 4.6.2: one rarefaction into the vacuum, whose front
    // moves at u_K -+ 2 a_K / (gamma - 1) (eqs. 4.77, 4.80).
    vacuum_ = true;
    if (vacuum_left_ && vacuum_right_) {
      u_star_ = 0.0;
    } else if (vacuum_left_) {
      u_star_ = right_.velocity - 2.0 * sound_right_ / (g - 1.0);
    } else {
      u_star_ = left_.velocity + 2.0 * sound_left_ / (g - 1.0);
    }
    return;
  }
  const double du = right_.velocity - left_.velocity;
  // Pressure positivity condition, eq. 4.40: otherwise the two rarefactions
  // separate and leave a vacuum between them (Toro 4.6.3).
  if (2.0 * (sound_left_ + sound_right_) / (g - 1.0) <= du) {
    vacuum_ = true;
    u_star_ = 0.5 * (left_.velocity + 2.0 * sound_left_ / (g - 1.0) + right_.velocity -
                     2.0 * sound_right_ / (g - 1.0));
    return;
  }

  // f is increasing and concave (Toro 4.3.1) with f(0) < 0 here, so p* is
  // bracketed by [0, hi]; Newton steps that leave the bracket are replaced
  // by bisection.
  double df = 0.0;
  double lo = 0.0;
  double hi = std::max({left_.pressure, right_.pressure, 1e-300});
  while (pressure_function_sum(hi, df) < 0.0) hi *= 2.0;
  double p = initial_guess();
  if (!std::isfinite(p) || p <= lo || p >= hi) p = 0.5 * (lo + hi);
  for (int iteration = 0; iteration < 200; ++iteration) {
    const double f = pressure_function_sum(p, df);
    if (f == 0.0) break;
    (f < 0.0 ? lo : hi) = p;
    double next = p - f / df;
    if (!std::isfinite(next) || next <= lo || next >= hi) next = 0.5 * (lo + hi);
    const bool converged = std::abs(next - p) <= 1e-15 * next;
    p = next;
    if (converged || hi - lo <= 1e-15 * hi) break;
  }
  p_star_ = p;

  double fl = 0.0, fr = 0.0, unused = 0.0;
  pressure_function(p, left_, sound_left_, fl, unused);
  pressure_function(p, right_, sound_right_, fr, unused);
  u_star_ = 0.5 * (left_.velocity + right_.velocity) + 0.5 * (fr - fl);  // eq. 4.9

  const double gm = (g - 1.0) / (g + 1.0);
  const auto star_density = [&](const GasState& s) {
    // Shock: eq. 4.50 written with pressures, not their ratio, so that a cold
    // side (p_K = 0) gives the strong-shock limit rho_K / gm. Rarefaction:
    // isentrope, eq. 4.53.
    if (p > s.pressure) return s.density * (p + gm * s.pressure) / (gm * p + s.pressure);
    return s.density * std::pow(p / s.pressure, 1.0 / g);
  };
  rho_star_left_ = star_density(left_);
  rho_star_right_ = star_density(right_);
}

// Mass flux through the shock, Q_K = sqrt((p* + B_K) / A_K); the shock moves
// at u_K -+ Q_K / rho_K (eqs. 4.52, 4.59), which stays finite for p_K = 0.
double RiemannSolver::shock_mass_flux(const GasState& side) const {
  const double g = gamma_;
  return std::sqrt(0.5 * (g + 1.0) * side.density *
                   (p_star_ + (g - 1.0) / (g + 1.0) * side.pressure));
}

// Left of the contact (or of the vacuum): shock or rarefaction, Toro 4.5.
GasState RiemannSolver::sample_left(double xi) const {
  const double g = gamma_;
  const GasState& s = left_;
  const double a = sound_left_;
  if (!vacuum_ && p_star_ > s.pressure) {
    const double shock = s.velocity - shock_mass_flux(s) / s.density;
    return xi < shock ? s : GasState{rho_star_left_, u_star_, p_star_};
  }
  if (xi <= s.velocity - a) return s;
  if (!vacuum_) {
    const double a_star = a * std::pow(p_star_ / s.pressure, 0.5 * (g - 1.0) / g);
    if (xi >= u_star_ - a_star) return {rho_star_left_, u_star_, p_star_};
  }
  // Inside the left fan, eq. 4.56; the vacuum case stops at the front, where
  // the bracket reaches 0.
  const double c = std::max(0.0, 2.0 / (g + 1.0) + (g - 1.0) / ((g + 1.0) * a) * (s.velocity - xi));
  return {s.density * std::pow(c, 2.0 / (g - 1.0)),
          2.0 / (g + 1.0) * (a + 0.5 * (g - 1.0) * s.velocity + xi),
          s.pressure * std::pow(c, 2.0 * g / (g - 1.0))};
}

// Right of the contact (or of the vacuum), the mirror image, eqs. 4.59–4.63.
GasState RiemannSolver::sample_right(double xi) const {
  const double g = gamma_;
  const GasState& s = right_;
  const double a = sound_right_;
  if (!vacuum_ && p_star_ > s.pressure) {
    const double shock = s.velocity + shock_mass_flux(s) / s.density;
    return xi > shock ? s : GasState{rho_star_right_, u_star_, p_star_};
  }
  if (xi >= s.velocity + a) return s;
  if (!vacuum_) {
    const double a_star = a * std::pow(p_star_ / s.pressure, 0.5 * (g - 1.0) / g);
    if (xi <= u_star_ + a_star) return {rho_star_right_, u_star_, p_star_};
  }
  const double c = std::max(0.0, 2.0 / (g + 1.0) - (g - 1.0) / ((g + 1.0) * a) * (s.velocity - xi));
  return {s.density * std::pow(c, 2.0 / (g - 1.0)),
          2.0 / (g + 1.0) * (-a + 0.5 * (g - 1.0) * s.velocity + xi),
          s.pressure * std::pow(c, 2.0 * g / (g - 1.0))};
}

GasState RiemannSolver::sample(double xi) const {
  const double g = gamma_;
  if (!vacuum_) return xi <= u_star_ ? sample_left(xi) : sample_right(xi);
  if (vacuum_left_ && vacuum_right_) return kVacuum;
  // Vacuum fronts, eqs. 4.77, 4.80 and 4.83: a vacuum side has no front of
  // its own, so its front is the other side's.
  const double front_left = vacuum_left_ ? right_.velocity - 2.0 * sound_right_ / (g - 1.0)
                                         : left_.velocity + 2.0 * sound_left_ / (g - 1.0);
  const double front_right =
      vacuum_right_ ? front_left : right_.velocity - 2.0 * sound_right_ / (g - 1.0);
  if (!vacuum_left_ && xi < front_left) return sample_left(xi);
  if (!vacuum_right_ && xi > front_right) return sample_right(xi);
  return kVacuum;
}

double RiemannSolver::leftmost_speed() const {
  return wave_speeds().front();
}

double RiemannSolver::rightmost_speed() const {
  return wave_speeds().back();
}

std::vector<double> RiemannSolver::wave_speeds() const {
  const double g = gamma_;
  if (vacuum_left_ && vacuum_right_) return {0.0};
  std::vector<double> speeds;
  if (vacuum_) {
    if (!vacuum_left_) {
      speeds.push_back(left_.velocity - sound_left_);
      speeds.push_back(left_.velocity + 2.0 * sound_left_ / (g - 1.0));
    }
    if (!vacuum_right_) {
      speeds.push_back(right_.velocity - 2.0 * sound_right_ / (g - 1.0));
      speeds.push_back(right_.velocity + sound_right_);
    }
  } else {
    const auto add_side = [&](const GasState& s, double a, double sign) {
      if (p_star_ > s.pressure) {
        speeds.push_back(s.velocity + sign * shock_mass_flux(s) / s.density);
      } else {
        const double a_star = a * std::pow(p_star_ / s.pressure, 0.5 * (g - 1.0) / g);
        speeds.push_back(s.velocity + sign * a);
        speeds.push_back(u_star_ + sign * a_star);
      }
    };
    add_side(left_, sound_left_, -1.0);
    speeds.push_back(u_star_);
    add_side(right_, sound_right_, 1.0);
  }
  std::sort(speeds.begin(), speeds.end());
  return speeds;
}

}  // namespace sph::analytic
