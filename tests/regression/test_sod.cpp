// The Sod shock tube against the exact Riemann solution.
//
// Bounds. For a jump of size Δ smeared linearly over a width w, the mean
// absolute error over the unit tube is Δ w / 4. Sod's contact and shock jumps
// in density add to 0.30, so L1(density) < 0.0135 at resolution 200 and
// < 0.0075 at 400 say that the discontinuities are smeared over at most about
// five particle spacings of the low-density state (8 / resolution): what a
// working SPH scheme with artificial viscosity and conductivity does. Shocks
// limit SPH to first order at best, so doubling the resolution must cut the
// error by at least a quarter (measured: by 44%).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "../support/scene_runner.hpp"

namespace {

using namespace sph;
using namespace sph::testing_support;

RunResult run_sod(const std::vector<std::string>& overrides, const std::string& tag) {
  TempFolder out("sod_" + tag);
  std::vector<std::string> all{"output.every=0"};
  all.insert(all.end(), overrides.begin(), overrides.end());
  return run_in(named_scene("sod", all), out.path());
}

// The same bounds hold for both formulations (density.formulation). The
// pressure's largest deviation from p* across the contact (an L∞ error at a
// discontinuity, which need not fall as fast as L1) must still fall when the
// resolution doubles: a blip that stays is a formulation defect, not
// smearing. Returns it at resolution 400.
double check_one_dimensional(const std::string& formulation) {
  const std::string f = "density.formulation=\"" + formulation + "\"";
  const RunResult coarse = run_sod({"problem.resolution=200", f}, "200_" + formulation);
  const RunResult fine = run_sod({"problem.resolution=400", f}, "400_" + formulation);
  const double e200 = metric(coarse, "L1_density"), e400 = metric(fine, "L1_density");
  std::cout << "[sod 1D " << formulation << "] L1 density " << e200 << " (res 200), " << e400
            << " (res 400)\n";
  ::testing::Test::RecordProperty("L1_density_200_" + formulation, std::to_string(e200));
  ::testing::Test::RecordProperty("L1_density_400_" + formulation, std::to_string(e400));
  EXPECT_LT(e200, 0.0135);
  EXPECT_LT(e400, 0.0075);
  EXPECT_LT(e400, 0.75 * e200);
  for (const RunResult* r : {&coarse, &fine}) {
    EXPECT_DOUBLE_EQ(r->end_time, 0.2);
    EXPECT_LT(r->energy_error, 1e-3);
    EXPECT_LT(r->momentum_error, 1e-12);
  }
  const double peak200 = metric(coarse, "star_pressure_peak_error");
  const double peak400 = metric(fine, "star_pressure_peak_error");
  std::cout << "[sod 1D " << formulation << "] star pressure peak error " << peak200 << ", "
            << peak400 << "\n";
  EXPECT_LT(peak400, peak200);
  return peak400;
}

TEST(SodRegression, OneDimensionalErrorIsBoundedAndConverges) {
  check_one_dimensional("density_energy");
}

// Pressure-energy SPH builds its force from a pressure that is smooth where
// ρ and u jump at the contact, so its pressure there must deviate less from
// p* than density-energy SPH's (measured at 400: 1.6% against 4.1%).
TEST(SodRegression, OneDimensionalPressureEnergyConvergesWithAFlatterContact) {
  const double pressure_energy = check_one_dimensional("pressure_energy");
  const RunResult density_energy = run_sod({"problem.resolution=400"}, "400_reference");
  EXPECT_LT(pressure_energy, metric(density_energy, "star_pressure_peak_error"));
}

// Multi-D tubes: the states on each side of every wave, not only a norm. A
// cubic lattice stretched along x by the rarefaction (2.35x in the left star
// region) loses its SPH density estimate (+7% at that stretch for the cubic
// spline), so the gas stopped expanding early: the left star pressure came
// out 30% high, the right one 10% low, a 42% jump across a contact where the
// exact pressure is continuous (6% in 2D), at every resolution. The bcc
// lattice (and the kernel's default eta) keeps the estimate within 0.3% at
// any stretch, so the remaining errors are the smeared waves' tails, which
// fall with resolution. With the cubic spline on bcc the contact pressure
// jump still levelled off near -1.3% in 2D and grew in 3D (-0.25%, -0.97%
// at 192, 384); with the quintic, the tube's 2D/3D default, it falls (3D:
// +0.65%, -0.13%) and stays within 0.35% up to 768 (README).
//
// Bounds. Each plateau is measured over its central half, at least one
// kernel support from a wave (shock_tube.cpp). The pressure must be
// continuous across the contact to 2% (a third of the 2D defect, a twentieth
// of the 3D one), each star state and the undisturbed state ahead of the
// shock within 3% at both resolutions, and the largest of those errors must
// shrink when the resolution doubles, as must the contact's jump, the
// largest pressure deviation across it (star_pressure_peak_error: 2D bcc
// 3.4% then 2.8%, 3D 3.5% then 2.7%) and L1 (by a quarter, as in 1D).
void check_multi_d_tube(int dimension, int coarse_resolution, const std::string& lattice = "bcc",
                        const std::string& formulation = "density_energy") {
  const std::string d = "problem.dimension=" + std::to_string(dimension);
  const std::string f = "density.formulation=\"" + formulation + "\"";
  double previous_worst = 1.0, previous_l1 = 1.0, previous_jump = 1.0, previous_peak = 1.0;
  for (int resolution : {coarse_resolution, 2 * coarse_resolution}) {
    const std::string tag = std::to_string(dimension) + "d_" + std::to_string(resolution) + "_" +
                            lattice + "_" + formulation;
    const RunResult r = run_sod({d, "problem.resolution=" + std::to_string(resolution),
                                 "problem.lattice=\"" + lattice + "\"", f},
                                tag);
    const double jump = metric(r, "contact_pressure_jump");
    const double l1 = metric(r, "L1_density");
    const double peak = metric(r, "star_pressure_peak_error");
    double worst = 0.0;
    std::cout << "[sod " << dimension << "D " << lattice << " " << formulation << " res "
              << resolution << ", " << r.particles << " particles] L1 density " << l1
              << ", contact pressure jump " << jump;
    for (const char* name :
         {"star_left_pressure_error", "star_left_density_error", "star_right_pressure_error",
          "star_right_density_error", "right_pressure_error", "right_density_error"}) {
      const double e = metric(r, name);
      std::cout << ", " << name << " " << e;
      EXPECT_LT(std::abs(e), 0.03) << name << " at resolution " << resolution;
      worst = std::max(worst, std::abs(e));  // a missing (NaN) metric fails above
    }
    std::cout << ", star_pressure_peak_error " << peak << "\n";
    EXPECT_LT(std::abs(jump), 0.02) << "at resolution " << resolution;
    EXPECT_LT(peak, previous_peak) << "at resolution " << resolution;
    EXPECT_LT(std::abs(jump), previous_jump) << "at resolution " << resolution;
    EXPECT_LT(worst, previous_worst) << "at resolution " << resolution;
    EXPECT_LT(l1, 0.75 * previous_l1) << "at resolution " << resolution;
    EXPECT_LT(r.energy_error, 1e-3);
    EXPECT_LT(r.momentum_error, 1e-12);
    previous_worst = worst;
    previous_l1 = l1;
    previous_jump = std::abs(jump);
    previous_peak = peak;
  }
}

TEST(SodRegression, TwoDimensionalTubeHasTheExactStarStates) {
  check_multi_d_tube(2, 384);
}

// Pressure-energy SPH (density.formulation) is built to keep the pressure
// continuous across the contact: the same bounds as the density-energy tube.
TEST(SodRegression, TwoDimensionalPressureEnergyTubeHasTheExactStarStates) {
  check_multi_d_tube(2, 384, "bcc", "pressure_energy");
}

// 192 and 384, not lower: at 96 and 192 the cubic spline's jump still fell
// (+0.50%, -0.25%) and hid that it grows beyond.
TEST(SodRegression, ThreeDimensionalTubeHasTheExactStarStates) {
  check_multi_d_tube(3, 192);
}

// Both states on a relaxed glass (problem.lattice = "glass"): no lattice to
// be stretched, and the same bounds hold. Measured in 2D at 384 and 768
// (the scene's switched conductivity): contact jump 0.20% then 0.005%, worst
// state error 0.27% then 0.04%, L1 2.93e-3 then 1.61e-3.
TEST(SodRegression, TwoDimensionalTubeOnAGlassHasTheExactStarStates) {
  check_multi_d_tube(2, 384, "glass");
}

TEST(SodRegression, ArkodeMatchesLeapfrogAndItsEnergyErrorFallsWithRtol) {
  const RunResult leapfrog = run_sod({"problem.resolution=200"}, "lf");
  double previous = 1.0;
  for (const char* rtol : {"1e-3", "1e-4", "1e-5"}) {
    const RunResult r = run_sod({"problem.resolution=200", "integrator.name=arkode",
                                 std::string("integrator.arkode.rtol=") + rtol},
                                std::string("ark") + rtol);
    std::cout << "[sod arkode rtol " << rtol << "] L1 density " << metric(r, "L1_density")
              << ", energy error " << r.energy_error << "\n";
    EXPECT_LT(metric(r, "L1_density"), 0.0135);
    EXPECT_LT(r.energy_error, previous);
    previous = r.energy_error;
  }
  EXPECT_LT(previous, leapfrog.energy_error);
}

}  // namespace
