#include <stdexcept>

#include "sph/arkode.hpp"
#include "sph/integrate.hpp"
#include "sph/scene.hpp"

namespace sph {

template <int D>
std::unique_ptr<Integrator<D>> make_integrator(const Scene& scene, RightHandSide<D>& rhs) {
  const TimeStepSettings steps{scene.cfl, scene.force_factor};
  if (scene.integrator == "leapfrog")
    return std::make_unique<Leapfrog<D>>(rhs, steps, scene.fixed_dt);
  if (scene.integrator == "arkode") {
    ArkodeSettings settings;
    settings.method = scene.method;
    settings.rtol = scene.rtol;
    settings.atol = scene.atol;
    settings.max_steps = scene.arkode_max_steps;
    settings.steps = steps;
    settings.fixed_dt = scene.fixed_dt;
    return std::make_unique<Arkode<D>>(rhs, settings);
  }
  throw std::invalid_argument("integrator '" + scene.integrator +
                              "' is not available in this build");
}

template std::unique_ptr<Integrator<1>> make_integrator<1>(const Scene&, RightHandSide<1>&);
template std::unique_ptr<Integrator<2>> make_integrator<2>(const Scene&, RightHandSide<2>&);
template std::unique_ptr<Integrator<3>> make_integrator<3>(const Scene&, RightHandSide<3>&);

}  // namespace sph
