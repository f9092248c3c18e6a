// The Sod shock tube against the exact Riemann solution.
//
// Bounds. For a jump of size Δ smeared linearly over a width w, the mean
// absolute error over the unit tube is Δ w / 4. Sod's contact and shock jumps
// in density add to 0.30, so L1(density) < 0.0135 at resolution 200 and
// < 0.0075 at 400 say that the discontinuities are smeared over at most about
// five particle spacings of the low-density state (8 / resolution): what a
// working SPH scheme with artificial viscosity and conductivity does. Shocks
// limit SPH to first order at best, so doubling the resolution must cut the
// error by at least a quarter (measured: by 44%). The 3D tube (cubic lattice,
// 16 layers across) has the lattice noise the field notes describe and is
// allowed seven spacings.
#include <gtest/gtest.h>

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

TEST(SodRegression, OneDimensionalErrorIsBoundedAndConverges) {
  const RunResult coarse = run_sod({"problem.resolution=200"}, "200");
  const RunResult fine = run_sod({"problem.resolution=400"}, "400");
  const double e200 = metric(coarse, "L1_density"), e400 = metric(fine, "L1_density");
  std::cout << "[sod 1D] L1 density " << e200 << " (res 200), " << e400 << " (res 400)\n";
  RecordProperty("L1_density_200", std::to_string(e200));
  RecordProperty("L1_density_400", std::to_string(e400));
  EXPECT_LT(e200, 0.0135);
  EXPECT_LT(e400, 0.0075);
  EXPECT_LT(e400, 0.75 * e200);
  for (const RunResult* r : {&coarse, &fine}) {
    EXPECT_DOUBLE_EQ(r->end_time, 0.2);
    EXPECT_LT(r->energy_error, 1e-3);
    EXPECT_LT(r->momentum_error, 1e-12);
  }
}

TEST(SodRegression, ThreeDimensionalTubePassesALooserBound) {
  const RunResult r = run_sod({"problem.dimension=3", "problem.resolution=32"}, "3d");
  const double e = metric(r, "L1_density");
  std::cout << "[sod 3D] L1 density " << e << " (res 32, " << r.particles << " particles)\n";
  // In 3D the low-density spacing is 2 / resolution; smearing over seven of
  // them (lattice noise costs more than in 1D) gives 0.30 * 7 * 2/32 / 4.
  EXPECT_LT(e, 0.033);
  EXPECT_LT(r.energy_error, 1e-3);
  EXPECT_LT(r.momentum_error, 1e-12);
}

TEST(SodRegression, ArkodeMatchesLeapfrogAndItsEnergyErrorFallsWithRtol) {
  const RunResult leapfrog = run_sod({"problem.resolution=200"}, "lf");
  double previous = 1.0;
  for (const char* rtol : {"1e-3", "1e-4", "1e-5"}) {
    const RunResult r = run_sod({"problem.resolution=200", "integrator.name=arkode",
                                 std::string("integrator.rtol=") + rtol},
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
