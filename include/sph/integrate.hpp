// Time integration behind one interface: leapfrog kick–drift–kick (the
// default) and SUNDIALS ARKODE ERKStep (arkode.hpp). Both call the same
// RightHandSide; both take one step at a time toward a stop time that they
// never pass, so output times are hit exactly. Each is a registry entry
// (src/registry.cpp) whose factory reads its own [integrator.NAME] keys.
//
// One virtual call per step is the only indirection; the pair loops are below.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "sph/right_hand_side.hpp"

namespace sph {

// The step an integrator took: the time it reached and the signed step
// (which the effects advance their state over).
// With individual time steps only some particles finish a step: `finished`
// lists them and `particle_dt` holds each one's step (indexed by particle).
struct StepTaken {
  double time;
  double dt;
  bool stepped = true;  // false: t_stop was the current time, nothing moved
  const std::vector<std::int32_t>* finished = nullptr;  // null: every particle, over dt
  const ScalarArray* particle_dt = nullptr;
};

template <int D>
class Integrator {
 public:
  explicit Integrator(RightHandSide<D>& rhs) : rhs_(rhs) {}
  virtual ~Integrator() = default;
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;

  // Prepares to integrate from `time`: evaluates the right-hand side.
  virtual void initialise(Particles<D>& particles, double time) = 0;
  // Continues from a restart snapshot whose particles carry the derivatives
  // of the run that wrote it. By default the same as initialise().
  virtual void resume(Particles<D>& particles, double time) { initialise(particles, time); }
  // Takes one step, not past t_stop, and returns the new time. The duties
  // every integrator shares are done here, not left to each to remember:
  // the right-hand side wraps positions into the box at every evaluation,
  // and after the step the effects advance their own state over it.
  double step(Particles<D>& particles, double time, double t_stop) {
    const StepTaken taken = advance(particles, time, t_stop);
    if (taken.stepped) {
      if (taken.finished)
        rhs_.advance_effects(particles, *taken.finished, *taken.particle_dt);
      else
        rhs_.advance_effects(particles, taken.dt);
      after_effects_advanced();
    }
    return taken.time;
  }
  // Whether every particle's step has ended at the current time (its state
  // belongs to no step in progress): a distributed run moves particles
  // between ranks only then.
  virtual bool synchronised() const { return true; }
  // The step the integrator would take next (for progress and statistics).
  virtual double last_step() const = 0;
  // Named counters for the run summary (steps, right-hand-side evaluations...).
  virtual std::vector<std::pair<std::string, double>> counters() const = 0;
  // Its settings for the run summary: name and JSON value text.
  virtual std::vector<std::pair<std::string, std::string>> settings() const = 0;

 protected:
  // The integrator's own step: positions, velocities, internal energies and
  // their rates at the new time, evaluated there.
  virtual StepTaken advance(Particles<D>& particles, double time, double t_stop) = 0;
  // Called after the effects advanced (their state may enter the next
  // evaluation: an integrator that caches evaluations drops them here).
  virtual void after_effects_advanced() {}
  RightHandSide<D>& rhs_;
};

// Kick–drift–kick:
//   v½ = v + ½dt a,  u½ = u + ½dt du/dt
//   x' = x + dt v½
//   a', du'/dt at (x', v½ + ½dt a, u½ + ½dt du/dt)   (predicted v, u)
//   v' = v½ + ½dt a',  u' = u½ + ½dt du'/dt
// With a(x) only (isothermal, no dissipation) it is exactly time reversible.
// A positive fixed_dt replaces the adaptive step.
template <int D>
class Leapfrog final : public Integrator<D> {
 public:
  Leapfrog(RightHandSide<D>& rhs, TimeStepSettings settings, double fixed_dt = 0.0);
  void initialise(Particles<D>& particles, double time) override;
  // The stored accelerations and du/dt were evaluated at the predicted state
  // of the last step; re-evaluating at the final state would change them, so
  // a restart uses them as they are and continues bit for bit.
  void resume(Particles<D>&, double) override {}
  double last_step() const override { return last_dt_; }
  std::vector<std::pair<std::string, double>> counters() const override;
  std::vector<std::pair<std::string, std::string>> settings() const override;

 protected:
  StepTaken advance(Particles<D>& particles, double time, double t_stop) override;

 private:
  using Integrator<D>::rhs_;
  TimeStepSettings settings_;
  double fixed_dt_;
  double last_dt_ = 0.0;
  double min_dt_ = 0.0, max_dt_ = 0.0;
  std::int64_t steps_ = 0;
  VecArray<D> v_half_;
  ScalarArray u_half_;
};

}  // namespace sph
