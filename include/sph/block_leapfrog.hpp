// Individual time steps: kick-drift-kick leapfrog on power-of-two time bins
// (the block steps of SWIFT, Phantom and GADGET-2; Springel 2005, MNRAS
// 364, 1105, sec. 4), so that the cold gas stops paying for the hot blast.
//
// Each output interval [T0, T1] is one block of 2^K integer ticks (K =
// integrator.leapfrog.max_depth). A particle in bin k steps
// dt_k = (T1 - T0) / 2^k; it takes the shallowest bin whose step is within
// its own time-step criterion (timestep.hpp), deeper at once, shallower only
// where its current tick is a multiple of the longer step. Every step ends
// on the block's tick grid, so all particles meet at T1 and output times
// are hit exactly; a snapshot is a synchronised state and a restart from it
// continues bit for bit (the bins follow from its stored fields).
//
// One call of step() is one sub-step, to the next tick at which some
// particle's step ends:
//   - every particle drifts, x += v½ (t' - t), its velocity and u predicted
//     at t' from the kick of its own step: v = v½ + a (t' - t_mid);
//   - the active particles (their step ends at t') get density, gradients
//     and forces (RightHandSide::evaluate_active), the closing half kick,
//     a new bin and the opening half kick of their next step; the others keep
//     Omega and a from their last evaluation, with rho and h predicted from
//     it by the continuity equation, rho = rho_0 exp(-div v (t - t_0)),
//     h = h_0 exp(div v (t - t_0) / D) (as GADGET-2 drifts them), and their
//     pressure follows the predicted rho and u;
//   - the wake-up limiter (Saitoh & Makino 2009, ApJ 697, L99; Durier &
//     Dalla Vecchia 2012, MNRAS 419, 465): no particle's step is more than
//     4x any neighbour's. An active particle takes at least the bin of its
//     deepest neighbour less 2, and wakes a neighbour whose step is longer:
//     that step is cut to end at the next tick of the allowed bin, its
//     opening kick and its drift so far corrected to the shorter step (so the
//     neighbour follows exactly the leapfrog of the step it now takes).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "sph/integrate.hpp"

namespace sph {

struct BlockStepSettings {
  TimeStepSettings steps;
  int max_depth = 30;   // K: bins 0..K, the smallest step (T1 - T0) / 2^K
  bool limiter = true;  // the wake-up limiter (off only to show what it prevents)
};

template <int D>
class BlockLeapfrog final : public Integrator<D> {
 public:
  BlockLeapfrog(RightHandSide<D>& rhs, BlockStepSettings settings);
  void initialise(Particles<D>& particles, double time) override;
  // A snapshot is synchronised (every step ended at its time) and carries the
  // last evaluation's fields: only the neighbour rows are found again (a
  // snapshot without div v, from a run without a gradient pass, is
  // evaluated afresh).
  void resume(Particles<D>& particles, double time) override;
  // Only between blocks (the output times): inside one each particle has a
  // step of its own in progress.
  bool synchronised() const override { return !in_block_; }
  double last_step() const override { return last_dt_; }
  // steps (sub-steps), particle_updates (the active particles over all
  // sub-steps), rhs_evaluations, wake_ups, min_step, max_step, and
  // bin_K_particles: how many particles took a step of bin K last.
  std::vector<std::pair<std::string, double>> counters() const override;
  std::vector<std::pair<std::string, std::string>> settings() const override;

 protected:
  StepTaken advance(Particles<D>& particles, double time, double t_stop) override;

 private:
  using Integrator<D>::rhs_;
  std::int64_t ticks_of(int bin) const { return std::int64_t{1} << (settings_.max_depth - bin); }
  double time_of(std::int64_t tick) const;
  void start_block(Particles<D>& particles, double time, double t_stop);
  // New bins and opening kicks for the particles in `starting`, whose rows
  // in the right-hand side's neighbour list are `rows` (row k: starting[k]).
  void begin_steps(Particles<D>& particles, const std::vector<std::int32_t>& starting);
  int criterion_bin(const Particles<D>& particles, Eigen::Index i) const;

  BlockStepSettings settings_;
  double block_start_ = 0.0, block_end_ = 0.0, tick_ = 0.0;  // tick_: seconds per tick
  bool in_block_ = false;
  bool rows_for_all_ = false;  // the right-hand side's rows are every particle's
  std::int64_t now_ = 0;       // the current tick
  std::vector<int> bin_;
  std::vector<int> row_of_;  // the limiter's scratch: a starting particle's row, else -1
  std::vector<std::int64_t> begin_, end_;  // each particle's step, in ticks
  VecArray<D> v_half_;
  ScalarArray u_half_;
  ScalarArray rho_begin_, h_begin_;  // density and h of each particle's last evaluation
  std::vector<std::int32_t> active_;
  ScalarArray active_dt_;
  double last_dt_ = 0.0, min_dt_ = 0.0, max_dt_ = 0.0;
  std::int64_t steps_ = 0, wake_ups_ = 0;
};

}  // namespace sph
