// Lattice and jitter helpers shared by the generators.
#include <cmath>
#include <random>
#include <stdexcept>

#include "sph/choices.hpp"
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

const std::vector<std::string>& lattice_names() {
  static const std::vector<std::string> names{"cubic", "bcc", "close_packed", "glass"};
  return names;
}

Lattice lattice_from_name(const std::string& name) {
  return choice_from_name<Lattice>(lattice_names(), name, "lattice");
}

// Big enough that the tiles' period (8 spacings in 3D, well over a kernel
// diameter) leaves no mark on a density sum, small enough to relax in well
// under a second and to fit twice across a shock tube's thin state.
int glass_tile(int dimension) {
  return dimension == 1 ? 1 : dimension == 2 ? 16 : 8;
}

int lattice_layers_per_cell(Lattice lattice, int dimension) {
  if (lattice == Lattice::glass) return glass_tile(dimension);
  return dimension == 1 || lattice == Lattice::cubic ? 1 : 2;
}

int lattice_points_per_cell(Lattice lattice, int dimension) {
  if (lattice == Lattice::glass)
    return static_cast<int>(std::pow(glass_tile(dimension), dimension));
  if (dimension == 1 || lattice == Lattice::cubic) return 1;
  return lattice == Lattice::close_packed && dimension == 3 ? 4 : 2;
}

template <int D>
Vec<D> lattice_cell_aspect(Lattice lattice) {
  Vec<D> aspect = Vec<D>::Ones();
  if (D == 2 && lattice == Lattice::close_packed) aspect[D - 1] = std::sqrt(3.0);
  return aspect;
}

namespace {

// Fractional positions of the basis points inside one cell.
template <int D>
std::vector<Vec<D>> lattice_basis(Lattice lattice) {
  if (D == 1 || lattice == Lattice::cubic) return {Vec<D>::Constant(0.5)};
  if (lattice == Lattice::bcc || D == 2) return {Vec<D>::Constant(0.25), Vec<D>::Constant(0.75)};
  // Face-centred cubic: a corner point and the three face centres.
  std::vector<Vec<D>> basis(4, Vec<D>::Constant(0.25));
  for (int k = 0; k < D; ++k)
    for (int other = 0; other < D; ++other)
      if (other != k) basis[k + 1][other] = 0.75;
  return basis;
}

}  // namespace

template <int D>
VecArray<D> crystal_lattice(Lattice lattice, const Vec<D>& lower, const Vec<D>& upper,
                            const Eigen::Matrix<int, D, 1>& cells, const VecArray<D>* glass) {
  const VecArray<D> corners = regular_lattice<D>(lower, upper, cells);
  const Vec<D> cell = (upper - lower).cwiseQuotient(cells.template cast<double>());
  std::vector<Vec<D>> basis;
  if (lattice == Lattice::glass && D > 1) {
    if (!glass) throw std::logic_error("crystal_lattice: a glass lattice needs its glass");
    for (Eigen::Index k = 0; k < glass->cols(); ++k) basis.push_back(glass->col(k));
  } else {
    basis = lattice_basis<D>(lattice);
  }
  VecArray<D> x(D, corners.cols() * static_cast<Eigen::Index>(basis.size()));
  Eigen::Index n = 0;
  for (Eigen::Index c = 0; c < corners.cols(); ++c)
    for (const Vec<D>& b : basis)  // regular_lattice gives cell centres
      x.col(n++) = corners.col(c) + (b - Vec<D>::Constant(0.5)).cwiseProduct(cell);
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

#define SPH_INSTANTIATE(D)                                                                  \
  template VecArray<D> regular_lattice<D>(const Vec<D>&, const Vec<D>&,                     \
                                          const Eigen::Matrix<int, D, 1>&);                 \
  template void jitter_positions<D>(Particles<D>&, const Domain<D>&, double, double, long); \
  template Vec<D> lattice_cell_aspect<D>(Lattice);                                          \
  template VecArray<D> crystal_lattice<D>(Lattice, const Vec<D>&, const Vec<D>&,            \
                                          const Eigen::Matrix<int, D, 1>&, const VecArray<D>*);
SPH_INSTANTIATE(1)
SPH_INSTANTIATE(2)
SPH_INSTANTIATE(3)
#undef SPH_INSTANTIATE

}  // namespace sph
