// Individual time steps (include/sph/block_leapfrog.hpp): power-of-two bins
// of the output interval, block-step KDK on the active particles, and the
// wake-up limiter. The Sedov blast is the case they are for: the cold gas
// ahead of the shock can step far longer than the hot centre.
#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "../support/messages.hpp"
#include "../support/scene_runner.hpp"
#include "sph/analytic.hpp"
#include "sph/snapshot.hpp"

namespace {

using namespace sph;
using namespace sph::testing_support;

double counter(const RunResult& r, const std::string& name) {
  for (const auto& [key, value] : r.counters)
    if (key == name) return value;
  return std::nan("");
}

// 2D Sedov at 64^2 to t = 0.05, snapshots every 0.01: individual steps with
// and without the limiter, and the global step.
struct SedovRuns {
  RunResult global, limited, unlimited;
  Snapshot<2> global_end, limited_end, unlimited_end;
  std::vector<std::shared_ptr<TempFolder>> folders;  // the snapshots, until the end
};

const SedovRuns& sedov_runs() {
  static const SedovRuns runs = [] {
    SedovRuns r;
    const std::vector<std::string> base{"problem.dimension=2", "problem.resolution=64"};
    auto run = [&](const std::string& steps, const std::string& limiter, const std::string& tag,
                   Snapshot<2>& end) {
      std::vector<std::string> overrides = base;
      overrides.push_back("integrator.leapfrog.time_steps=" + steps);
      overrides.push_back("integrator.leapfrog.limiter=" + limiter);
      // ctest runs each test in its own process, in parallel: a folder per process.
      r.folders.push_back(
          std::make_shared<TempFolder>("individual_" + tag + "_" + std::to_string(::getpid())));
      const RunResult result = run_in(named_scene("sedov", overrides), r.folders.back()->path());
      end = read_snapshot<2>(result.snapshots.back());
      return result;
    };
    r.global = run("global", "true", "global", r.global_end);
    r.limited = run("individual", "true", "limited", r.limited_end);
    r.unlimited = run("individual", "false", "unlimited", r.unlimited_end);
    for (const auto* x : {&r.global, &r.limited, &r.unlimited})
      std::cout << "[individual steps] steps " << x->steps << ", particle updates "
                << counter(*x, "particle_updates") << ", energy error " << x->energy_error
                << ", peak radius error " << metric(*x, "peak_radius_error") << ", L1 "
                << metric(*x, "L1_density") << "\n";
    return r;
  }();
  return runs;
}

// The point of it: far fewer particle updates than the global step takes
// (N per step), the same blast. The cold gas can step up to the whole
// output interval, so the saving is large: at least 4x here (measured 8x).
TEST(IndividualSteps, SedovTakesFarFewerParticleUpdatesForTheSameBlast) {
  const SedovRuns& r = sedov_runs();
  const double n = static_cast<double>(r.global.particles);
  EXPECT_DOUBLE_EQ(counter(r.global, "particle_updates"), n * (r.global.steps + 1));
  EXPECT_LT(counter(r.limited, "particle_updates"), counter(r.global, "particle_updates") / 4.0);
  // The shell where the global step puts it: the densest shell within one
  // lattice spacing (1/64 = 6% of R) of the global run's.
  const double R = analytic::SedovTaylor(2, 5.0 / 3.0, 1.0, 1.0).shock_radius(0.05);
  const double spacing = 1.0 / 64.0;
  EXPECT_LT(
      std::abs(metric(r.limited, "peak_radius_error") - metric(r.global, "peak_radius_error")) * R,
      spacing);
  // Energy: an error that moves the shock by less than a tenth of a
  // spacing, R ∝ E^(1/5): |dE/E| < 5 (0.1 spacing) / R = 3.0%.
  const double energy_bound = 5.0 * 0.1 * spacing / R;
  EXPECT_LT(r.limited.energy_error, energy_bound);
}

// What the limiter prevents: without it the shock runs into gas asleep on
// steps of the whole output interval, which feels the shock only when its
// step ends. The densest shell then lags the global run's by more than half
// a lattice spacing (the smallest shift a shell position resolves), where
// the limited run's does not move; and energy is conserved worse.
TEST(IndividualSteps, WithoutTheLimiterTheShockRunsOverSleepingGas) {
  const SedovRuns& r = sedov_runs();
  const double R = analytic::SedovTaylor(2, 5.0 / 3.0, 1.0, 1.0).shock_radius(0.05);
  const double half_spacing = 0.5 / 64.0 / R;  // relative to R
  const double lag_unlimited =
      std::abs(metric(r.unlimited, "peak_radius_error") - metric(r.global, "peak_radius_error"));
  const double lag_limited =
      std::abs(metric(r.limited, "peak_radius_error") - metric(r.global, "peak_radius_error"));
  EXPECT_GT(lag_unlimited, half_spacing);
  EXPECT_LT(lag_limited, half_spacing);
  EXPECT_GT(r.unlimited.energy_error, r.limited.energy_error);
  EXPECT_EQ(counter(r.unlimited, "wake_ups"), 0.0);
  EXPECT_GT(counter(r.limited, "wake_ups"), 0.0);
}

// Every output time is hit exactly, every particle is synchronised there
// (its last step ended at the output), and the bins are powers of two of the
// interval within the deepest one.
TEST(IndividualSteps, OutputTimesAreHitExactlyWithEveryParticleSynchronised) {
  const SedovRuns& r = sedov_runs();
  ASSERT_EQ(r.limited.snapshots.size(), 6u);
  for (std::size_t k = 0; k < r.limited.snapshots.size(); ++k) {
    const Snapshot<2> s = read_snapshot<2>(r.limited.snapshots[k]);
    if (k == 0) {
      EXPECT_EQ(s.info.time, 0.0);
      continue;
    }
    // The schedule's times, output.every = 0.01 (scene.cpp: min(k every, end)).
    EXPECT_EQ(s.info.time, std::min(static_cast<long>(k) * 0.01, 0.05)) << "snapshot " << k;
    ASSERT_EQ(s.particles.time_bin.size(), s.particles.size());
    EXPECT_GE(s.particles.time_bin.minCoeff(), 0);
    EXPECT_LE(s.particles.time_bin.maxCoeff(), 30);
  }
  EXPECT_EQ(r.limited_end.info.time, 0.05);
  // A histogram of bins is reported: its counts add up to N.
  double total = 0.0;
  for (int b = 0; b <= 30; ++b) {
    const double c = counter(r.limited, "bin_" + std::to_string(b) + "_particles");
    if (!std::isnan(c)) total += c;
  }
  EXPECT_EQ(total, static_cast<double>(r.limited.particles));
}

// A run continued from one of its snapshots ends bit for bit where the
// uninterrupted one ends: a snapshot is a synchronised state, and the bins
// follow from its stored fields.
TEST(IndividualSteps, RestartContinuesBitForBit) {
  const Scene scene =
      named_scene("sedov", {"problem.dimension=2", "problem.resolution=32", "time.end=0.03",
                            "integrator.leapfrog.time_steps=individual"});
  TempFolder whole("individual_restart_whole"), part("individual_restart_part");
  const RunResult uninterrupted = run_in(scene, whole.path());
  ASSERT_EQ(uninterrupted.snapshots.size(), 4u);
  const RunResult resumed = run_in(scene, part.path(), uninterrupted.snapshots[1]);
  const Snapshot<2> a = read_snapshot<2>(uninterrupted.snapshots.back());
  const Snapshot<2> b = read_snapshot<2>(resumed.snapshots.back());
  EXPECT_EQ(a.info.step, b.info.step);
  EXPECT_TRUE(a.particles.position == b.particles.position);
  EXPECT_TRUE(a.particles.velocity == b.particles.velocity);
  EXPECT_TRUE(a.particles.internal_energy == b.particles.internal_energy);
  EXPECT_TRUE(a.particles.alpha == b.particles.alpha);
  EXPECT_TRUE(a.particles.time_bin == b.particles.time_bin);
}

// A snapshot of a global-step run without a gradient pass (no switch) has
// no div v; continuing it with individual steps evaluates afresh and runs on.
TEST(IndividualSteps, ContinueAGlobalRunThatStoredNoDivergence) {
  // sod.toml switches its conductivity (a gradient pass): this run does not.
  const std::vector<std::string> base{"problem.resolution=96", "time.end=0.04", "output.every=0.02",
                                      "effects.artificial_conductivity.switch=\"none\""};
  TempFolder global_run("individual_from_global_a"), continued("individual_from_global_b");
  const RunResult g = run_in(named_scene("sod", base), global_run.path());
  ASSERT_EQ(g.snapshots.size(), 3u);
  ASSERT_EQ(read_snapshot<1>(g.snapshots[1]).particles.velocity_divergence.size(), 0);
  std::vector<std::string> individual = base;
  individual.push_back("integrator.leapfrog.time_steps=individual");
  const RunResult r = run_in(named_scene("sod", individual), continued.path(), g.snapshots[1]);
  EXPECT_EQ(r.end_time, 0.04);
  // The same tube: the density L1 of the two ends within 10% of each other.
  EXPECT_NEAR(metric(r, "L1_density"), metric(g, "L1_density"), 0.1 * metric(g, "L1_density"));
}

// The same answer, bit for bit, on one thread and on two.
TEST(IndividualSteps, ResultsDoNotDependOnTheThreadCount) {
  const Scene scene =
      named_scene("sedov", {"problem.dimension=2", "problem.resolution=32", "time.end=0.02",
                            "integrator.leapfrog.time_steps=individual"});
  TempFolder one("individual_one_thread"), two("individual_two_threads");
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const RunResult a = run_in(scene, one.path());
  omp_set_num_threads(2);
  const RunResult b = run_in(scene, two.path());
  omp_set_num_threads(threads);
  const Snapshot<2> x = read_snapshot<2>(a.snapshots.back());
  const Snapshot<2> y = read_snapshot<2>(b.snapshots.back());
  EXPECT_TRUE(x.particles.position == y.particles.position);
  EXPECT_TRUE(x.particles.internal_energy == y.particles.internal_energy);
  EXPECT_EQ(counter(a, "particle_updates"), counter(b, "particle_updates"));
}

// ARKODE takes one global step: asking it for individual steps is refused
// with a message that says so.
TEST(IndividualSteps, ArkodeRefusesThem) {
  try {
    named_scene("sedov", {"problem.dimension=2", "integrator.leapfrog.time_steps=individual",
                          "integrator.name=arkode"});
    ADD_FAILURE() << "arkode accepted integrator.leapfrog.time_steps = \"individual\"";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("individual time steps"), std::string::npos) << what;
    EXPECT_NE(what.find("integrator.name = \"leapfrog\""), std::string::npos) << what;
  }
}

}  // namespace
