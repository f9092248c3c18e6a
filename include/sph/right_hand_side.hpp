// The right-hand side of the equations of motion, the one object both
// integrators call: given positions, velocities and internal energies, it
// wraps positions into the box, recomputes neighbours, density and h,
// pressure, and then accelerations and du/dt with the enabled effects.
// Physics never sees the time step here; the integrators own it (PySPH's
// rule), and after each step the integrator base class lets the effects
// advance their own state (Integrator::step).
//
// It holds its workspace (cell list, neighbour list, effect scratch arrays),
// so one evaluation allocates nothing once the sizes have settled. It holds
// no global state: a future domain owns one.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <stdexcept>

#include "sph/density.hpp"
#include "sph/domain.hpp"
#include "sph/effects.hpp"
#include "sph/eos.hpp"
#include "sph/kernel.hpp"
#include "sph/neighbours.hpp"
#include "sph/particles.hpp"
#include "sph/timestep.hpp"

namespace sph {

// A non-physical state (NaN, ρ <= 0, u < 0): names the particle.
class StateError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

template <int D>
class RightHandSide;

// What a distributed run does between the passes of an evaluation: it
// refreshes its copies of the neighbouring ranks' particles with what their
// owners have just computed (parallel/decomposition.hpp).
template <int D>
struct PassHooks {
  // After the density pass, before the pressures and the pair lists.
  std::function<void(Particles<D>&, const DensityStatistics&, const NeighbourList& gathered)>
      after_density;
  // After the gradient sums, before the Cullen & Dehnen limiter. Not called
  // when no gradient pass runs (∇²u alone is summed in the force pass).
  std::function<void(Particles<D>&)> after_gradient_sums;
  // Every particle with a row is active (a global step): the pair rows are
  // built as evaluate() builds them (symmetric_rows_with_halo), not as a
  // sub-step's.
  bool global_step = false;
  // With global_step: the other particles' entries of the pair rows, (i, j)
  // with r_ij >= H h_i from j's gather row on its owner (after_density fills it).
  const std::vector<std::pair<std::int32_t, std::int32_t>>* halo_entries = nullptr;
};

class Communicator;

// A run spread over ranks: evaluate(), evaluate_active() and
// find_active_neighbours() hand it the rank's own particles. The neighbour
// rows are then of its local copy (owned and halo particles in ID order):
// owned_of_rows() tells which are this rank's.
template <int D>
class Distribution {
 public:
  virtual ~Distribution() = default;
  virtual void evaluate(RightHandSide<D>& rhs, Particles<D>& owned) = 0;
  virtual void evaluate_active(RightHandSide<D>& rhs, Particles<D>& owned,
                               const std::vector<std::int32_t>& active) = 0;
  virtual void find_neighbours(RightHandSide<D>& rhs, Particles<D>& owned,
                               const std::vector<std::int32_t>& rows) = 0;
  virtual double global_min(double x) const = 0;
  virtual const Communicator& communicator() const = 0;
  // Per row of the local copy: the owned particle's index, or -1.
  virtual const std::vector<std::int32_t>& owned_of_rows() const = 0;
  // Per row of the local copy: `owned_values` of the particle, from its
  // owner for the halo rows. Collective.
  virtual std::vector<double> values_of_rows(const std::vector<double>& owned_values) = 0;
  // Each request {row, a, b} about a halo row reaches the row's owner, which
  // gets {its owned index, a, b} (in the order of the senders' ranks, then
  // as sent). Collective.
  virtual std::vector<std::array<double, 3>> send_to_owners(
      const std::vector<std::array<double, 3>>& requests) = 0;
};

template <int D>
class RightHandSide {
 public:
  RightHandSide(Domain<D> domain, Kernel kernel, DensitySettings density, EquationOfState eos,
                const EffectSettings& effects);

  // Wraps positions on periodic axes, then fills smoothing_length (starting
  // from the current values), density, omega, pressure, sound_speed,
  // acceleration, du_dt, signal_velocity.
  void evaluate(Particles<D>& particles);

  // The same for the active particles of a sub-step of individual time
  // steps (`active`: increasing indices). Every particle is wrapped and its
  // pressure and sound speed follow its (predicted) u; the others keep h,
  // rho, Omega, acceleration, du/dt and signal velocity. neighbours() then
  // holds one row per active particle.
  // `hooks` (a distributed run) are called between the passes.
  void evaluate_active(Particles<D>& particles, const std::vector<std::int32_t>& active,
                       const PassHooks<D>* hooks = nullptr);
  // From now on evaluate() hands the particles to `distribution` (which
  // calls evaluate_active on its own particles and their neighbours').
  void distribute(Distribution<D>* distribution) { distribution_ = distribution; }
  // The minimum over every rank (of a time step).
  double global_min(double x) const { return distribution_ ? distribution_->global_min(x) : x; }
  // The particles are no longer those of the last evaluation (a distributed
  // run's halo changed): the kept candidate lists are dropped.
  void forget_kept_lists() { gather_cache_.ready = false; }
  // Asks the gradient pass for div v in every evaluation (individual time
  // steps predict the density of the particles that are not active from it).
  void require_velocity_divergence() { gradients_.velocity_gradients = true; }
  // The neighbour rows of `active` at the particles' current positions and
  // h, without evaluating (a restart's first limiter pass).
  void find_active_neighbours(Particles<D>& particles, const std::vector<std::int32_t>& active);
  // The same on this process's particles alone (a distributed run's local copy).
  void find_local_neighbours(const Particles<D>& particles,
                             const std::vector<std::int32_t>& active);
  Distribution<D>* distribution() const { return distribution_; }

  // Lets every enabled effect advance its own state (the viscosity and
  // conductivity switches) over a step of length dt just taken; the state at
  // the end of the step has just been evaluated. dt < 0 integrates backwards.
  void advance_effects(Particles<D>& particles, double dt);
  // The same for the particles of `active` only, each over its own step dt[i].
  void advance_effects(Particles<D>& particles, const std::vector<std::int32_t>& active,
                       const ScalarArray& dt);

  // Throws StateError naming the first bad particle.
  void check_state(const Particles<D>& particles, double time, std::int64_t step) const;

  const Domain<D>& domain() const { return domain_; }
  const Kernel& kernel() const { return kernel_; }
  const EquationOfState& eos() const { return eos_; }
  const EffectSet<D>& effects() const { return effects_; }
  const NeighbourList& neighbours() const { return neighbours_; }
  const DensityStatistics& last_density_statistics() const { return density_stats_; }
  std::int64_t evaluations() const { return evaluations_; }
  // Particles evaluated, over all evaluations (N per global step).
  std::int64_t particle_updates() const { return particle_updates_; }
  std::int64_t pair_interactions() const { return pair_interactions_; }
  // Over all evaluations: h iterations and density-loop kernel evaluations.
  std::int64_t density_iterations() const { return density_iterations_; }
  std::int64_t density_kernel_evaluations() const { return density_kernel_evaluations_; }
  // The density pass's kept candidate lists (GatherCache counters).
  const GatherCache<D>& gather_cache() const { return gather_cache_; }

 private:
  Domain<D> domain_;
  Kernel kernel_;
  DensitySettings density_settings_;
  EquationOfState eos_;
  EffectSet<D> effects_;
  GradientRequest gradients_;  // what the enabled effects need, fixed per run
  double signal_beta_ = 2.0;   // the viscosity's β, or 2 without viscosity
  CellList<D> cells_;
  NeighbourList gathered_;       // r < H h_i, from the density pass
  GatherCache<D> gather_cache_;  // candidate lists kept between passes (density.list_skin)
  NeighbourList neighbours_;     // r < H max(h_i, h_j), for every pair loop
  ScalarArray pressure_weight_, pressure_h_term_;  // pressure-energy SPH's B_i and G_i
  DensityStatistics density_stats_;
  Distribution<D>* distribution_ = nullptr;
  std::int64_t evaluations_ = 0;
  std::int64_t particle_updates_ = 0;
  std::int64_t pair_interactions_ = 0;
  std::int64_t density_iterations_ = 0;
  std::int64_t density_kernel_evaluations_ = 0;
};

// Conserved totals of a state, for statistics and tests; `potential` is the
// sum of the enabled effects' potential energies.
struct Totals {
  double mass = 0, kinetic = 0, thermal = 0, potential = 0;
  std::array<double, 3> momentum{0, 0, 0};
  double total_energy() const { return kinetic + thermal + potential; }
};

template <int D>
Totals compute_totals(const Particles<D>& particles, const EffectSet<D>& effects);

}  // namespace sph
