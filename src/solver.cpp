#include "sph/solver.hpp"

#include "sph/registry.hpp"

namespace sph {

template <int D>
RightHandSide<D> make_right_hand_side(const Scene& scene, const Domain<D>& domain) {
  return RightHandSide<D>(
      domain, scene.kernel,
      DensitySettings{scene.eta, scene.h_tolerance, static_cast<int>(scene.h_max_iterations),
                      scene.list_skin, scene.formulation},
      scene.eos, scene.effects);
}

template <int D>
Solver<D>::Solver(const Scene& scene, const Domain<D>& domain)
    : rhs_(make_right_hand_side<D>(scene, domain)) {
  const IntegratorEntry& entry =
      scene.integrator ? *scene.integrator : integrator_entries().front();
  if constexpr (D == 1) integrator_ = entry.make_1d(scene, rhs_);
  if constexpr (D == 2) integrator_ = entry.make_2d(scene, rhs_);
  if constexpr (D == 3) integrator_ = entry.make_3d(scene, rhs_);
}

template class Solver<1>;
template class Solver<2>;
template class Solver<3>;
template RightHandSide<1> make_right_hand_side<1>(const Scene&, const Domain<1>&);
template RightHandSide<2> make_right_hand_side<2>(const Scene&, const Domain<2>&);
template RightHandSide<3> make_right_hand_side<3>(const Scene&, const Domain<3>&);

}  // namespace sph
