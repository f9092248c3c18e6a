// Noh implosion (problems/noh.toml) at test resolutions: it survives the
// stagnation at the centre, conserves energy and momentum, and reaches the
// exact plateau away from the wall-heated core.
//
// Bounds.
//  - Plateau density, mean over 10 post-shock smoothing lengths < r < 0.8 R
//    (noh.cpp; the wall-heated core, too hot and too thin, reaches 6–11
//    post-shock h in 1D and 12–13 in 2D). 1D: measured -0.2% (res 50) and
//    -0.003% (res 200), bound 1%. 2D: the plateau is low by 8.7%, 7.0%,
//    6.7% and 3.0% at res 32, 40, 50 and 100 (SPH's 2D Noh deficit on a
//    Cartesian lattice, converging slowly); bound 10% at res 40.
//  - Shock radius, where the binned density crosses half-way between the
//    pre- and post-shock values: like Sedov's, biased outward by under one
//    smoothing length of the gas it runs into (pre-shock density 4^(D-1)):
//    the bound is that h, 1.2 / resolution / 4^((D-1)/D).
//  - Energy: 2e-5 (1D) to 3e-4 (3D) measured; bound 1e-3. Momentum:
//    round-off.
//  - 3D at a test resolution (res 8: the shock spans ~2 initial spacings)
//    is a survival test only; its figures are printed, not bounded.
#include <cmath>

#include "stability_support.hpp"

namespace {

using namespace sph;
using namespace sph::stability;

const std::vector<std::string> kMetrics{"plateau_density_error", "shock_radius_error",
                                        "centre_density_relative", "L1_density_relative"};

double pre_shock_h(const CaseResult& c) {
  const int D = c.scene.dimension;
  return c.scene.eta / c.scene.resolution / std::pow(4.0, (D - 1.0) / D);
}

void noh_report(const std::string& tag, const CaseResult& c) {
  report(
      tag, c, kMetrics,
      {{"max_h_over_h0", c.final_state.max_smoothing_length * c.scene.resolution / c.scene.eta}});
}

// The ball's edge has half its neighbours, so its h is larger than the
// lattice's; it must stay bounded (the open box's h limit is 4 L / H).
void expect_bounded_h(const CaseResult& c) {
  EXPECT_LT(c.final_state.max_smoothing_length, 2.5 * c.scene.eta / c.scene.resolution);
}

void expect_noh_bounds(const CaseResult& c, double plateau_bound) {
  expect_physical(c);
  expect_bounded_h(c);
  EXPECT_LT(c.run.energy_error, 1e-3);
  EXPECT_LT(c.run.momentum_error, 1e-12);
  EXPECT_LT(std::abs(metric(c.run, "plateau_density_error")), plateau_bound);
  const double R = metric(c.run, "shock_radius_exact");
  EXPECT_LT(std::abs(metric(c.run, "shock_radius") - R), pre_shock_h(c))
      << "shock radius error " << metric(c.run, "shock_radius_error");
}

TEST(StabilityNoh, OneDimensionalPlateauIsExact) {
  const CaseResult c =
      run_case("noh", {"problem.dimension=1", "problem.resolution=100"}, "noh_1d_100");
  noh_report("noh_1d_100", c);
  expect_noh_bounds(c, 0.01);
}

TEST(StabilityNoh, OneDimensionalJitteredPlateauIsExact) {
  const CaseResult c = run_case(
      "noh",
      {"problem.dimension=1", "problem.resolution=100", "problem.jitter=0.01", "problem.seed=3"},
      "noh_1d_100_jitter");
  noh_report("noh_1d_100_jitter", c);
  expect_noh_bounds(c, 0.01);
}

TEST(StabilityNoh, TwoDimensionalPlateauWithinTenPercent) {
  const CaseResult c =
      run_case("noh", {"problem.dimension=2", "problem.resolution=40"}, "noh_2d_40");
  noh_report("noh_2d_40", c);
  expect_noh_bounds(c, 0.10);
}

TEST(StabilityNoh, TwoDimensionalJitteredPlateauWithinTenPercent) {
  const CaseResult c = run_case(
      "noh",
      {"problem.dimension=2", "problem.resolution=40", "problem.jitter=0.01", "problem.seed=3"},
      "noh_2d_40_jitter");
  noh_report("noh_2d_40_jitter", c);
  expect_noh_bounds(c, 0.10);
}

TEST(StabilityNoh, ThreeDimensionalImplosionSurvives) {
  for (const char* jitter : {"0", "0.01"}) {
    const std::string tag = std::string("noh_3d_8") + (std::string(jitter) == "0" ? "" : "_jitter");
    const CaseResult c = run_case(
        "noh",
        {"problem.dimension=3", "problem.resolution=8", std::string("problem.jitter=") + jitter,
         "problem.seed=3", "problem.wall_exclusion=3"},
        tag);
    noh_report(tag, c);
    expect_physical(c);
    expect_bounded_h(c);
    EXPECT_LT(c.run.energy_error, 1e-3);
    EXPECT_LT(c.run.momentum_error, 1e-12);
  }
}

}  // namespace
