// Lattice and jitter helpers shared by the generators.
#include <random>

#include "sph/problems.hpp"

namespace sph {

template <int D>
VecArray<D> regular_lattice(const Vec<D>& lower, const Vec<D>& upper,
                            const Eigen::Matrix<int, D, 1>& counts) {
  Eigen::Index total = 1;
  for (int k = 0; k < D; ++k) total *= counts[k];
  VecArray<D> x(D, total);
  const Vec<D> spacing = (upper - lower).cwiseQuotient(counts.template cast<double>());
  Eigen::Matrix<int, D, 1> index = Eigen::Matrix<int, D, 1>::Zero();
  for (Eigen::Index n = 0; n < total; ++n) {
    for (int k = 0; k < D; ++k) x(k, n) = lower[k] + (index[k] + 0.5) * spacing[k];
    for (int k = 0; k < D; ++k) {
      if (++index[k] < counts[k]) break;
      index[k] = 0;
    }
  }
  return x;
}

template <int D>
void jitter_positions(Particles<D>& p, const Domain<D>& domain, double fraction, double spacing,
                      long seed) {
  if (fraction <= 0.0) return;
  std::mt19937_64 random(static_cast<std::uint64_t>(seed));
  std::uniform_real_distribution<double> offset(-fraction * spacing, fraction * spacing);
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    for (int k = 0; k < D; ++k) p.position(k, i) += offset(random);
    domain.wrap(p.position.col(i));
    for (int k = 0; k < D; ++k)  // open axes: keep the particle in the box
      p.position(k, i) = std::clamp(p.position(k, i), domain.lower[k], domain.upper[k]);
  }
}

#define SPH_INSTANTIATE(D)                                                                   \
  template VecArray<D> regular_lattice<D>(const Vec<D>&, const Vec<D>&,                      \
                                          const Eigen::Matrix<int, D, 1>&);                  \
  template void jitter_positions<D>(Particles<D>&, const Domain<D>&, double, double, long);
SPH_INSTANTIATE(1)
SPH_INSTANTIATE(2)
SPH_INSTANTIATE(3)
#undef SPH_INSTANTIATE

}  // namespace sph
