// Time integration by SUNDIALS ARKODE ERKStep (explicit embedded Runge–Kutta
// with error control; Reynolds et al. 2023, ACM TOMS 49(2), 19), behind the
// Integrator interface. This module owns the ARKODE objects and the mapping
// between ARKODE's state vector and the particles; the physics is the same
// RightHandSide that leapfrog calls.
//
// State vector: one serial N_Vector y = [positions (D·N), velocities (D·N),
// internal energies (N)], particle-major within each block (the memory order
// of the Eigen D×N arrays), so y' = [v, a, du/dt]. Positions in y are never
// wrapped: wrapping would make y jump, which ARKODE's error estimate and
// interpolation cannot see. Periodic axes are wrapped only where positions are
// copied into the particles (for each evaluation and after each step).
//
// Tolerances (ERKStepSVtolerances): component i is accepted when its local
// error is below rtol·|y_i| + atol·s_i. integrator.arkode.atol is dimensionless; the
// scale s_i is fixed at initialise() from the starting state:
//   positions:        the mean particle spacing (box volume / N)^(1/D)
//   velocities:       max over particles of max(|v|, c_s)
//   internal energy:  the mean u
// (a scale that is zero or not finite is replaced by 1). The rtol·|y_i| term
// of a position grows with the distance from the coordinate origin, and with
// the distance a particle has travelled across periodic boxes.
//
// Step limits: ARKODE's stability hook (ERKStepSetStabilityFn) returns
// global_time_step (timestep.hpp: the integrator.cfl Courant and force criteria) at
// the state ARKODE proposes to step from, so a loose tolerance cannot step
// past the CFL limit. The first step, which ARKODE chooses before it calls the
// hook, is tried at the CFL step of the initial state and cut by the error
// test if the tolerance needs less. A fixed step
// (ArkodeSettings::fixed_dt > 0) replaces both the error control and the CFL
// limit, for convergence studies.
//
// Each call of step() takes one ARKODE step (ARK_ONE_STEP) toward a stop time
// (ERKStepSetStopTime), so output times are hit exactly. Because each call
// takes only one step, ARKODE's own per-call step limit never trips; the
// integrator counts steps per output interval itself and stops with
// ARK_TOO_MUCH_WORK after integrator.arkode.max_steps, as ARKODE would in normal mode.
//
// Between steps the state lives in y; the particles hold a copy, evaluated
// there, so their derived fields (density, pressure, ...) match the returned
// state. A changed particle state takes effect only through initialise(),
// which also starts a restart at the snapshot's time (resume() is
// initialise()): ARKODE's step-size history is not stored, so a restarted run
// agrees with an uninterrupted one to the tolerance, not bit for bit.
//
// Per-particle state outside y (the time-dependent viscosity α_i) is advanced
// by the effects after each step (Integrator::step), as with leapfrog:
// first-order operator splitting of that equation.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "sph/integrate.hpp"

namespace sph {

struct ArkodeSettings {
  std::string method = "bogacki_shampine_3";  // an arkode_methods() name
  double rtol = 1e-4;
  double atol = 1e-8;       // dimensionless: scaled per component, see above
  long max_steps = 100000;  // per output interval (per distinct t_stop)
  TimeStepSettings steps;   // the CFL and force bounds of the stability hook
  double fixed_dt = 0.0;    // > 0: fixed step, no error control, no CFL bound
};

// The explicit Butcher tables a scene may name (integrator.arkode.method), with
// ARKODE's name for each and its order of accuracy.
struct ArkodeMethod {
  std::string name;         // "bogacki_shampine_3"
  std::string arkode_name;  // "ARKODE_BOGACKI_SHAMPINE_4_2_3"
  int order;
};
const std::vector<ArkodeMethod>& arkode_methods();
// Throws std::invalid_argument listing the known names.
const ArkodeMethod& find_arkode_method(const std::string& name);

template <int D>
class Arkode final : public Integrator<D> {
 public:
  // Throws std::invalid_argument for an unknown method or a non-positive
  // rtol, a negative atol or max_steps < 1.
  Arkode(RightHandSide<D>& rhs, ArkodeSettings settings);
  ~Arkode() override;
  Arkode(const Arkode&) = delete;
  Arkode& operator=(const Arkode&) = delete;

  // (Re)creates the ARKODE integrator at `time` from the particle state;
  // resets the counters.
  void initialise(Particles<D>& particles, double time) override;
  double last_step() const override { return last_dt_; }
  // steps, step_attempts, rhs_evaluations (ARKODE's count of f calls),
  // sph_evaluations (RightHandSide evaluations actually made: a call at a
  // state evaluated just before is answered from the particles),
  // error_test_failures, accuracy_limited_steps, stability_limited_steps
  // (ARKODE's adaptivity counts: which bound set the proposed step),
  // min_step, max_step.
  std::vector<std::pair<std::string, double>> counters() const override;
  std::vector<std::pair<std::string, std::string>> settings() const override;

 protected:
  // One ARKODE step toward t_stop. `time` must be the time initialise() was
  // given or the last step returned, and the first call fixes the direction
  // of integration (std::invalid_argument otherwise). A failure throws
  // StateError naming ARKODE's flag (e.g. ARK_TOO_MUCH_WORK) and what to try;
  // an exception thrown by the right-hand side is rethrown as it was. Either
  // way the particles are left at the last good state.
  StepTaken advance(Particles<D>& particles, double time, double t_stop) override;
  void after_effects_advanced() override;

 private:
  struct Solver;  // the SUNDIALS objects and the callbacks' state

  [[noreturn]] void fail(int flag, double time) const;

  using Integrator<D>::rhs_;
  ArkodeSettings settings_;
  std::unique_ptr<Solver> solver_;
  double last_dt_ = 0.0;
  double min_dt_ = 0.0, max_dt_ = 0.0;
  long steps_ = 0;
};

}  // namespace sph
