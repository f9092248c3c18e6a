// The hard shock tubes (problems/sod_strong.toml, vacuum.toml, leblanc.toml)
// at test resolutions, straight and with a 1% jitter: each survives with
// positive density, pressure and internal energy, conserves energy and
// momentum, and agrees with the exact Riemann solution where it is clean.
//
// Bounds.
//  - Energy: the tubes conserve to 7e-7 – 1.2e-5 (measured); bound 1e-4.
//    Momentum: round-off.
//  - sod_strong: L1 of density relative to the mean exact density (2.2).
//    Its two jumps (contact 0.58 -> 6.0, shock 6.0 -> 1) smeared over a
//    width w cost about (5.4 + 5.0) w / 4 in absolute L1 over the unit tube;
//    the bound, relative 0.045 at resolution 400 (absolute 0.099), is
//    w = 15 spacings, most of the shocked shell's 19: the waves must stay
//    sharper than that. Measured with the scene's switched conductivity:
//    0.0234 at 400 (0.0447 at 200, 0.0142 at 800); 0.0308 with a constant
//    alpha_u.
//  - vacuum: the double tube's ends are walls the gas hits at speed 2 (see
//    vacuum.toml); shock_tube's compare() does not exclude those end shocks,
//    so this test measures the L1 itself on the clean |x - 1| < 0.5. The
//    near-vacuum middle is where SPH is worst (too hot; equal-mass particles
//    are far apart, and the kernel average keeps the minimum density near
//    1.6 rho* at resolution 400): measured relative L1 of density 1.7% at
//    resolution 200, 0.9% at 400; bound 3% at 400.
//  - leblanc: with equal masses the thin state has 1/1000 of the dense
//    state's particles per length, so at the test resolution (3750) the
//    shocked shell holds 2 particles; the test checks survival, positivity,
//    and the rarefaction (which the dense state resolves well) through the
//    whole-tube L1, dominated by the dense particles.
#include <cmath>

#include "sph/analytic.hpp"
#include "stability_support.hpp"

namespace {

using namespace sph;
using namespace sph::stability;

void expect_tube_conservation(const CaseResult& c) {
  expect_physical(c);
  EXPECT_LT(c.run.energy_error, 1e-4);
  EXPECT_LT(c.run.momentum_error, 1e-12);
}

class ShockTube : public ::testing::TestWithParam<std::string> {
 protected:
  std::vector<std::string> jitter() const {
    if (GetParam() == "jittered") return {"problem.jitter=0.01", "problem.seed=5"};
    return {};
  }
  std::string tag(const std::string& name) const {
    return GetParam() == "jittered" ? name + "_jitter" : name;
  }
};

TEST_P(ShockTube, StrongShockPressureRatio1e5) {
  std::vector<std::string> o{"problem.resolution=400"};
  for (const auto& j : jitter()) o.push_back(j);
  const CaseResult c = run_case("sod_strong", o, tag("sod_strong_400"));
  report(tag("sod_strong_400"), c, {"L1_density", "L1_density_relative", "L1_velocity_relative"});
  expect_tube_conservation(c);
  EXPECT_LT(metric(c.run, "L1_density_relative"), 0.045);
}

TEST_P(ShockTube, VacuumStaysPositive) {
  std::vector<std::string> o{"problem.resolution=400"};
  for (const auto& j : jitter()) o.push_back(j);
  const CaseResult c = run_case("vacuum", o, tag("vacuum_400"));
  // L1 against the exact solution on the part of the tube that the end
  // shocks have not reached.
  const Snapshot<1> snap = read_snapshot<1>(c.final_snapshot());
  const analytic::RiemannSolver exact({1.0, -2.0, 0.4}, {1.0, 2.0, 0.4}, 1.4);
  const double x0 = 1.0, t = snap.info.time;
  double err = 0, scale = 0, min_middle = 1e300;
  long n = 0;
  for (Eigen::Index i = 0; i < snap.particles.size(); ++i) {
    const double x = snap.particles.position(0, i);
    if (std::abs(x - x0) >= 0.5) continue;
    const double e = exact.sample((x - x0) / t).density;
    err += std::abs(snap.particles.density[i] - e);
    scale += e;
    ++n;
    min_middle = std::min(min_middle, snap.particles.density[i]);
  }
  const double l1 = err / scale;
  report(tag("vacuum_400"), c, {},
         {{"L1_density_relative_clean", l1},
          {"particles_clean", static_cast<double>(n)},
          {"min_density_over_exact_star", min_middle / exact.star_density_left()},
          {"max_h", c.final_state.max_smoothing_length}});
  expect_tube_conservation(c);
  EXPECT_GT(n, 100);
  EXPECT_LT(l1, 0.03);
}

TEST_P(ShockTube, LeBlancSurvives) {
  std::vector<std::string> o{"problem.resolution=3750"};
  for (const auto& j : jitter()) o.push_back(j);
  const CaseResult c = run_case("leblanc", o, tag("leblanc_3750"));
  const Snapshot<1> snap = read_snapshot<1>(c.final_snapshot());
  // The exact internal energy of the shocked thin gas: codes overshoot it
  // at the contact.
  const analytic::RiemannSolver exact({1.0, 0.0, 0.2 / 3.0}, {1e-3, 0.0, 2.0 / 3.0 * 1e-10},
                                      5.0 / 3.0);
  const double u_shocked = exact.star_pressure() / (2.0 / 3.0 * exact.star_density_right());
  report(tag("leblanc_3750"), c, {"L1_density", "L1_density_relative"},
         {{"max_u_over_exact_shocked", snap.particles.internal_energy.maxCoeff() / u_shocked}});
  expect_tube_conservation(c);
  EXPECT_LT(metric(c.run, "L1_density_relative"), 0.01);
}

// problem.mass_ratio = 0.01: thin-state particles 100 times lighter, so
// the thin state's spacing is 10 times the dense state's instead of 1000
// times, and the shocked shell holds about 170 particles at resolution 3000
// instead of 1-2 (equal masses at 3750 or 7500). Its state is then
// measurable: over the central half of the shell (81 particles) the density
// is -2.9% and the pressure -0.6% from the exact state. The shell is then
// about 5% too hot (the overshoot of the shocked thin gas's internal energy
// that LeBlanc is known for), so its density is 3% low; at 7500 both are
// within 0.15%. The bound, 5%, is that overshoot: a shell that is not
// resolved (one particle with equal masses) or not shocked fails it by far.
// The light particles touching the dense gas see its heavy particles in
// their density sums: a pressure blip at the contact (+6% at 3000, +0.05%
// at 7500), not tested here.
TEST_P(ShockTube, LeBlancWithLightThinParticlesResolvesTheShell) {
  std::vector<std::string> o{"problem.resolution=3000", "problem.mass_ratio=0.01"};
  for (const auto& j : jitter()) o.push_back(j);
  const CaseResult c = run_case("leblanc", o, tag("leblanc_3000_mass_ratio"));
  report(tag("leblanc_3000_mass_ratio"), c,
         {"star_right_density_error", "star_right_pressure_error", "right_density_error",
          "L1_density_relative"});
  expect_tube_conservation(c);
  const Snapshot<1> snap = read_snapshot<1>(c.final_snapshot());
  // The shell, between the exact contact (0.748) and shock (0.886).
  long shell = 0;
  for (Eigen::Index i = 0; i < snap.particles.size(); ++i) {
    const double x = snap.particles.position(0, i);
    shell += x > 0.748 && x < 0.886;
  }
  EXPECT_GT(shell, 100);
  EXPECT_LT(std::abs(metric(c.run, "star_right_density_error")), 0.05);
  EXPECT_LT(std::abs(metric(c.run, "star_right_pressure_error")), 0.05);
  EXPECT_LT(std::abs(metric(c.run, "right_density_error")), 0.01);
  EXPECT_LT(metric(c.run, "L1_density_relative"), 0.01);
}

INSTANTIATE_TEST_SUITE_P(Stability, ShockTube, ::testing::Values("regular", "jittered"),
                         [](const auto& info) { return info.param; });

}  // namespace
