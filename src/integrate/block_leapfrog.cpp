#include "sph/block_leapfrog.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "sph/json.hpp"
#include "sph/parallel/communicator.hpp"

namespace sph {

namespace {

std::vector<std::int32_t> all_indices(Eigen::Index n) {
  std::vector<std::int32_t> all(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::int32_t>(i);
  return all;
}

}  // namespace

template <int D>
BlockLeapfrog<D>::BlockLeapfrog(RightHandSide<D>& rhs, BlockStepSettings settings)
    : Integrator<D>(rhs), settings_(settings) {
  rhs.require_velocity_divergence();
  if (settings_.max_depth < 1 || settings_.max_depth > 52)
    throw std::invalid_argument("individual time steps: max_depth must be within 1..52, not " +
                                std::to_string(settings_.max_depth));
}

template <int D>
double BlockLeapfrog<D>::time_of(std::int64_t tick) const {
  // The block's end exactly, whatever the rounding of start + ticks * tick.
  if (tick == ticks_of(0)) return block_end_;
  return block_start_ + static_cast<double>(tick) * tick_;
}

template <int D>
void BlockLeapfrog<D>::initialise(Particles<D>& p, double /*time*/) {
  rhs_.evaluate_active(p, all_indices(p.size()));
  rows_for_all_ = true;
  in_block_ = false;
}

template <int D>
void BlockLeapfrog<D>::resume(Particles<D>& p, double time) {
  // A snapshot of a run that had no gradient pass (global steps, no switch)
  // lacks the div v that predicts the inactive particles' density: evaluate.
  if (p.velocity_divergence.size() != p.size()) {
    initialise(p, time);
    return;
  }
  rhs_.find_active_neighbours(p, all_indices(p.size()));
  rows_for_all_ = true;
  in_block_ = false;
}

// The shallowest bin whose step is within the particle's criterion.
template <int D>
int BlockLeapfrog<D>::criterion_bin(const Particles<D>& p, Eigen::Index i) const {
  const double dt = particle_time_step(p, i, settings_.steps);
  const double length = block_end_ - block_start_;
  int bin = 0;
  while (bin <= settings_.max_depth && length / static_cast<double>(std::int64_t{1} << bin) > dt)
    ++bin;
  if (bin > settings_.max_depth) {
    std::ostringstream out;
    out.precision(10);
    out << "individual time steps: particle " << p.id[i] << " (index " << i << ") needs dt = " << dt
        << ", below the deepest bin " << settings_.max_depth << " of the interval [" << block_start_
        << ", " << block_end_ << "] (dt = " << length * std::ldexp(1.0, -settings_.max_depth)
        << "); raise integrator.leapfrog.max_depth or check the state";
    throw StateError(out.str());
  }
  return bin;
}

template <int D>
void BlockLeapfrog<D>::start_block(Particles<D>& p, double time, double t_stop) {
  const Eigen::Index n = p.size();
  block_start_ = time;
  block_end_ = t_stop;
  tick_ = (t_stop - time) * std::ldexp(1.0, -settings_.max_depth);
  now_ = 0;
  bin_.assign(n, 0);
  row_of_.assign(n, -1);
  begin_.assign(n, 0);
  end_.assign(n, 0);
  v_half_.resize(D, n);
  u_half_.resize(n);
  rho_begin_ = p.density;  // every particle was evaluated at the block's start
  h_begin_ = p.smoothing_length;
  p.time_bin.resize(n);
  const std::vector<std::int32_t> all = all_indices(n);
  // Each step ended at the block's end. A distributed run finds the rows on
  // every rank alike (the particles may have moved to other ranks since).
  if (!rows_for_all_ || rhs_.distribution()) rhs_.find_active_neighbours(p, all);
  in_block_ = true;
  begin_steps(p, all);
}

template <int D>
void BlockLeapfrog<D>::begin_steps(Particles<D>& p, const std::vector<std::int32_t>& starting) {
  const NeighbourList& rows = rhs_.neighbours();
  // On several ranks a row's entries are rows of the rank's local copy:
  // neighbours of other ranks have their bins sent (values_of_rows) and
  // their wake-ups applied by their owners (send_to_owners).
  Distribution<D>* spread = rhs_.distribution();
  const Eigen::Index count = static_cast<Eigen::Index>(starting.size());
  // 1. Each starting particle's own bin, deep enough to be synchronised now.
  std::vector<int> bin(count);
  std::string failed;
  try {
    for (Eigen::Index k = 0; k < count; ++k) {
      const Eigen::Index i = starting[k];
      int b = criterion_bin(p, i);
      while (now_ % ticks_of(b) != 0) ++b;
      bin[k] = b;
    }
  } catch (const StateError& e) {
    if (!spread) throw;
    failed = e.what();
  }
  if (spread) spread->communicator().agree(failed);
  if (settings_.limiter) {
    // 2. At most 4x its neighbours' steps: at least the deepest neighbour's
    //    bin less 2, iterated over the starting set until it settles (a
    //    Jacobi sweep: the result does not depend on the order).
    // row_of_: each starting particle's row, -1 for the rest (set and reset
    // here, so a sub-step's cost follows the starting count, not N).
    for (Eigen::Index k = 0; k < count; ++k) row_of_[starting[k]] = static_cast<int>(k);
    for (bool changed = true; changed;) {
      changed = false;
      std::vector<double> row_bin;  // spread: every local row's current bin
      if (spread) {
        std::vector<double> mine(static_cast<std::size_t>(p.size()));
        for (Eigen::Index i = 0; i < p.size(); ++i)
          mine[i] = row_of_[i] >= 0 ? bin[row_of_[i]] : bin_[i];
        row_bin = spread->values_of_rows(mine);
      }
      std::vector<int> next = bin;
      for (Eigen::Index k = 0; k < count; ++k)
        for (std::int64_t s = rows.offset[k]; s < rows.offset[k + 1]; ++s) {
          const std::int32_t j = rows.index[s];
          const int bj =
              spread ? static_cast<int>(row_bin[j]) : (row_of_[j] >= 0 ? bin[row_of_[j]] : bin_[j]);
          if (bj - 2 > next[k]) {
            next[k] = std::min(bj - 2, settings_.max_depth);
            changed = true;
          }
        }
      bin = std::move(next);
      if (spread) changed = spread->communicator().max(changed ? 1.0 : 0.0) > 0.0;
    }
    for (Eigen::Index k = 0; k < count; ++k) row_of_[starting[k]] = -1;
  }
  // 3. The new steps and their opening half kicks.
  for (Eigen::Index k = 0; k < count; ++k) {
    const Eigen::Index i = starting[k];
    bin_[i] = bin[k];
    begin_[i] = now_;
    end_[i] = now_ + ticks_of(bin[k]);
    const double half = 0.5 * static_cast<double>(end_[i] - begin_[i]) * tick_;
    v_half_.col(i) = p.velocity.col(i) + half * p.acceleration.col(i);
    u_half_[i] = p.internal_energy[i] + half * p.du_dt[i];
  }
  if (!settings_.limiter) return;
  // 4. Wake up sleeping neighbours whose steps are now more than 4x longer.
  auto wake = [&](Eigen::Index j, int allowed) {
    if (begin_[j] == now_ || bin_[j] >= allowed) return;  // starting now, or short enough
    const std::int64_t ticks = ticks_of(allowed);
    const std::int64_t end = (now_ / ticks + 1) * ticks;  // the next tick of the allowed bin
    if (end >= end_[j]) return;
    // The opening kick as if the step had been [begin, end] from the
    // start, and the drift so far with that kick.
    const double correction = 0.5 * static_cast<double>(end - end_[j]) * tick_;
    const double drifted = static_cast<double>(now_ - begin_[j]) * tick_;
    const Vec<D> dv = correction * p.acceleration.col(j);
    v_half_.col(j) += dv;
    u_half_[j] += correction * p.du_dt[j];
    p.position.col(j) += drifted * dv;
    end_[j] = end;
    bin_[j] = allowed;
    ++wake_ups_;
  };
  if (!spread) {
    for (Eigen::Index k = 0; k < count; ++k)
      for (std::int64_t s = rows.offset[k]; s < rows.offset[k + 1]; ++s)
        wake(rows.index[s], bin_[starting[k]] - 2);
    return;
  }
  // Spread: a neighbour is woken by its owner, by every waker in the order
  // of the wakers' IDs, as one process takes them (increasing index).
  const std::vector<std::int32_t>& owned_of = spread->owned_of_rows();
  std::vector<std::array<double, 3>> mine, theirs;  // {particle or row, waker ID, allowed}
  for (Eigen::Index k = 0; k < count; ++k) {
    const double waker = static_cast<double>(p.id[starting[k]]);
    const double allowed = bin_[starting[k]] - 2;
    for (std::int64_t s = rows.offset[k]; s < rows.offset[k + 1]; ++s) {
      const std::int32_t row = rows.index[s];
      if (owned_of[row] >= 0)
        mine.push_back({static_cast<double>(owned_of[row]), waker, allowed});
      else
        theirs.push_back({static_cast<double>(row), waker, allowed});
    }
  }
  const std::vector<std::array<double, 3>> received = spread->send_to_owners(theirs);
  mine.insert(mine.end(), received.begin(), received.end());
  std::sort(mine.begin(), mine.end());
  for (const auto& [j, waker, allowed] : mine)
    wake(static_cast<Eigen::Index>(j), static_cast<int>(allowed));
}

template <int D>
StepTaken BlockLeapfrog<D>::advance(Particles<D>& p, double time, double t_stop) {
  if (t_stop == time) return {time, 0.0, false};
  if (!(t_stop > time))
    throw std::invalid_argument("individual time steps integrate forward in time only");
  if (!in_block_ || t_stop != block_end_) start_block(p, time, t_stop);
  const Eigen::Index n = p.size();
  std::int64_t next = std::numeric_limits<std::int64_t>::max();
  for (Eigen::Index i = 0; i < n; ++i) next = std::min(next, end_[i]);
  // Ticks are below 2^53: exact as doubles.
  if (rhs_.distribution())
    next = static_cast<std::int64_t>(rhs_.global_min(static_cast<double>(next)));
  const double t_now = time_of(now_), t_next = time_of(next);
  const double dt = t_next - t_now;
  // Drift every particle; predict v and u at t_next from its own step.
  p.position += v_half_ * dt;
  for (Eigen::Index i = 0; i < n; ++i) {
    // t_next - t_mid in ticks (times 2, exact): (2 next - begin - end) / 2.
    const double since_mid = 0.5 * static_cast<double>(2 * next - begin_[i] - end_[i]) * tick_;
    p.velocity.col(i) = v_half_.col(i) + since_mid * p.acceleration.col(i);
    p.internal_energy[i] = u_half_[i] + since_mid * p.du_dt[i];
    if (end_[i] != next) {
      // Not active: its density and h follow its last div v.
      const double since_evaluation = static_cast<double>(next - begin_[i]) * tick_;
      const double compression = -p.velocity_divergence[i] * since_evaluation;
      p.density[i] = rho_begin_[i] * std::exp(compression);
      p.smoothing_length[i] = h_begin_[i] * std::exp(-compression / D);
    }
  }
  now_ = next;
  active_.clear();
  for (Eigen::Index i = 0; i < n; ++i)
    if (end_[i] == now_) active_.push_back(static_cast<std::int32_t>(i));
  rhs_.evaluate_active(p, active_);
  rows_for_all_ = static_cast<Eigen::Index>(active_.size()) == n;
  active_dt_.resize(n);
  for (const std::int32_t i : active_) {
    const double step = static_cast<double>(end_[i] - begin_[i]) * tick_;
    const double half = 0.5 * step;
    p.velocity.col(i) = v_half_.col(i) + half * p.acceleration.col(i);
    p.internal_energy[i] = u_half_[i] + half * p.du_dt[i];
    active_dt_[i] = step;
    p.time_bin[i] = bin_[i];
    rho_begin_[i] = p.density[i];
    h_begin_[i] = p.smoothing_length[i];
  }
  const bool block_done = now_ == ticks_of(0);
  if (block_done)
    in_block_ = false;  // the next call starts the next block, from this synchronised state
  else
    begin_steps(p, active_);
  last_dt_ = dt;
  min_dt_ = steps_ == 0 ? dt : std::min(min_dt_, dt);
  max_dt_ = std::max(max_dt_, dt);
  ++steps_;
  StepTaken taken{block_done ? t_stop : t_next, dt};
  taken.finished = &active_;
  taken.particle_dt = &active_dt_;
  return taken;
}

template <int D>
std::vector<std::pair<std::string, double>> BlockLeapfrog<D>::counters() const {
  std::vector<std::pair<std::string, double>> out{
      {"steps", static_cast<double>(steps_)},
      {"particle_updates", static_cast<double>(rhs_.particle_updates())},
      {"rhs_evaluations", static_cast<double>(rhs_.evaluations())},
      {"wake_ups", static_cast<double>(wake_ups_)},
      {"min_step", min_dt_},
      {"max_step", max_dt_}};
  int deepest = -1;
  for (const int b : bin_) deepest = std::max(deepest, b);
  std::vector<double> histogram(static_cast<std::size_t>(deepest + 1), 0.0);
  for (const int b : bin_) histogram[b] += 1.0;
  for (int b = 0; b <= deepest; ++b)
    out.emplace_back("bin_" + std::to_string(b) + "_particles", histogram[b]);
  return out;
}

template <int D>
std::vector<std::pair<std::string, std::string>> BlockLeapfrog<D>::settings() const {
  return {{"time_steps", json_string("individual")},
          {"max_depth", json_number(settings_.max_depth)},
          {"limiter", settings_.limiter ? "true" : "false"},
          {"cfl", json_number(settings_.steps.cfl)},
          {"force_factor", json_number(settings_.steps.force_factor)}};
}

template class BlockLeapfrog<1>;
template class BlockLeapfrog<2>;
template class BlockLeapfrog<3>;

}  // namespace sph
