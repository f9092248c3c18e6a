// Relaxed glasses, made by this code's own density and force passes: the
// particles of a periodic unit box start from a lattice shaken by up to half
// a spacing and move under their pressure forces alone (isothermal gas, no
// viscosity), with their velocities damped every step, until the density
// is uniform to a tolerance. The result has no preferred direction, as a
// lattice has, and its density scatter is far below a random start's.
//
// The relaxation always uses the Wendland C4 kernel, whatever kernel the
// scene runs with: Wendland kernels are free of the pairing instability at
// any neighbour number (Dehnen & Aly 2012), while the B-splines' gradient
// vanishes at r = 0, so close pairs feel almost no repulsion. Relaxed with
// the cubic spline at its 3D eta, a glass kept a pair 0.03 spacings apart;
// with Wendland C4 its closest pair is 0.88 spacings apart, and its density
// scatter, summed with the cubic spline, is 0.10% against 0.28%.
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "sph/problems.hpp"
#include "sph/right_hand_side.hpp"

namespace sph {

template <int D>
double density_scatter(const Particles<D>& p) {
  const double mean = p.density.mean();
  return std::sqrt((p.density.array() / mean - 1.0).square().mean());
}

template <int D>
Glass<D> relaxed_glass(int per_axis, std::uint64_t seed, const GlassSettings& settings) {
  if (per_axis < 2)
    throw std::invalid_argument("a glass needs at least 2 particles per axis, not " +
                                std::to_string(per_axis));
  const Kernel kernel = Kernel::from_name("wendland_c4", D);
  const double eta = Kernel::default_eta("wendland_c4", D);
  Domain<D> domain;  // the periodic unit box
  domain.lower.setZero();
  domain.upper.setOnes();
  const Eigen::Matrix<int, D, 1> counts = Eigen::Matrix<int, D, 1>::Constant(per_axis);
  Particles<D> p;
  const VecArray<D> start = regular_lattice<D>(domain.lower, domain.upper, counts);
  p.resize(start.cols());
  p.position = start;
  const double spacing = 1.0 / per_axis;
  const double n = static_cast<double>(p.size());
  p.mass.setConstant(1.0 / n);
  p.internal_energy.setOnes();
  p.smoothing_length.setConstant(eta * spacing);
  for (Eigen::Index i = 0; i < p.size(); ++i) p.id[i] = i;
  // Half a spacing each way: every particle stays in its own lattice cell,
  // so none starts on top of another, and no trace of the lattice survives.
  jitter_positions(p, domain, 0.5, spacing, static_cast<long>(seed));

  EquationOfState isothermal;
  isothermal.kind = EquationOfState::Kind::isothermal;
  isothermal.sound_speed = 1.0;
  DensitySettings density;
  density.eta = eta;
  RightHandSide<D> rhs(domain, kernel, density, isothermal, EffectSettings{});

  Glass<D> glass;
  rhs.evaluate(p);
  glass.initial_scatter = glass.scatter = density_scatter(p);
  glass.positions = p.position;
  // Damped dynamics: a step of `courant` sound crossings of the smallest h,
  // and the velocities cut by `damping` each step, so that the particles
  // slide into the density minima without oscillating about them. The
  // scatter falls to the kernel's own floor (set by its discretisation
  // error, not by the relaxation) and then wanders; the run stops when it
  // has stalled and keeps the most uniform state it passed through.
  p.velocity.setZero();
  std::vector<double> history{glass.scatter};
  for (int step = 1; step <= settings.max_steps; ++step) {
    const double dt = settings.courant * p.smoothing_length.minCoeff() / isothermal.sound_speed;
    p.velocity = (1.0 - settings.damping) * (p.velocity + dt * p.acceleration);
    p.position += dt * p.velocity;
    rhs.evaluate(p);  // wraps positions, then density and forces
    const double scatter = density_scatter(p);
    history.push_back(scatter);
    glass.steps = step;
    if (scatter < glass.scatter) {
      glass.scatter = scatter;
      glass.positions = p.position;
    }
    if (glass.scatter <= settings.tolerance) break;
    const int window = settings.stall_steps;
    if (step >= window && glass.scatter > (1.0 - settings.stall_fraction) * history[step - window])
      break;
  }
  return glass;
}

template <int D>
VecArray<D> glass_cell(Lattice lattice, long seed) {
  if (lattice != Lattice::glass || D == 1) return {};
  return relaxed_glass<D>(glass_tile(D), static_cast<std::uint64_t>(seed)).positions;
}

#define SPH_INSTANTIATE(D)                                                      \
  template Glass<D> relaxed_glass<D>(int, std::uint64_t, const GlassSettings&); \
  template VecArray<D> glass_cell<D>(Lattice, long);                            \
  template double density_scatter<D>(const Particles<D>&);
SPH_INSTANTIATE(1)
SPH_INSTANTIATE(2)
SPH_INSTANTIATE(3)
#undef SPH_INSTANTIATE

}  // namespace sph
