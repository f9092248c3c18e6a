#include <cmath>
#include <limits>

#include "sph/block_leapfrog.hpp"
#include "sph/integrate.hpp"
#include "sph/json.hpp"
#include "sph/registry.hpp"
#include "sph/scene.hpp"

namespace sph {

template <int D>
Leapfrog<D>::Leapfrog(RightHandSide<D>& rhs, TimeStepSettings settings, double fixed_dt)
    : Integrator<D>(rhs), settings_(settings), fixed_dt_(fixed_dt) {}

template <int D>
void Leapfrog<D>::initialise(Particles<D>& p, double /*time*/) {
  rhs_.evaluate(p);
}

template <int D>
StepTaken Leapfrog<D>::advance(Particles<D>& p, double time, double t_stop) {
  const double direction = t_stop >= time ? 1.0 : -1.0;
  double dt = fixed_dt_ > 0.0 ? fixed_dt_ : rhs_.global_min(global_time_step(p, settings_));
  const double remaining = std::abs(t_stop - time);
  // Land on t_stop exactly; avoid a sliver of a step just before it.
  if (dt >= remaining * (1.0 - 1e-12))
    dt = remaining;
  else if (fixed_dt_ <= 0.0 && dt > 0.5 * remaining)
    dt = 0.5 * remaining;
  dt *= direction;
  const double half = 0.5 * dt;

  v_half_ = p.velocity + half * p.acceleration;
  u_half_ = p.internal_energy + half * p.du_dt;
  p.position += dt * v_half_;  // wrapped into the box by the evaluation
  // Predicted v and u at the end of the step feed the velocity- and
  // energy-dependent terms of the new evaluation.
  p.velocity = v_half_ + half * p.acceleration;
  p.internal_energy = u_half_ + half * p.du_dt;
  rhs_.evaluate(p);
  p.velocity = v_half_ + half * p.acceleration;
  p.internal_energy = u_half_ + half * p.du_dt;

  const double taken = std::abs(dt);
  last_dt_ = taken;
  min_dt_ = steps_ == 0 ? taken : std::min(min_dt_, taken);
  max_dt_ = std::max(max_dt_, taken);
  ++steps_;
  return {remaining == std::abs(dt) ? t_stop : time + dt, dt};
}

template <int D>
std::vector<std::pair<std::string, double>> Leapfrog<D>::counters() const {
  return {{"steps", static_cast<double>(steps_)},
          {"rhs_evaluations", static_cast<double>(rhs_.evaluations())},
          {"particle_updates", static_cast<double>(rhs_.particle_updates())},
          {"min_step", min_dt_},
          {"max_step", max_dt_}};
}

template <int D>
std::vector<std::pair<std::string, std::string>> Leapfrog<D>::settings() const {
  return {{"cfl", json_number(settings_.cfl)},
          {"force_factor", json_number(settings_.force_factor)},
          {"fixed_dt", json_number(fixed_dt_)}};
}

template class Leapfrog<1>;
template class Leapfrog<2>;
template class Leapfrog<3>;

namespace {

template <int D>
std::unique_ptr<Integrator<D>> make_leapfrog(const Scene& scene, RightHandSide<D>& rhs) {
  const Config& c = scene.config;
  if (c.string("integrator.leapfrog.time_steps") == "individual") {
    if (scene.fixed_dt > 0.0)
      throw ConfigError(scene.source +
                        ": integrator.fixed_dt is a global step; it needs "
                        "integrator.leapfrog.time_steps = \"global\"");
    // An inactive particle's P̄ would go stale while its neighbours' u change.
    if (scene.formulation == Formulation::pressure_energy)
      throw ConfigError(scene.source +
                        ": density.formulation = \"pressure_energy\" runs with global steps "
                        "only; use integrator.leapfrog.time_steps = \"global\" or "
                        "density.formulation = \"density_energy\"");
    BlockStepSettings settings;
    settings.steps = scene.time_steps;
    settings.max_depth = static_cast<int>(c.integer("integrator.leapfrog.max_depth"));
    settings.limiter = c.boolean("integrator.leapfrog.limiter");
    return std::make_unique<BlockLeapfrog<D>>(rhs, settings);
  }
  return std::make_unique<Leapfrog<D>>(rhs, scene.time_steps, scene.fixed_dt);
}

Schema leapfrog_keys() {
  return {
      string_key("integrator.leapfrog.time_steps", "global",
                 "global: every particle at the smallest step; individual: each in its own "
                 "power-of-two bin of the output interval",
                 {"global", "individual"}),
      integer_key("integrator.leapfrog.max_depth", 30,
                  "individual steps: the deepest bin K, the smallest step interval / 2^K", 1, 52),
      bool_key("integrator.leapfrog.limiter", true,
               "individual steps: wake-up limiter, no step more than 4x a neighbour's"),
  };
}

}  // namespace

IntegratorEntry leapfrog_entry() {
  return {
      "leapfrog",        "kick-drift-kick leapfrog, second order, time reversible (the default)",
      &leapfrog_keys,    1.0,
      &make_leapfrog<1>, &make_leapfrog<2>,
      &make_leapfrog<3>};
}

}  // namespace sph
