// Kernel robustness: the pairing instability. At a high neighbour number
// (eta = 2, ~50 neighbours in 2D) the cubic spline's force between close
// neighbours vanishes (its gradient flattens inside q < 2/3), and a
// perturbed lattice collapses into pairs of particles; Wendland kernels,
// whose Fourier transform is positive, do not pair at any neighbour number
// (Dehnen & Aly 2012, MNRAS 425, 1068, section 3).
//
// The test evolves a jittered uniform periodic box (uniform_box, no
// dissipation) for three
// sound-crossing times with the right-hand side and leapfrog directly, and
// measures the smallest pair distance relative to the mean spacing. Paired
// particles sit much closer than a lattice's worst case; a stable kernel
// keeps the jittered lattice's spacing.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "sph/integrate.hpp"
#include "sph/problems.hpp"
#include "sph/scene.hpp"
#include "sph/solver.hpp"

namespace {

using namespace sph;

constexpr int kResolution = 24;

Scene box_scene(const std::string& kernel, double eta) {
  return load_scene_text(R"(
[problem]
generator = "uniform_box"
dimension = 2
resolution = )" + std::to_string(kResolution) +
                             R"(
jitter = 0.05
seed = 11
density = 1.0
pressure = 1.0
[kernel]
name = ")" + kernel + R"("
eta = )" + std::to_string(eta) +
                             R"(
[eos]
gamma = 1.6666666666666667
)",
                         "pairing_" + kernel, "<test>");
}

double min_pair_distance(const Particles<2>& p, const Domain<2>& domain) {
  double best = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < p.size(); ++i)
    for (Eigen::Index j = i + 1; j < p.size(); ++j)
      best = std::min(best, domain.separation(p.position.col(i), p.position.col(j)).norm());
  return best;
}

struct Pairing {
  double initial, final;  // smallest pair distance / mean spacing
  double energy_error;
  long steps;
};

Pairing evolve(const std::string& kernel, double eta) {
  const Scene s = box_scene(kernel, eta);
  InitialState<2> state = generate_initial_state<2>(s);
  Particles<2>& p = state.particles;
  Solver<2> solver(s, state.domain);  // the scene's leapfrog, as a run builds it
  RightHandSide<2>& rhs = solver.rhs();
  Integrator<2>& leapfrog = solver.integrator();
  const double spacing = 1.0 / kResolution;
  Pairing out;
  out.initial = min_pair_distance(p, state.domain) / spacing;
  leapfrog.initialise(p, 0.0);
  const Totals start = compute_totals(p, rhs.effects());
  const double sound_speed = std::sqrt(s.eos.gamma * 1.0 / 1.0);
  const double t_end = 3.0 / sound_speed;  // three crossings of the unit box
  double t = 0.0;
  out.steps = 0;
  while (t < t_end) {
    t = leapfrog.step(p, t, t_end);
    ++out.steps;
    rhs.check_state(p, t, out.steps);
  }
  out.final = min_pair_distance(p, state.domain) / spacing;
  out.energy_error =
      std::abs(compute_totals(p, rhs.effects()).total_energy() - start.total_energy()) /
      start.total_energy();
  return out;
}

TEST(StabilityPairing, CubicSplinePairsAtHighNeighbourNumberAndWendlandC4DoesNot) {
  const Pairing cubic = evolve("cubic_spline", 2.0);
  const Pairing wendland = evolve("wendland_c4", 2.0);
  // Control: the same box at the cubic spline's usual eta = 1.2 (~18
  // neighbours) does not pair, so the pairing is the neighbour number's.
  const Pairing control = evolve("cubic_spline", 1.2);
  for (const auto& [name, r] :
       {std::pair{"cubic_spline", cubic}, std::pair{"wendland_c4", wendland},
        std::pair{"cubic_spline_eta1.2", control}}) {
    std::cout << "[stability] pairing " << name << " (2D, res " << kResolution
              << "): min pair distance / spacing " << r.initial << " -> " << r.final << " after "
              << r.steps << " steps, energy error " << r.energy_error << "\n";
    RecordProperty(std::string(name) + ".min_pair_over_spacing_initial", std::to_string(r.initial));
    RecordProperty(std::string(name) + ".min_pair_over_spacing_final", std::to_string(r.final));
  }
  // The jittered lattice starts at >= 0.9 spacings (jitter 0.05 per axis).
  EXPECT_GT(cubic.initial, 0.85);
  EXPECT_LT(cubic.final, 0.3);     // paired
  EXPECT_GT(wendland.final, 0.6);  // still a (perturbed) lattice
  EXPECT_GT(control.final, 0.6);
}

}  // namespace
