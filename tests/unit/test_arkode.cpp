// Unit tests of the ARKODE ERKStep integrator (include/sph/arkode.hpp).
//
// The smooth problem is a periodic sound wave (problem sound_wave) of 8
// particles per wavelength, so that the time error of the resolved mode is
// large enough to measure above round-off within a CFL-stable step. Time
// errors are measured against a reference solution of the same semi-discrete
// system (Dormand–Prince at a fixed step four times finer than the finest
// step measured: its own error is ~1e-3 of the smallest error measured), so
// the discretisation error of SPH itself does not mask them.
// density.tolerance is tight (1e-12) so that the smoothing-length iteration
// does not add noise to the right-hand side at the levels measured.
//
// These problems are a few dozen particles: they run on one OpenMP thread,
// where a parallel region costs more than it saves (and, on a busy machine,
// far more).

#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sph/arkode.hpp"
#include "sph/integrate.hpp"
#include "sph/problems.hpp"
#include "sph/scene.hpp"
#include "sph/simulation.hpp"
#include "sph/snapshot.hpp"
#include "sph/solver.hpp"

namespace {

using sph::Arkode;
using sph::ArkodeSettings;
using sph::Particles;

constexpr double kAmplitude = 0.01;  // relative density amplitude of the wave
constexpr double kSoundSpeed = 1.0;  // sqrt(gamma P / rho) for the defaults below
constexpr double kWaveEnd = 0.2;     // end time of the order and tolerance runs

// A sound wave scene; `extra` may add tables (but not [problem], [time] or
// [density]).
sph::Scene wave_scene(int dimension, int resolution, const std::string& extra = "") {
  const std::string text =
      "[problem]\n"
      "generator = \"sound_wave\"\n"
      "dimension = " +
      std::to_string(dimension) +
      "\n"
      "resolution = " +
      std::to_string(resolution) +
      "\n"
      "amplitude = 0.01\n"
      "wavelengths = 4\n"
      "density = 1.0\n"
      "pressure = 0.6\n"
      "[time]\n"
      "end = 0.2\n"
      "[density]\n"
      "tolerance = 1e-12\n" +
      extra;
  return sph::load_scene_text(text, "arkode_test", "<test_arkode>");
}

// The state of a scene and the solver the scene names (solver.hpp, as a run
// builds it).
template <int D>
struct Problem {
  explicit Problem(sph::Scene s)
      : scene(std::move(s)),
        state(sph::generate_initial_state<D>(scene)),
        solver(scene, state.domain),
        rhs(solver.rhs()) {}
  sph::Scene scene;
  sph::InitialState<D> state;
  sph::Solver<D> solver;
  sph::RightHandSide<D>& rhs;
};

// Integrates a copy of the initial state to `t_end` and returns it.
template <int D>
Particles<D> integrate(Problem<D>& problem, sph::Integrator<D>& integrator, double t_end) {
  Particles<D> p = problem.state.particles;
  integrator.initialise(p, 0.0);
  double t = 0.0;
  while (t < t_end) t = integrator.step(p, t, t_end);
  EXPECT_EQ(t, t_end);
  return p;
}

template <int D>
Particles<D> integrate_arkode(const sph::Scene& scene, const ArkodeSettings& settings,
                              double t_end) {
  Problem<D> problem(scene);
  Arkode<D> arkode(problem.rhs, settings);
  return integrate(problem, arkode, t_end);
}

// max |Δv| over particles and components, in units of the wave's velocity
// amplitude c A.
template <int D>
double velocity_error(const Particles<D>& a, const Particles<D>& b) {
  return (a.velocity - b.velocity).cwiseAbs().maxCoeff() / (kSoundSpeed * kAmplitude);
}

double counter(const std::vector<std::pair<std::string, double>>& counters,
               const std::string& name) {
  for (const auto& [key, value] : counters)
    if (key == name) return value;
  ADD_FAILURE() << "no counter " << name;
  return std::numeric_limits<double>::quiet_NaN();
}

// The 1D wave at kWaveEnd, integrated far more accurately than any run
// measured against it.
const Particles<1>& reference_wave() {
  static const Particles<1> reference = [] {
    ArkodeSettings settings;
    settings.method = "dormand_prince_5";
    settings.fixed_dt = 0.01 / 16;
    return integrate_arkode<1>(wave_scene(1, 32), settings, kWaveEnd);
  }();
  return reference;
}

// One OpenMP thread for the duration of a test (see the top of the file).
class OneThread : public testing::Test {
 protected:
  void SetUp() override {
    threads_ = omp_get_max_threads();
    omp_set_num_threads(1);
  }
  void TearDown() override { omp_set_num_threads(threads_); }

 private:
  int threads_ = 1;
};

class ArkodeOrder : public OneThread {};
class ArkodeTolerance : public OneThread {};
class ArkodeStepping : public OneThread {};
class ArkodeLeapfrog : public OneThread {};
class ArkodeFailure : public OneThread {};
class ArkodeConfig : public OneThread {};

// ---------------------------------------------------------------------------
// Convergence.

// At a fixed step the error falls as dt^p, p the order of the Butcher table.
TEST_F(ArkodeOrder, FixedStepErrorFallsAtTheMethodsOrder) {
  const sph::Scene scene = wave_scene(1, 32);
  const Particles<1>& reference = reference_wave();
  for (const sph::ArkodeMethod& method : sph::arkode_methods()) {
    std::vector<double> errors;
    for (const double dt : {0.01, 0.005, 0.0025}) {
      ArkodeSettings settings;
      settings.method = method.name;
      settings.fixed_dt = dt;
      errors.push_back(velocity_error(integrate_arkode<1>(scene, settings, kWaveEnd), reference));
    }
    for (std::size_t k = 1; k < errors.size(); ++k) {
      const double order = std::log2(errors[k - 1] / errors[k]);
      std::printf("[ ARKODE   ] %-20s observed order %.2f (errors %.3e -> %.3e, nominal %d)\n",
                  method.name.c_str(), order, errors[k - 1], errors[k], method.order);
      EXPECT_NEAR(order, method.order, 0.7) << method.name;
    }
  }
}

// With error control the error follows the tolerance down.
TEST_F(ArkodeTolerance, ErrorFallsAsRtolTightens) {
  const sph::Scene scene = wave_scene(1, 32);
  const Particles<1>& reference = reference_wave();
  for (const std::string method : {"bogacki_shampine_3", "dormand_prince_5"}) {
    double previous = std::numeric_limits<double>::infinity();
    for (const double rtol : {1e-3, 1e-5, 1e-7}) {
      ArkodeSettings settings;
      settings.method = method;
      settings.rtol = rtol;
      settings.atol = 1e-12;        // the relative tolerance governs
      settings.steps = {1.0, 1.0};  // loose CFL: accuracy limits the step
      const double error =
          velocity_error(integrate_arkode<1>(scene, settings, kWaveEnd), reference);
      std::printf("[ ARKODE   ] %-20s rtol %.0e: error %.3e\n", method.c_str(), rtol, error);
      EXPECT_LT(error, previous / 10) << method << " rtol " << rtol;
      EXPECT_LT(error, 100 * rtol) << method << " rtol " << rtol;
      previous = error;
    }
  }
}

// ---------------------------------------------------------------------------
// Stepping: stop times, the CFL bound, periodic wrap, restart.

// Output times are hit exactly, no step passes one, and no step exceeds the
// CFL step at the state it starts from, however loose the tolerance.
TEST_F(ArkodeStepping, HitsOutputTimesAndKeepsTheCflBound) {
  Problem<1> problem(wave_scene(1, 32));
  ArkodeSettings settings;
  settings.rtol = 0.1;
  settings.atol = 0.1;
  settings.steps = {0.3, 0.25};
  Arkode<1> arkode(problem.rhs, settings);
  Particles<1>& p = problem.state.particles;
  arkode.initialise(p, 0.0);
  double t = 0.0;
  for (const double t_stop : {0.013, 0.05, 0.1}) {
    while (t < t_stop) {
      const double cfl_step = sph::global_time_step(p, settings.steps);
      const double before = t;
      t = arkode.step(p, t, t_stop);
      ASSERT_LE(t, t_stop);
      EXPECT_LE(arkode.last_step(), cfl_step * (1 + 1e-9)) << "step from t = " << before;
      EXPECT_NEAR(t - before, arkode.last_step(), 1e-12);
    }
    EXPECT_EQ(t, t_stop);
  }
  const auto counters = arkode.counters();
  EXPECT_GT(counter(counters, "stability_limited_steps"), 0);
  EXPECT_GE(counter(counters, "step_attempts"), counter(counters, "steps"));
  // Stages at a state evaluated just before (FSAL, the stability hook) are
  // answered from the particles: never more SPH evaluations than ARKODE asked
  // for, plus the first and one per output time (interpolated there).
  EXPECT_LE(counter(counters, "sph_evaluations"), counter(counters, "rhs_evaluations") + 4);
  EXPECT_GT(counter(counters, "min_step"), 0.0);
  EXPECT_LE(counter(counters, "min_step"), counter(counters, "max_step"));
}

// The particles returned are evaluated at the returned state: their density
// is what a fresh evaluation there gives.
TEST_F(ArkodeStepping, ParticleFieldsMatchTheReturnedState) {
  Problem<1> problem(wave_scene(1, 32));
  Arkode<1> arkode(problem.rhs, ArkodeSettings{});
  Particles<1>& p = problem.state.particles;
  arkode.initialise(p, 0.0);
  double t = 0.0;
  for (int k = 0; k < 5; ++k) t = arkode.step(p, t, 0.05);
  Particles<1> fresh = p;
  problem.rhs.evaluate(fresh);
  EXPECT_LT((fresh.density - p.density).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((fresh.acceleration - p.acceleration).cwiseAbs().maxCoeff(), 1e-8);
}

// A uniform gas moving at unit speed crosses the periodic box 1.3 times: the
// particles stay in the box, at x0 + t (mod 1), while ARKODE's own positions
// run on smoothly.
TEST_F(ArkodeStepping, PeriodicWrapOnlyInTheParticles) {
  const sph::Scene scene = sph::load_scene_text(
      "[problem]\ngenerator = \"uniform_box\"\nresolution = 16\n[integrator]\nname = \"arkode\"\n",
      "drift", "<test_arkode>");
  Problem<1> problem(scene);
  Particles<1>& p = problem.state.particles;
  p.velocity.setOnes();
  const sph::VecArray<1> start = p.position;
  auto& integrator = problem.solver.integrator();
  integrator.initialise(p, 0.0);
  const sph::ScalarArray density = p.density;  // the lattice's, translated unchanged
  double t = 0.0;
  while (t < 1.3) t = integrator.step(p, t, 1.3);
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    EXPECT_GE(p.position(0, i), 0.0);
    EXPECT_LT(p.position(0, i), 1.0);
    const double expected = std::fmod(start(0, i) + 1.3, 1.0);
    EXPECT_NEAR(p.position(0, i), expected, 1e-9) << "particle " << i;
  }
  EXPECT_LT((p.density - density).cwiseAbs().maxCoeff(), 1e-9);
}

// From a discontinuity ARKODE's own first-step estimate is ~1e-13, which the
// driver would take for a time-step collapse; the first step is tried at the
// CFL step instead and cut only as far as the error test needs.
TEST_F(ArkodeStepping, FirstStepFromABlastIsNotACollapse) {
  const sph::Scene scene = sph::load_scene_text(
      "[problem]\ngenerator = \"shock_tube\"\nresolution = 40\n"
      "left = [1.0, 0.0, 1000.0]\nright = [1.0, 0.0, 0.01]\n"
      "[integrator]\nname = \"arkode\"\n",
      "blast", "<test_arkode>");
  Problem<1> problem(scene);
  auto& integrator = problem.solver.integrator();
  Particles<1>& p = problem.state.particles;
  integrator.initialise(p, 0.0);
  const double cfl_step = sph::global_time_step(p, scene.time_steps);
  const double t = integrator.step(p, 0.0, 0.01);
  EXPECT_LE(t, cfl_step * (1 + 1e-12));
  EXPECT_GT(t, 1e-3 * cfl_step);
  EXPECT_GT(t, scene.dt_floor);
}

// A restart is ARKODE started afresh at the snapshot's time from its
// particles: it agrees with the uninterrupted run to the tolerance.
TEST_F(ArkodeStepping, RestartAtAnOutputTimeMatchesTheUninterruptedRun) {
  ArkodeSettings settings;
  settings.rtol = 1e-8;
  settings.atol = 1e-10;
  Problem<1> whole(wave_scene(1, 32));
  Arkode<1> a(whole.rhs, settings);
  const Particles<1> uninterrupted = integrate(whole, a, 0.1);

  Problem<1> first(wave_scene(1, 32));
  Arkode<1> b(first.rhs, settings);
  Particles<1> half = integrate(first, b, 0.05);

  Problem<1> second(wave_scene(1, 32));
  Arkode<1> c(second.rhs, settings);
  c.initialise(half, 0.05);
  double t = 0.05;
  while (t < 0.1) t = c.step(half, t, 0.1);
  EXPECT_EQ(t, 0.1);
  EXPECT_LT(velocity_error(half, uninterrupted), 1e-5);
  EXPECT_LT(counter(c.counters(), "steps"), counter(a.counters(), "steps"));
}

// The same through the driver: a run restarted from its snapshot at an output
// time ends where the uninterrupted run ends, and the summary carries
// ARKODE's counters.
TEST_F(ArkodeStepping, RestartFromASnapshotThroughTheDriver) {
  namespace fs = std::filesystem;
  const fs::path root =
      fs::temp_directory_path() / ("sph_test_arkode_restart_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const sph::Scene scene = wave_scene(
      1, 32,
      "[output]\nevery = 0.05\n[integrator]\nname = \"arkode\"\n[integrator.arkode]\nrtol = 1e-8\n"
      "atol = 1e-10\n");
  sph::RunOptions whole;
  whole.out_dir = root / "whole";
  whole.quiet = true;
  const sph::RunResult a = sph::run_scene(scene, whole);
  EXPECT_EQ(a.end_time, kWaveEnd);
  EXPECT_GT(counter(a.counters, "accuracy_limited_steps"), 0);

  sph::RunOptions restarted;
  restarted.out_dir = root / "restarted";
  restarted.quiet = true;
  restarted.restart = a.snapshots.at(2);  // t = 0.1 (0 is the initial state)
  const sph::RunResult b = sph::run_scene(scene, restarted);
  EXPECT_EQ(b.end_time, kWaveEnd);

  const auto end_a = sph::read_snapshot<1>(a.snapshots.back());
  const auto end_b = sph::read_snapshot<1>(b.snapshots.back());
  EXPECT_EQ(end_b.info.time, kWaveEnd);
  EXPECT_LT(velocity_error(end_a.particles, end_b.particles), 1e-5);
  fs::remove_all(root);
}

// ---------------------------------------------------------------------------
// Agreement with leapfrog.

// Leapfrog at a small fixed step is accurate to ~1e-6 of the amplitude here;
// ARKODE at rtol 1e-6 must agree with it to that order, and both must show
// the same SPH error against the exact linear wave.
template <int D>
void expect_agreement_with_leapfrog(int resolution, double t_end) {
  const sph::Scene scene = wave_scene(D, resolution);
  Problem<D> lf_problem(scene);
  sph::Leapfrog<D> leapfrog(lf_problem.rhs, scene.time_steps, 1e-4);
  const Particles<D> lf = integrate(lf_problem, leapfrog, t_end);

  Problem<D> ark_problem(scene);
  ArkodeSettings settings;
  settings.rtol = 1e-6;
  settings.atol = 1e-9;
  Arkode<D> arkode(ark_problem.rhs, settings);
  const Particles<D> ark = integrate(ark_problem, arkode, t_end);

  const double difference = velocity_error(ark, lf);
  std::printf("[ ARKODE   ] %dD: |v_arkode - v_leapfrog| / (c A) = %.3e\n", D, difference);
  EXPECT_LT(difference, 1e-4);
  EXPECT_LT((ark.density - lf.density).cwiseAbs().maxCoeff(), 1e-4 * kAmplitude);

  const auto lf_exact = sph::compare_with_exact<D>(scene, lf, lf_problem.state.domain, t_end);
  const auto ark_exact = sph::compare_with_exact<D>(scene, ark, ark_problem.state.domain, t_end);
  ASSERT_TRUE(lf_exact && ark_exact);
  for (std::size_t k = 0; k < lf_exact->metrics.size(); ++k) {
    const double a = ark_exact->metrics[k].value, b = lf_exact->metrics[k].value;
    EXPECT_NEAR(a, b, 0.01 * b) << ark_exact->metrics[k].name;
  }
}

TEST_F(ArkodeLeapfrog, AgreeOnASoundWave1D) {
  expect_agreement_with_leapfrog<1>(32, 0.1);
}
TEST_F(ArkodeLeapfrog, AgreeOnASoundWave2D) {
  expect_agreement_with_leapfrog<2>(16, 0.03);
}

// ---------------------------------------------------------------------------
// Failures.

TEST_F(ArkodeFailure, TooFewMaxStepsNamesArkTooMuchWork) {
  const sph::Scene scene =
      wave_scene(1, 32, "[integrator]\nname = \"arkode\"\n[integrator.arkode]\nmax_steps = 2\n");
  Problem<1> problem(scene);
  auto& integrator = problem.solver.integrator();
  Particles<1>& p = problem.state.particles;
  integrator.initialise(p, 0.0);
  double t = 0.0;
  try {
    while (t < 0.1) t = integrator.step(p, t, 0.1);
    FAIL() << "reached t = " << t << " in 2 steps";
  } catch (const sph::StateError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("ARK_TOO_MUCH_WORK"), std::string::npos) << what;
    EXPECT_NE(what.find("integrator.arkode.max_steps"), std::string::npos) << what;
  }
  // Two steps were taken, and the particles still hold the last good state.
  EXPECT_EQ(counter(integrator.counters(), "steps"), 2);
  Particles<1> fresh = p;
  problem.rhs.evaluate(fresh);
  EXPECT_LT((fresh.density - p.density).cwiseAbs().maxCoeff(), 1e-10);
}

// An exception in the right-hand side does not cross ARKODE's C code: it is
// rethrown from step() as it was thrown. Here one particle of an open tube
// leaves so fast that, at the first stage, it has no neighbours and no
// smoothing length can be found.
TEST_F(ArkodeFailure, RightHandSideExceptionIsRethrown) {
  sph::Domain<1> domain;
  domain.boundary[0] = sph::Boundary::open;
  const int n = 16;
  Particles<1> p(n);
  for (int i = 0; i < n; ++i) {
    p.position(0, i) = (i + 0.5) / n;
    p.mass[i] = 1.0 / n;
    p.internal_energy[i] = 1.0;
    p.id[i] = i;
    p.smoothing_length[i] = 1.2 / n;
  }
  p.velocity(0, n - 1) = 1e3;  // the last particle, away from the others
  sph::RightHandSide<1> rhs(domain, sph::Kernel::from_name("cubic_spline", 1),
                            sph::DensitySettings{}, sph::EquationOfState{}, sph::EffectSettings{});
  Arkode<1> arkode(rhs, ArkodeSettings{});
  arkode.initialise(p, 0.0);
  EXPECT_THROW(
      {
        double t = 0.0;
        while (t < 1.0) t = arkode.step(p, t, 1.0);
      },
      sph::DensityError);
  // The particles are left at the last good state, evaluated there.
  EXPECT_TRUE(domain.contains(p.position.col(n - 1))) << p.position(0, n - 1);
  Particles<1> fresh = p;
  rhs.evaluate(fresh);
  EXPECT_LT((fresh.density - p.density).cwiseAbs().maxCoeff(), 1e-10);
}

// ---------------------------------------------------------------------------
// Configuration.

TEST_F(ArkodeConfig, FactoryBuildsEveryMethodTheSchemaAccepts) {
  for (const sph::ArkodeMethod& method : sph::arkode_methods()) {
    const sph::Scene scene = wave_scene(
        1, 8,
        "[integrator]\nname = \"arkode\"\n[integrator.arkode]\nmethod = \"" + method.name + "\"\n");
    Problem<1> problem(scene);
    auto& integrator = problem.solver.integrator();
    EXPECT_NE(dynamic_cast<Arkode<1>*>(&integrator), nullptr) << method.name;
    Particles<1>& p = problem.state.particles;
    integrator.initialise(p, 0.0);
    const double t = integrator.step(p, 0.0, 0.01);
    EXPECT_GT(t, 0.0);
    EXPECT_LE(t, 0.01);
  }
}

void expect_config_error(const std::string& integrator_table, const std::string& key) {
  try {
    wave_scene(1, 8, "[integrator]\nname = \"arkode\"\n" + integrator_table);
    ADD_FAILURE() << "accepted " << integrator_table;
  } catch (const sph::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}

TEST_F(ArkodeConfig, BadValuesAreConfigErrorsNamingTheKey) {
  expect_config_error("[integrator.arkode]\nrtol = 0.0\n", "'integrator.arkode.rtol'");
  expect_config_error("[integrator.arkode]\nrtol = -1e-4\n", "'integrator.arkode.rtol'");
  expect_config_error("[integrator.arkode]\natol = -1e-8\n", "'integrator.arkode.atol'");
  expect_config_error("[integrator.arkode]\nmethod = \"runge_kutta_4\"\n",
                      "'integrator.arkode.method'");
  expect_config_error("[integrator.arkode]\nmax_steps = 0\n", "'integrator.arkode.max_steps'");
}

// ARKODE's keys were once integrator.method, rtol, atol and max_steps: a
// scene that still says so is told where they went.
TEST_F(ArkodeConfig, TheOldKeysNameTheirNewPlace) {
  for (const char* key :
       {"method = \"dormand_prince_5\"", "rtol = 1e-5", "atol = 1e-9", "max_steps = 10"}) {
    const std::string name = std::string(key).substr(0, std::string(key).find(' '));
    expect_config_error(std::string(key) + "\n", "'integrator.arkode." + name + "'");
  }
}

// The rule for effects covers integrators: ARKODE's table with leapfrog is
// an error, not silently ignored.
TEST_F(ArkodeConfig, ItsTableWithoutItIsAnError) {
  try {
    wave_scene(1, 8, "[integrator]\nname = \"leapfrog\"\n[integrator.arkode]\nrtol = 1e-6\n");
    ADD_FAILURE() << "accepted [integrator.arkode] with leapfrog";
  } catch (const sph::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("[integrator.arkode]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("integrator.name = \"leapfrog\""), std::string::npos)
        << e.what();
  }
}

TEST_F(ArkodeConfig, DirectSettingsAreChecked) {
  Problem<1> problem(wave_scene(1, 8));
  ArkodeSettings bad;
  bad.method = "runge_kutta_4";
  EXPECT_THROW(Arkode<1>(problem.rhs, bad), std::invalid_argument);
  bad = {};
  bad.rtol = 0.0;
  EXPECT_THROW(Arkode<1>(problem.rhs, bad), std::invalid_argument);
  Arkode<1> arkode(problem.rhs, ArkodeSettings{});
  EXPECT_THROW(arkode.step(problem.state.particles, 0.0, 0.1), std::logic_error);
}

}  // namespace
