// What every problem shares: building the initial state and comparing with
// the exact solution through the registry's generator, and lattice helpers.
// The generators themselves are listed in src/registry.cpp.
#include "sph/problems.hpp"

#include <algorithm>
#include <cmath>

#include "sph/registry.hpp"
#include "sph/scene.hpp"

namespace sph {

double lattice_points(double per_axis, int dimension) {
  return std::pow(per_axis, dimension);
}

template <int D>
InitialState<D> generate_initial_state(const Scene& scene) {
  const ProblemGenerator& g = *scene.problem;
  InitialState<D> state;
  if constexpr (D == 1) state = g.generate_1d(scene);
  if constexpr (D == 2) state = g.generate_2d(scene);
  if constexpr (D == 3) state = g.generate_3d(scene);
  return state;
}

template <int D>
std::optional<Comparison> compare_with_exact(const Scene& scene, const Particles<D>& p,
                                             const Domain<D>& domain, double time) {
  const ProblemGenerator& g = *scene.problem;
  if constexpr (D == 1)
    if (g.compare_1d) return g.compare_1d(scene, p, domain, time);
  if constexpr (D == 2)
    if (g.compare_2d) return g.compare_2d(scene, p, domain, time);
  if constexpr (D == 3)
    if (g.compare_3d) return g.compare_3d(scene, p, domain, time);
  return std::nullopt;
}

void validate_initial_state(const Scene& scene) {
  switch (scene.dimension) {
    case 1:
      generate_initial_state<1>(scene);
      break;
    case 2:
      generate_initial_state<2>(scene);
      break;
    default:
      generate_initial_state<3>(scene);
      break;
  }
}

#define SPH_INSTANTIATE(D)                                                                    \
  template InitialState<D> generate_initial_state<D>(const Scene&);                           \
  template std::optional<Comparison> compare_with_exact<D>(const Scene&, const Particles<D>&, \
                                                           const Domain<D>&, double);
SPH_INSTANTIATE(1)
SPH_INSTANTIATE(2)
SPH_INSTANTIATE(3)
#undef SPH_INSTANTIATE

}  // namespace sph
