// Leapfrog KDK: exact time reversibility without dissipation, second order
// in time, and output times hit exactly.
#include <gtest/gtest.h>

#include <cmath>

#include "sph/integrate.hpp"
#include "sph/problems.hpp"
#include "sph/scene.hpp"
#include "sph/simulation.hpp"
#include "sph/snapshot.hpp"

namespace {

using namespace sph;

Scene sound_wave(const std::string& eos, double amplitude = 1e-2) {
  return load_scene_text(R"(
[problem]
generator = "sound_wave"
dimension = 1
resolution = 64
amplitude = )" + std::to_string(amplitude) +
                             R"(
[eos]
name = ")" + eos + R"("
gamma = 1.4
)",
                         "wave", "<test>");
}

template <int D>
RightHandSide<D> make_rhs(const Scene& s, const Domain<D>& domain, double h_tolerance = 1e-12) {
  return RightHandSide<D>(domain, s.kernel, DensitySettings{s.eta, h_tolerance, 100}, s.eos,
                          s.effects);
}

// Forward n steps, reverse the velocities, n steps again: the start comes
// back. With the isothermal gas the force depends on positions only, so KDK
// is exactly reversible and only round-off remains.
TEST(LeapfrogReversibility, IsothermalWaveReturnsToItsStart) {
  const Scene s = sound_wave("isothermal", 0.05);
  InitialState<1> state = generate_initial_state<1>(s);
  auto rhs = make_rhs<1>(s, state.domain, 1e-15);
  Particles<1>& p = state.particles;
  const VecArray<1> x0 = p.position;
  const VecArray<1> v0 = p.velocity;
  Leapfrog<1> forward(rhs, TimeStepSettings{}, 1e-3);
  forward.initialise(p, 0.0);
  double t = 0.0;
  for (int k = 0; k < 200; ++k) t = forward.step(p, t, 1.0);
  const double moved = (p.position - x0).cwiseAbs().maxCoeff();
  EXPECT_GT(moved, 1e-4);  // the wave really moved the particles
  p.velocity = -p.velocity;
  p.du_dt = -p.du_dt;
  for (int k = 0; k < 200; ++k) t = forward.step(p, t, 1.0);
  Eigen::ArrayXd dx = (p.position - x0).array().transpose();
  for (Eigen::Index i = 0; i < dx.size(); ++i) dx[i] -= std::round(dx[i]);  // periodic
  EXPECT_LT(dx.abs().maxCoeff(), 1e-13);
  // Round-off accumulated over 400 steps (of sums of ~60 terms each).
  EXPECT_LT((p.velocity + v0).cwiseAbs().maxCoeff(), 1e-11 * v0.cwiseAbs().maxCoeff());
}

// With an adiabatic gas, du/dt depends on velocity and the predicted
// velocity breaks exact reversibility; what must remain is a second-order
// error. Halving dt quarters the return error.
TEST(LeapfrogReversibility, AdiabaticReturnErrorIsSecondOrder) {
  const Scene s = sound_wave("ideal_gas", 0.05);
  double errors[2];
  for (int level = 0; level < 2; ++level) {
    InitialState<1> state = generate_initial_state<1>(s);
    auto rhs = make_rhs<1>(s, state.domain);
    Particles<1>& p = state.particles;
    const ScalarArray u0 = p.internal_energy;
    const double dt = 2e-3 / (1 << level);
    const int steps = 100 << level;
    Leapfrog<1> lf(rhs, TimeStepSettings{}, dt);
    lf.initialise(p, 0.0);
    double t = 0.0;
    for (int k = 0; k < steps; ++k) t = lf.step(p, t, 10.0);
    p.velocity = -p.velocity;
    p.du_dt = -p.du_dt;
    for (int k = 0; k < steps; ++k) t = lf.step(p, t, 10.0);
    errors[level] = (p.internal_energy - u0).cwiseAbs().maxCoeff();
  }
  const double order = std::log2(errors[0] / errors[1]);
  std::cout << "[leapfrog] adiabatic return error " << errors[0] << " -> " << errors[1]
            << ", order " << order << "\n";
  EXPECT_GT(order, 1.8);
}

// Second order in time: the error against a run with dt/16 falls by four
// when dt halves.
TEST(LeapfrogOrder, SecondOrderInTime) {
  const Scene s = sound_wave("ideal_gas", 1e-2);
  auto run_to = [&](double dt) {
    InitialState<1> state = generate_initial_state<1>(s);
    auto rhs = make_rhs<1>(s, state.domain);
    Leapfrog<1> lf(rhs, TimeStepSettings{}, dt);
    lf.initialise(state.particles, 0.0);
    double t = 0.0;
    while (t < 0.2) t = lf.step(state.particles, t, 0.2);
    return VecArray<1>(state.particles.velocity);
  };
  const VecArray<1> reference = run_to(2.5e-4 / 16);
  const double e1 = (run_to(2.5e-3) - reference).cwiseAbs().maxCoeff();
  const double e2 = (run_to(1.25e-3) - reference).cwiseAbs().maxCoeff();
  const double order = std::log2(e1 / e2);
  std::cout << "[leapfrog] velocity error " << e1 << " -> " << e2 << ", order " << order << "\n";
  EXPECT_GT(order, 1.8);
  EXPECT_LT(order, 2.3);
}

TEST(LeapfrogOutput, SnapshotsLandExactlyOnOutputTimes) {
  const Scene s = load_scene_text(R"(
[problem]
generator = "sound_wave"
resolution = 32
[time]
end = 0.05
[output]
times = [0.0123, 0.031, 0.05]
)",
                                  "times", "<test>");
  RunOptions options;
  options.out_dir = std::filesystem::temp_directory_path() / "sph_test_output_times";
  options.overwrite = true;
  options.quiet = true;
  std::filesystem::remove_all(options.out_dir);
  const RunResult r = run_scene(s, options);
  ASSERT_EQ(r.snapshots.size(), 4u);
  const double expected[4] = {0.0, 0.0123, 0.031, 0.05};
  for (int k = 0; k < 4; ++k)
    EXPECT_EQ(read_snapshot<1>(r.snapshots[k]).info.time, expected[k]) << "snapshot " << k;
  std::filesystem::remove_all(options.out_dir);
}

}  // namespace
