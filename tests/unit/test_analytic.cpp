// Tests of the exact solutions in analytic.hpp: published star states,
// conservation and jump conditions of the sampled profiles, and the Euler
// equations themselves for the Sedov similarity solution.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "sph/analytic.hpp"

namespace {

using sph::analytic::GasState;
using sph::analytic::Noh;
using sph::analytic::RiemannSolver;
using sph::analytic::SedovTaylor;

// Composite 5-point Gauss–Legendre on [a, b]: exact for degree 9 per panel,
// which covers the rarefaction fans (polynomials in x for gamma = 1.4, 5/3).
double integrate(const std::function<double(double)>& f, double a, double b, int panels) {
  const double s = std::sqrt(10.0 / 7.0);
  const std::array<double, 5> nodes{0.0, -std::sqrt(5.0 - 2.0 * s) / 3.0,
                                    std::sqrt(5.0 - 2.0 * s) / 3.0, -std::sqrt(5.0 + 2.0 * s) / 3.0,
                                    std::sqrt(5.0 + 2.0 * s) / 3.0};
  const double w1 = (322.0 + 13.0 * std::sqrt(70.0)) / 900.0;
  const double w2 = (322.0 - 13.0 * std::sqrt(70.0)) / 900.0;
  const std::array<double, 5> weights{128.0 / 225.0, w1, w1, w2, w2};
  const double width = (b - a) / panels;
  double sum = 0.0;
  for (int panel = 0; panel < panels; ++panel) {
    const double mid = a + (panel + 0.5) * width;
    for (int k = 0; k < 5; ++k) sum += weights[k] * f(mid + 0.5 * width * nodes[k]);
  }
  return 0.5 * width * sum;
}

// ---------------------------------------------------------------- Riemann

struct StarState {
  double pressure, velocity, density_left, density_right;
};

// Toro (2009) table 4.1 initial data; gamma = 1.4 throughout.
constexpr GasState kToroLeft[5] = {{1.0, 0.0, 1.0},
                                   {1.0, -2.0, 0.4},
                                   {1.0, 0.0, 1000.0},
                                   {1.0, 0.0, 0.01},
                                   {5.99924, 19.5975, 460.894}};
constexpr GasState kToroRight[5] = {{0.125, 0.0, 0.1},
                                    {1.0, 2.0, 0.4},
                                    {1.0, 0.0, 0.01},
                                    {1.0, 0.0, 100.0},
                                    {5.99242, -6.19633, 46.0950}};

// Half a unit in the last digit of each published value.
void expect_star_state(int test, StarState published, StarState half_ulp) {
  const RiemannSolver solver(kToroLeft[test - 1], kToroRight[test - 1], 1.4);
  EXPECT_FALSE(solver.vacuum());
  EXPECT_NEAR(solver.star_pressure(), published.pressure, half_ulp.pressure);
  EXPECT_NEAR(solver.star_velocity(), published.velocity, half_ulp.velocity);
  EXPECT_NEAR(solver.star_density_left(), published.density_left, half_ulp.density_left);
  EXPECT_NEAR(solver.star_density_right(), published.density_right, half_ulp.density_right);
}

// Toro table 4.2.
TEST(RiemannToroTable, Test1Sod) {
  expect_star_state(1, {0.30313, 0.92745, 0.42632, 0.26557}, {5e-6, 5e-6, 5e-6, 5e-6});
}

TEST(RiemannToroTable, Test2TwoRarefactionsNearVacuum) {
  expect_star_state(2, {0.00189, 0.0, 0.02185, 0.02185}, {5e-6, 1e-12, 5e-6, 5e-6});
}

TEST(RiemannToroTable, Test3LeftBlastWave) {
  expect_star_state(3, {460.894, 19.5975, 0.57506, 5.99924}, {5e-4, 5e-5, 5e-6, 5e-6});
}

TEST(RiemannToroTable, Test4RightBlastWave) {
  expect_star_state(4, {46.0950, -6.19633, 5.99242, 0.57511}, {5e-5, 5e-6, 5e-6, 5e-6});
}

// Toro's table gives p* = 1691.64, u* = 8.68975; the root of eq. 4.5 for these
// (rounded) inputs, found to 30 digits with mpmath, is p* = 1691.64696,
// u* = 8.6897744. The table's last digit reflects his iteration tolerance
// (1e-6 relative change), so we check the converged root to 1e-7 and the
// table to that tolerance.
TEST(RiemannToroTable, Test5CollidingShocks) {
  const RiemannSolver solver(kToroLeft[4], kToroRight[4], 1.4);
  EXPECT_NEAR(solver.star_pressure(), 1691.6469554, 1691.65 * 1e-9);
  EXPECT_NEAR(solver.star_velocity(), 8.6897744116, 1e-8);
  EXPECT_NEAR(solver.star_pressure(), 1691.64, 1691.64 * 5e-6);
  EXPECT_NEAR(solver.star_velocity(), 8.68975, 8.69 * 5e-6);
  EXPECT_NEAR(solver.star_density_left(), 14.2823, 5e-5);
  EXPECT_NEAR(solver.star_density_right(), 31.0426, 5e-5);
}

TEST(RiemannSod, WavePositionsAtT02) {
  const RiemannSolver solver({1.0, 0.0, 1.0}, {0.125, 0.0, 0.1}, 1.4);
  const double x0 = 0.5, t = 0.2;
  const auto at = [&](double x) { return solver.sample((x - x0) / t); };
  // Shock at 0.5 + 0.2 * 1.75216 = 0.85043.
  EXPECT_NEAR(x0 + t * solver.rightmost_speed(), 0.85043, 1e-5);
  EXPECT_NEAR(at(0.8503).density, 0.26557, 5e-6);
  EXPECT_DOUBLE_EQ(at(0.8506).density, 0.125);
  // Rarefaction head at 0.5 - 0.2 sqrt(1.4) and contact at 0.5 + 0.2 u*.
  EXPECT_NEAR(x0 + t * solver.leftmost_speed(), 0.5 - 0.2 * std::sqrt(1.4), 1e-14);
  EXPECT_NEAR(at(0.6854).density, 0.42632, 5e-6);
  EXPECT_NEAR(at(0.6856).density, 0.26557, 5e-6);
  // Inside the fan the flow is isentropic with the left state's entropy.
  const GasState fan = at(0.4);
  EXPECT_GT(fan.velocity, 0.0);
  EXPECT_LT(fan.velocity, solver.star_velocity());
  EXPECT_NEAR(fan.pressure / std::pow(fan.density, 1.4), 1.0, 1e-12);
}

// The cases used for sampling tests: Toro 1–5, a near-vacuum double
// rarefaction, generated vacuum, vacuum on either side and a cold right side.
std::vector<std::array<GasState, 2>> sampling_cases() {
  std::vector<std::array<GasState, 2>> cases;
  for (int k = 0; k < 5; ++k) cases.push_back({kToroLeft[k], kToroRight[k]});
  cases.push_back({GasState{1.0, -5.0, 1.0}, GasState{1.0, 5.0, 1.0}});
  cases.push_back({GasState{1.0, -7.0, 1.0}, GasState{0.5, 8.0, 0.4}});
  cases.push_back({GasState{1.0, 0.5, 1.0}, GasState{0.0, 0.0, 0.0}});
  cases.push_back({GasState{0.0, 0.0, 0.0}, GasState{0.3, -1.0, 2.0}});
  cases.push_back({GasState{1.0, 0.0, 1.0}, GasState{1.0, 0.0, 0.0}});
  return cases;
}

bool same_state(const GasState& a, const GasState& b) {
  return a.density == b.density && a.velocity == b.velocity && a.pressure == b.pressure;
}

TEST(RiemannSampling, OutsideTheWavesIsTheInitialState) {
  for (const auto& [left, right] : sampling_cases()) {
    const RiemannSolver solver(left, right, 1.4);
    const bool left_vacuum = left.density == 0.0;
    const bool right_vacuum = right.density == 0.0;
    for (double xi : {-1e6, solver.leftmost_speed() - 1e-9}) {
      const GasState s = solver.sample(xi);
      if (left_vacuum) {
        EXPECT_EQ(s.density, 0.0);
      } else {
        EXPECT_TRUE(same_state(s, left)) << "xi = " << xi;
      }
    }
    for (double xi : {1e6, solver.rightmost_speed() + 1e-9}) {
      const GasState s = solver.sample(xi);
      if (right_vacuum) {
        EXPECT_EQ(s.density, 0.0);
      } else {
        EXPECT_TRUE(same_state(s, right)) << "xi = " << xi;
      }
    }
  }
}

// Mirroring x -> -x maps the solution for (L, R) onto that for (R', L') with
// velocities negated.
TEST(RiemannSampling, MirrorSymmetry) {
  for (const auto& [left, right] : sampling_cases()) {
    const RiemannSolver solver(left, right, 1.4);
    const RiemannSolver mirror({right.density, -right.velocity, right.pressure},
                               {left.density, -left.velocity, left.pressure}, 1.4);
    EXPECT_NEAR(mirror.leftmost_speed(), -solver.rightmost_speed(), 1e-12);
    for (double xi = -30.0; xi <= 30.0; xi += 0.37) {
      const GasState a = solver.sample(xi);
      const GasState b = mirror.sample(-xi);
      const double scale = 1.0 + std::abs(a.pressure);
      EXPECT_NEAR(a.density, b.density, 1e-10 * (1.0 + a.density));
      EXPECT_NEAR(a.pressure, b.pressure, 1e-10 * scale);
      if (a.density > 0.0) {
        EXPECT_NEAR(a.velocity, -b.velocity, 1e-10 * (1.0 + std::abs(a.velocity)));
      }
    }
  }
}

// Integrates the sampled profile over [-1, 1] at a time when every wave is
// still inside and compares with the initial content plus the boundary fluxes.
// The integral is split at the wave positions, so it is exact up to rounding
// if wave_speeds() names every discontinuity.
TEST(RiemannConservation, SampledProfileConservesMassMomentumEnergy) {
  const double gamma = 1.4;
  for (const auto& [left, right] : sampling_cases()) {
    const RiemannSolver solver(left, right, gamma);
    const double extent =
        std::max(std::abs(solver.leftmost_speed()), std::abs(solver.rightmost_speed()));
    const double t = 0.9 / extent;
    std::vector<double> breaks{-1.0, 1.0};
    for (double s : solver.wave_speeds()) breaks.push_back(std::clamp(s * t, -1.0, 1.0));
    std::sort(breaks.begin(), breaks.end());

    const auto total = [&](auto density_of) {
      double sum = 0.0;
      for (std::size_t k = 0; k + 1 < breaks.size(); ++k) {
        if (breaks[k + 1] > breaks[k]) {
          sum += integrate([&](double x) { return density_of(solver.sample(x / t)); }, breaks[k],
                           breaks[k + 1], 4);
        }
      }
      return sum;
    };
    const auto energy = [&](const GasState& s) {
      return 0.5 * s.density * s.velocity * s.velocity + s.pressure / (gamma - 1.0);
    };
    const double mass = total([](const GasState& s) { return s.density; });
    const double momentum = total([](const GasState& s) { return s.density * s.velocity; });
    const double total_energy = total(energy);

    const auto mass_flux = [](const GasState& s) { return s.density * s.velocity; };
    const auto momentum_flux = [](const GasState& s) {
      return s.density * s.velocity * s.velocity + s.pressure;
    };
    const auto energy_flux = [&](const GasState& s) {
      return s.velocity * (energy(s) + s.pressure);
    };
    const double expected_mass =
        left.density + right.density + t * (mass_flux(left) - mass_flux(right));
    const double expected_momentum =
        mass_flux(left) + mass_flux(right) + t * (momentum_flux(left) - momentum_flux(right));
    const double expected_energy =
        energy(left) + energy(right) + t * (energy_flux(left) - energy_flux(right));
    const double tol = 1e-10;
    EXPECT_NEAR(mass, expected_mass, tol * (left.density + right.density));
    EXPECT_NEAR(momentum, expected_momentum,
                tol * (1.0 + std::abs(mass_flux(left)) + std::abs(mass_flux(right)) +
                       momentum_flux(left) + momentum_flux(right)));
    EXPECT_NEAR(total_energy, expected_energy, tol * (energy(left) + energy(right)));
  }
}

// 2 (a_L + a_R) / (gamma - 1) = 11.83 > u_R - u_L = 10: the rarefactions
// nearly empty the middle but p* stays positive, p* = p_TRRS (eq. 4.46, exact
// for two rarefactions) = ((2 a - 5 (gamma-1)) / (2 a))^(2 gamma / (gamma-1)).
TEST(RiemannVacuum, NearVacuumDoubleRarefaction) {
  const RiemannSolver solver({1.0, -5.0, 1.0}, {1.0, 5.0, 1.0}, 1.4);
  const double a = std::sqrt(1.4);
  const double expected = std::pow((2.0 * a - 5.0 * 0.4) / (2.0 * a), 7.0);
  EXPECT_FALSE(solver.vacuum());
  EXPECT_NEAR(solver.star_pressure(), expected, 1e-12 * expected);
  EXPECT_NEAR(solver.star_velocity(), 0.0, 1e-13);
  EXPECT_GT(solver.sample(0.0).density, 0.0);
}

// u_R - u_L = 14 exceeds 11.83: a vacuum opens between the two fronts
// u_K -+ 2 a_K / (gamma - 1) (Toro eq. 4.83).
TEST(RiemannVacuum, GeneratedVacuum) {
  const double gamma = 1.4;
  const RiemannSolver solver({1.0, -7.0, 1.0}, {1.0, 7.0, 1.0}, gamma);
  const double front = -7.0 + 2.0 * std::sqrt(gamma) / (gamma - 1.0);
  EXPECT_TRUE(solver.vacuum());
  EXPECT_EQ(solver.star_pressure(), 0.0);
  for (double xi : {0.0, 0.99 * front, -0.99 * front}) {
    EXPECT_EQ(solver.sample(xi).density, 0.0);
    EXPECT_EQ(solver.sample(xi).pressure, 0.0);
  }
  for (double xi : {-7.5, 1.01 * front, -1.01 * front, 7.5}) {
    EXPECT_GT(solver.sample(xi).density, 0.0) << xi;
    EXPECT_GT(solver.sample(xi).pressure, 0.0) << xi;
  }
  // The gas reaches the vacuum front moving at the front's speed.
  EXPECT_NEAR(solver.sample(front - 1e-9).velocity, front, 1e-8);
  EXPECT_NEAR(solver.sample(-front + 1e-9).velocity, -front, 1e-8);
}

// Toro 4.6.2: a gas expanding into vacuum on its right, one rarefaction from
// u_L - a_L to the front u_L + 2 a_L / (gamma - 1).
TEST(RiemannVacuum, VacuumRightState) {
  const double gamma = 1.4;
  const RiemannSolver solver({1.0, 0.0, 1.0}, {0.0, 0.0, 0.0}, gamma);
  const double a = std::sqrt(gamma);
  EXPECT_TRUE(solver.vacuum());
  EXPECT_NEAR(solver.leftmost_speed(), -a, 1e-14);
  EXPECT_NEAR(solver.rightmost_speed(), 2.0 * a / (gamma - 1.0), 1e-14);
  EXPECT_GT(solver.sample(0.99 * solver.rightmost_speed()).density, 0.0);
  EXPECT_EQ(solver.sample(1.01 * solver.rightmost_speed()).density, 0.0);
  // At xi = 0 the fan is sonic: u = a = 2 a_L / (gamma + 1).
  const GasState sonic = solver.sample(0.0);
  EXPECT_NEAR(sonic.velocity, 2.0 * a / (gamma + 1.0), 1e-14);
  EXPECT_NEAR(std::sqrt(gamma * sonic.pressure / sonic.density), sonic.velocity, 1e-14);
}

TEST(RiemannInput, RejectsInvalidStates) {
  const GasState ok{1.0, 0.0, 1.0};
  EXPECT_THROW(RiemannSolver(ok, ok, 1.0), std::invalid_argument);
  EXPECT_THROW(RiemannSolver({-1.0, 0.0, 1.0}, ok, 1.4), std::invalid_argument);
  EXPECT_THROW(RiemannSolver(ok, {1.0, 0.0, -1.0}, 1.4), std::invalid_argument);
  EXPECT_THROW(RiemannSolver(ok, {0.0, 0.0, 1.0}, 1.4), std::invalid_argument);
  EXPECT_NO_THROW(RiemannSolver(ok, {1.0, 0.0, 0.0}, 1.4));
}

// ---------------------------------------------------------------- Sedov

double unit_surface(int dimension) {
  return dimension == 1 ? 2.0 : dimension == 2 ? 2.0 * std::numbers::pi : 4.0 * std::numbers::pi;
}

// Literature: E = alpha rho0 R^(D+2) / t^2 with alpha = 0.851072 (spherical)
// and 0.984074 (cylindrical) for gamma = 1.4 (Kamm 2000, LA-UR-00-6055;
// Kamm & Timmes 2007), i.e. xi0 = 1.0328 (spherical, Sedov's classical value);
// xi0 = 1.15167 for spherical gamma = 5/3.
TEST(SedovXi0, MatchesLiterature) {
  EXPECT_NEAR(SedovTaylor(3, 1.4, 1.0, 1.0).alpha(), 0.851072, 5e-7);
  EXPECT_NEAR(SedovTaylor(3, 1.4, 1.0, 1.0).xi0(), 1.0328, 5e-5);
  EXPECT_NEAR(SedovTaylor(2, 1.4, 1.0, 1.0).alpha(), 0.984074, 5e-7);
  EXPECT_NEAR(SedovTaylor(3, 5.0 / 3.0, 1.0, 1.0).xi0(), 1.15167, 5e-6);
}

// Values with no literature figure we trust to these digits, reproduced by an
// independent RK4 integration of the similarity ODEs (not the closed form):
// alpha_planar(1.4) = 1.0774856 (both sides; 0.5387428 per side),
// xi0 = 1.1537871 (cylindrical) and 1.1837040 (planar) for gamma = 5/3.
TEST(SedovXi0, MatchesIndependentOdeIntegration) {
  EXPECT_NEAR(SedovTaylor(1, 1.4, 1.0, 1.0).alpha(), 1.0774856, 1e-7);
  EXPECT_NEAR(SedovTaylor(2, 5.0 / 3.0, 1.0, 1.0).xi0(), 1.1537871, 1e-7);
  EXPECT_NEAR(SedovTaylor(1, 5.0 / 3.0, 1.0, 1.0).xi0(), 1.1837040, 1e-7);
}

TEST(SedovShock, RadiusScaling) {
  const SedovTaylor sedov(3, 5.0 / 3.0, 2.0, 0.5);
  EXPECT_NEAR(sedov.shock_radius(1.0), sedov.xi0() * std::pow(4.0, 0.2), 1e-14);
  EXPECT_NEAR(sedov.shock_radius(0.5) / sedov.shock_radius(1.0), std::pow(0.5, 0.4), 1e-14);
  EXPECT_EQ(sedov.shock_radius(0.0), 0.0);
}

// Just behind the shock: the strong-shock Rankine–Hugoniot state for shock
// speed dR/dt = 2 R / ((D+2) t). Ahead of it, the undisturbed cold gas.
TEST(SedovShock, PostShockStateIsStrongShockJump) {
  for (int dimension = 1; dimension <= 3; ++dimension) {
    for (double gamma : {1.4, 5.0 / 3.0}) {
      const double rho0 = 0.7, t = 0.3;
      const SedovTaylor sedov(dimension, gamma, 2.5, rho0);
      const double radius = sedov.shock_radius(t);
      const double speed = 2.0 * radius / ((dimension + 2.0) * t);
      const GasState inside = sedov.sample(radius * (1.0 - 1e-12), t);
      EXPECT_NEAR(inside.density, rho0 * (gamma + 1.0) / (gamma - 1.0), 1e-9);
      EXPECT_NEAR(inside.velocity, 2.0 * speed / (gamma + 1.0), 1e-9);
      EXPECT_NEAR(inside.pressure, 2.0 * rho0 * speed * speed / (gamma + 1.0), 1e-9);
      const GasState outside = sedov.sample(radius * (1.0 + 1e-12), t);
      EXPECT_EQ(outside.density, rho0);
      EXPECT_EQ(outside.velocity, 0.0);
      EXPECT_EQ(outside.pressure, 0.0);
      // The centre is evacuated but hot.
      const GasState centre = sedov.sample(0.0, t);
      EXPECT_EQ(centre.density, 0.0);
      EXPECT_GT(centre.pressure, 0.0);
      EXPECT_NEAR(sedov.sample(1e-6 * radius, t).pressure, centre.pressure, 1e-6 * centre.pressure);
    }
  }
}

// The profile's kinetic plus thermal energy, integrated over the slab (both
// sides), cylinder or sphere, is the blast energy.
TEST(SedovEnergy, SampledProfileIntegratesToBlastEnergy) {
  for (int dimension = 1; dimension <= 3; ++dimension) {
    for (double gamma : {1.4, 5.0 / 3.0}) {
      const double energy = 2.5, t = 0.3;
      const SedovTaylor sedov(dimension, gamma, energy, 0.7);
      const double radius = sedov.shock_radius(t);
      const double integral = integrate(
          [&](double r) {
            const GasState s = sedov.sample(r, t);
            return (0.5 * s.density * s.velocity * s.velocity + s.pressure / (gamma - 1.0)) *
                   unit_surface(dimension) * std::pow(r, dimension - 1);
          },
          0.0, radius, 200);
      EXPECT_NEAR(integral, energy, 1e-6 * energy) << "D = " << dimension << ", gamma = " << gamma;
    }
  }
}

// The closed form must solve the Euler equations between centre and shock:
//   rho_t + (rho u)_r + (D-1) rho u / r = 0,  u_t + u u_r + p_r / rho = 0,
//   (p rho^-gamma)_t + u (p rho^-gamma)_r = 0,
// checked with centred differences at a few interior radii.
TEST(SedovProfile, SatisfiesEulerEquations) {
  for (int dimension = 1; dimension <= 3; ++dimension) {
    for (double gamma : {1.4, 5.0 / 3.0}) {
      const SedovTaylor sedov(dimension, gamma, 1.0, 1.0);
      const double t = 1.0;
      const double radius = sedov.shock_radius(t);
      for (double lambda : {0.3, 0.6, 0.9, 0.99}) {
        const double r = lambda * radius;
        const double hr = 1e-5 * r, ht = 1e-5 * t;
        const GasState s = sedov.sample(r, t);
        const GasState rp = sedov.sample(r + hr, t), rm = sedov.sample(r - hr, t);
        const GasState tp = sedov.sample(r, t + ht), tm = sedov.sample(r, t - ht);
        const auto d_r = [&](auto q) { return (q(rp) - q(rm)) / (2.0 * hr); };
        const auto d_t = [&](auto q) { return (q(tp) - q(tm)) / (2.0 * ht); };
        const auto rho = [](const GasState& g) { return g.density; };
        const auto u = [](const GasState& g) { return g.velocity; };
        const auto p = [](const GasState& g) { return g.pressure; };
        const auto mass_flux = [](const GasState& g) { return g.density * g.velocity; };
        const auto log_entropy = [&](const GasState& g) {
          return std::log(g.pressure) - gamma * std::log(g.density);
        };
        const double mass =
            d_t(rho) + d_r(mass_flux) + (dimension - 1) * s.density * s.velocity / r;
        const double momentum = d_t(u) + s.velocity * d_r(u) + d_r(p) / s.density;
        const double entropy = d_t(log_entropy) + s.velocity * d_r(log_entropy);
        // Each residual relative to the size of its terms, ~ q u / r.
        const double rate = s.velocity / r + 1.0 / t;
        EXPECT_NEAR(mass / (s.density * rate), 0.0, 1e-6)
            << dimension << " " << gamma << " " << lambda;
        EXPECT_NEAR(momentum / (s.velocity * rate), 0.0, 1e-6)
            << dimension << " " << gamma << " " << lambda;
        EXPECT_NEAR(entropy / rate, 0.0, 1e-6) << dimension << " " << gamma << " " << lambda;
      }
    }
  }
}

TEST(SedovInput, RejectsInvalidParameters) {
  EXPECT_THROW(SedovTaylor(0, 1.4, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(SedovTaylor(4, 1.4, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(SedovTaylor(3, 1.0, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(SedovTaylor(3, 2.0, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(SedovTaylor(3, 7.5, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(SedovTaylor(3, 1.4, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(SedovTaylor(3, 1.4, 1.0, -1.0), std::invalid_argument);
}

// ---------------------------------------------------------------- Noh

TEST(NohPlateau, DensityAndPressureBehindShock) {
  const double gamma = 5.0 / 3.0;
  for (int dimension = 1; dimension <= 3; ++dimension) {
    const Noh noh(dimension, gamma);
    const GasState s = noh.sample(0.1, 0.6);
    EXPECT_NEAR(s.density, std::pow(4.0, dimension), 1e-12);  // 4, 16, 64
    EXPECT_EQ(s.velocity, 0.0);
    // e = p / ((gamma-1) rho) = 1/2, the inflow's kinetic energy: p = 4^D / 3.
    EXPECT_NEAR(s.pressure, std::pow(4.0, dimension) / 3.0, 1e-12);
  }
}

TEST(NohShock, MovesAtOneThird) {
  const Noh noh(3, 5.0 / 3.0, 2.0);
  EXPECT_NEAR(noh.shock_radius(0.6), 0.2, 1e-15);
  EXPECT_NEAR(noh.sample(0.2 * (1.0 - 1e-12), 0.6).density, 2.0 * 64.0, 1e-9);
  EXPECT_NEAR(noh.sample(0.2 * (1.0 + 1e-12), 0.6).density, 2.0 * 16.0, 1e-9);
}

TEST(NohPreShock, ConvergingInflowProfile) {
  for (int dimension = 1; dimension <= 3; ++dimension) {
    const Noh noh(dimension, 5.0 / 3.0, 1.5);
    for (double r : {0.25, 0.5, 2.0}) {
      const GasState s = noh.sample(r, 0.6);
      EXPECT_NEAR(s.density, 1.5 * std::pow(1.0 + 0.6 / r, dimension - 1), 1e-12);
      EXPECT_EQ(s.velocity, -1.0);
      EXPECT_EQ(s.pressure, 0.0);
    }
    EXPECT_EQ(noh.sample(0.3, 0.0).density, 1.5);
  }
}

// Mass, momentum and energy fluxes through the moving shock balance for any
// gamma (Rankine–Hugoniot in the shock frame).
TEST(NohShock, RankineHugoniotForAnyGamma) {
  for (int dimension = 1; dimension <= 3; ++dimension) {
    for (double gamma : {1.2, 1.4, 5.0 / 3.0, 3.0}) {
      const Noh noh(dimension, gamma);
      const double t = 1.0, rs = noh.shock_radius(t), us = rs / t;
      const GasState a = noh.sample(rs * (1.0 + 1e-13), t);
      const GasState b = noh.sample(rs * (1.0 - 1e-13), t);
      const auto fluxes = [&](const GasState& s) {
        const double w = s.velocity - us;
        const double e = s.pressure / ((gamma - 1.0) * s.density);
        return std::array<double, 3>{s.density * w, s.density * w * w + s.pressure,
                                     s.density * w * (e + 0.5 * w * w) + s.pressure * w};
      };
      const auto fa = fluxes(a), fb = fluxes(b);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(fa[k], fb[k], 1e-9 * std::abs(fa[k]));
    }
  }
}

TEST(NohInput, RejectsInvalidParameters) {
  EXPECT_THROW(Noh(0, 5.0 / 3.0), std::invalid_argument);
  EXPECT_THROW(Noh(3, 1.0), std::invalid_argument);
  EXPECT_THROW(Noh(3, 5.0 / 3.0, 0.0), std::invalid_argument);
}

}  // namespace
