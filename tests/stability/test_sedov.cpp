// Sedov–Taylor blast (problems/sedov.toml) at test resolutions: it survives,
// conserves energy and momentum, and puts the shock where Kamm & Timmes'
// solution does. A time-step collapse is an error, not a hang.
//
// Bounds.
//  - Energy. The leapfrog with one global step loses energy only in the
//    first few steps, while the blast accelerates from rest faster than a
//    step set from particles at rest anticipates: measured 4.0e-4 (2D) and
//    5.4e-4 (3D) at the scene's cfl = 0.1, 1.4e-3 at cfl = 0.3 (2D and 3D
//    alike, any resolution). Bounds: 1e-3 at cfl 0.1, 3e-3 at cfl 0.3.
//    Momentum: pair forces are exactly antisymmetric, so round-off only
//    (1e-12 of Σ m|v|).
//  - Shock radius. The shock is smeared over about 2h. The half-height
//    crossing of the binned density (sedov.cpp) lies 0.69–0.78 h0 outside
//    the exact radius at every resolution measured (2D 64–256, 3D 16–32;
//    h0 = eta / resolution, the ambient smoothing length): the error is
//    first order, and the bound is one h0. That is 7.3% of R at 2D res 64,
//    3.6% at 128 and 17% at 3D res 20 (3D res 32 gives 7.4%).
//  - Density profile. The shell (exact peak 4, width ~0.1 R) is only two
//    smoothing lengths thick at these resolutions: the relative L1 of the
//    binned density is 0.32 (2D res 64), 0.19 (128), 0.35 (3D res 20), and
//    the densest shell holds 63%, 74% and 36% of the exact peak.
#include <algorithm>
#include <chrono>

#include "sph/analytic.hpp"
#include "sph/right_hand_side.hpp"
#include "sph/timestep.hpp"
#include "stability_support.hpp"

namespace {

using namespace sph;
using namespace sph::stability;

const std::vector<std::string> kMetrics{"shock_radius_error", "peak_density_relative",
                                        "L1_density_relative"};

// |R_sph - R| in units of the ambient smoothing length eta / resolution.
double shock_offset_in_h(const CaseResult& c) {
  const double R = metric(c.run, "shock_radius_exact");
  return std::abs(metric(c.run, "shock_radius") - R) / (c.scene.eta / c.scene.resolution);
}

void expect_sedov_bounds(const CaseResult& c, double energy_bound, double l1_bound,
                         double peak_floor) {
  expect_physical(c);
  EXPECT_LT(c.run.energy_error, energy_bound);
  EXPECT_LT(c.run.momentum_error, 1e-12);
  EXPECT_LT(shock_offset_in_h(c), 1.0)
      << "shock radius error " << metric(c.run, "shock_radius_error");
  EXPECT_LT(metric(c.run, "L1_density_relative"), l1_bound);
  EXPECT_GT(metric(c.run, "peak_density_relative"), peak_floor);
}

TEST(StabilitySedov, TwoDimensionalBlastPutsTheShockWithinOneSmoothingLength) {
  const CaseResult c =
      run_case("sedov", {"problem.dimension=2", "problem.resolution=64"}, "sedov_2d_64");
  report("sedov_2d_64", c, kMetrics, {{"shock_offset_h", shock_offset_in_h(c)}});
  expect_sedov_bounds(c, 1e-3, 0.4, 0.5);
}

TEST(StabilitySedov, JitteredLatticeGivesTheSameBlast) {
  const CaseResult c = run_case(
      "sedov",
      {"problem.dimension=2", "problem.resolution=64", "problem.jitter=0.01", "problem.seed=7"},
      "sedov_2d_64_jitter");
  report("sedov_2d_64_jitter", c, kMetrics, {{"shock_offset_h", shock_offset_in_h(c)}});
  expect_sedov_bounds(c, 1e-3, 0.4, 0.5);
}

// On a relaxed glass (no lattice directions for the blast to run along) the
// blast meets the lattice's bounds. Measured: relative L1 0.366 (2D res 64,
// against the lattice's 0.32; the glass's density noise), 0.260 and 0.291
// (3D 32^3 and 64^3, against 0.270 and 0.273), shock radius +4.7% and +2.8%
// (against +5.0% and +2.6%).
TEST(StabilitySedov, GlassGivesTheSameBlast) {
  const CaseResult c = run_case(
      "sedov", {"problem.dimension=2", "problem.resolution=64", "problem.lattice=\"glass\""},
      "sedov_2d_64_glass");
  report("sedov_2d_64_glass", c, kMetrics, {{"shock_offset_h", shock_offset_in_h(c)}});
  expect_sedov_bounds(c, 1e-3, 0.4, 0.5);
}

TEST(StabilitySedov, ShockRadiusErrorIsFirstOrderInResolution) {
  // cfl 0.3: the shock radius does not depend on it (5.43% vs 5.41% at res
  // 64), the run is three times cheaper, and the energy bound is 3e-3.
  const CaseResult coarse =
      run_case("sedov", {"problem.dimension=2", "problem.resolution=64", "integrator.cfl=0.3"},
               "sedov_2d_64_c03");
  const CaseResult fine =
      run_case("sedov", {"problem.dimension=2", "problem.resolution=128", "integrator.cfl=0.3"},
               "sedov_2d_128_c03");
  report("sedov_2d_64_cfl0.3", coarse, kMetrics);
  report("sedov_2d_128_cfl0.3", fine, kMetrics);
  expect_sedov_bounds(coarse, 3e-3, 0.4, 0.5);
  expect_sedov_bounds(fine, 3e-3, 0.25, 0.65);
  const double e64 = std::abs(metric(coarse.run, "shock_radius_error"));
  const double e128 = std::abs(metric(fine.run, "shock_radius_error"));
  EXPECT_LT(e128, 0.04);       // a few percent at moderate resolution
  EXPECT_LT(e128, 0.6 * e64);  // first order: halves when h halves
  EXPECT_LT(metric(fine.run, "L1_density_relative"),
            0.75 * metric(coarse.run, "L1_density_relative"));
}

TEST(StabilitySedov, ThreeDimensionalBlastPutsTheShockWithinOneSmoothingLength) {
  const CaseResult c =
      run_case("sedov", {"problem.dimension=3", "problem.resolution=20"}, "sedov_3d_20");
  report("sedov_3d_20", c, kMetrics, {{"shock_offset_h", shock_offset_in_h(c)}});
  expect_sedov_bounds(c, 1e-3, 0.45, 0.3);
}

// With one global step, every particle moves at the step of the most
// demanding one. Measured from the stored h, v_sig and |a| of the mid-run
// and final snapshots: the fraction of particles whose own step
// min(C_cour h / v_sig, C_force sqrt(h / |a|)) exceeds 4 times the global
// one. Measured: 84% at t = 0.025 and 70% at 0.05 (3D res 32: 84% -> 64%),
// all of them ambient gas ahead of the shock; every particle inside R is
// within 4x of the global step (at most 3.8x in 2D, 2.3x in 3D: the hot
// centre and the shell ask for similar steps). Individual (block) steps would let the cold gas step
// less often, provided a limiter wakes it before the shock arrives.
TEST(StabilitySedov, MostParticlesCouldTakeMuchLongerSteps) {
  const CaseResult c = run_case(
      "sedov", {"problem.dimension=2", "problem.resolution=64", "output.times=[0.025, 0.05]"},
      "sedov_2d_64_steps");
  ASSERT_EQ(c.run.snapshots.size(), 3u);
  std::vector<std::pair<std::string, double>> figures;
  for (std::size_t k = 1; k < 3; ++k) {
    const Snapshot<2> snap = read_snapshot<2>(c.run.snapshots[k]);
    const Particles<2>& p = snap.particles;
    // Each particle's own step, from the time-step module.
    const Eigen::ArrayXd dt = particle_time_steps(p, c.scene.time_steps).array();
    const double global = global_time_step(p, c.scene.time_steps);
    const double fraction = (dt > 4.0 * global).cast<double>().mean();
    // The same among the particles the shock has reached (r < R): not only
    // the cold ambient gas could step longer.
    const double R =
        analytic::SedovTaylor(2, c.scene.eos.gamma, 1.0, 1.0).shock_radius(snap.info.time);
    long inside = 0, inside_long = 0;
    double inside_max = 0.0;
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      if ((p.position.col(i) - Vec<2>::Constant(0.5)).norm() >= R) continue;
      ++inside;
      if (dt[i] > 4.0 * global) ++inside_long;
      inside_max = std::max(inside_max, dt[i] / global);
    }
    const std::string when = k == 1 ? "mid" : "end";
    figures.push_back({"global_dt_" + when, global});
    figures.push_back({"fraction_above_4x_" + when, fraction});
    figures.push_back({"fraction_above_4x_inside_R_" + when,
                       static_cast<double>(inside_long) / static_cast<double>(inside)});
    figures.push_back({"max_dt_over_global_inside_R_" + when, inside_max});
    figures.push_back({"median_dt_over_global_" + when, [&] {
                         std::vector<double> v(dt.data(), dt.data() + dt.size());
                         std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
                         return v[v.size() / 2] / global;
                       }()});
    // The ambient gas is cold: its own step is far longer than the blast's.
    EXPECT_GT(fraction, 0.5) << when;
  }
  report("sedov_2d_64_steps", c, {}, figures);
}

TEST(StabilityCollapse, AbsurdBlastStopsWithATimeStepCollapseNotAHang) {
  // E = 1e20 in 256 particles: c ~ 1e11, so the first CFL step is ~1e-13,
  // below the scene's time.dt_floor = 1e-10.
  const Scene scene = testing_support::named_scene(
      "sedov",
      {"problem.dimension=2", "problem.resolution=16", "problem.energy=1e20", "output.every=0"});
  testing_support::TempFolder out("stability_collapse");
  const auto start = std::chrono::steady_clock::now();
  try {
    testing_support::run_in(scene, out.path());
    FAIL() << "the run should have stopped with a time-step collapse";
  } catch (const StateError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("time-step collapse"), std::string::npos) << message;
    EXPECT_NE(message.find("step 1,"), std::string::npos) << message;
    std::cout << "[stability] collapse: " << message << "\n";
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 10.0);
}

}  // namespace
