#include "sph/neighbours.hpp"

#include <omp.h>

#include <limits>

namespace sph {

template <int D>
void CellList<D>::build(const VecArray<D>& positions, const Domain<D>& domain,
                        double min_cell_size) {
  const Eigen::Index n = positions.cols();
  // Enough cells to make the search O(N), never so many that empty cells
  // dominate: at most about 2N + 3^D cells in all.
  const double max_cells_total = 2.0 * static_cast<double>(n) + 27.0;
  const double per_axis_cap = std::max(1.0, std::floor(std::pow(max_cells_total, 1.0 / D)));
  cell_size_ = std::numeric_limits<double>::infinity();
  max_radius_ = std::numeric_limits<double>::infinity();
  lower_ = domain.lower;
  std::int64_t total = 1;
  for (int k = 0; k < D; ++k) {
    periodic_[k] = domain.periodic(k);
    const double length = domain.upper[k] - domain.lower[k];
    int count = min_cell_size > 0.0 ? static_cast<int>(std::floor(length / min_cell_size)) : 1;
    count = std::clamp(count, 1, static_cast<int>(per_axis_cap));
    cells_[k] = count;
    inverse_width_[k] = count / length;
    const double width = length / count;
    cell_size_ = std::min(cell_size_, width);
    // A periodic axis with one or two cells can reach at most half the box
    // without seeing a particle twice; with three or more, one cell width.
    double reach = width;
    if (periodic_[k] && count < 3) reach = 0.5 * length;  // minimum image: half the box
    if (!periodic_[k] && count < 3) reach = std::numeric_limits<double>::infinity();
    max_radius_ = std::min(max_radius_, reach);
    total *= count;
  }
  start_.assign(total + 1, 0);
  cell_of_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    std::int64_t cell = 0;
    for (int k = D - 1; k >= 0; --k) cell = cell * cells_[k] + cell_coordinate(positions(k, i), k);
    cell_of_[i] = cell;
    ++start_[cell + 1];
  }
  for (std::int64_t c = 0; c < total; ++c) start_[c + 1] += start_[c];
  sorted_.resize(n);
  std::vector<std::int64_t> fill(start_.begin(), start_.end() - 1);
  for (Eigen::Index i = 0; i < n; ++i) sorted_[fill[cell_of_[i]]++] = static_cast<std::int32_t>(i);
}

template <int D>
void build_symmetric_neighbours(const CellList<D>& cells, const VecArray<D>& positions,
                                const ScalarArray& smoothing_length, double support,
                                const Domain<D>& domain, NeighbourList& list) {
  const Eigen::Index n = positions.cols();
  list.offset.assign(n + 1, 0);
  const double max_h = n ? smoothing_length.maxCoeff() : 0.0;
  if (support * max_h > cells.max_radius() * (1.0 + 1e-12))
    throw std::logic_error("cell list too fine for the largest smoothing length");
  // Two passes (count, then fill) give the same list for any thread count.
  std::vector<std::int32_t> counts(n, 0);
#pragma omp parallel for schedule(dynamic, 64)
  for (Eigen::Index i = 0; i < n; ++i) {
    const Vec<D> xi = positions.col(i);
    const double hi = smoothing_length[i];
    std::int32_t c = 0;
    cells.for_each_candidate(xi, [&](std::int32_t j) {
      if (j == i) return;
      const double radius = support * std::max(hi, smoothing_length[j]);
      if (domain.separation(xi, positions.col(j)).squaredNorm() < radius * radius) ++c;
    });
    counts[i] = c;
  }
  for (Eigen::Index i = 0; i < n; ++i) list.offset[i + 1] = list.offset[i] + counts[i];
  list.index.resize(list.offset[n]);
#pragma omp parallel for schedule(dynamic, 64)
  for (Eigen::Index i = 0; i < n; ++i) {
    const Vec<D> xi = positions.col(i);
    const double hi = smoothing_length[i];
    std::int64_t at = list.offset[i];
    cells.for_each_candidate(xi, [&](std::int32_t j) {
      if (j == i) return;
      const double radius = support * std::max(hi, smoothing_length[j]);
      if (domain.separation(xi, positions.col(j)).squaredNorm() < radius * radius)
        list.index[at++] = j;
    });
  }
}

template <int D>
NeighbourList brute_force_neighbours(const VecArray<D>& positions,
                                     const ScalarArray& smoothing_length, double support,
                                     const Domain<D>& domain, bool symmetric) {
  NeighbourList list;
  const Eigen::Index n = positions.cols();
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      if (i == j) continue;
      const double h = symmetric ? std::max(smoothing_length[i], smoothing_length[j])
                                 : smoothing_length[i];
      const double r2 = domain.separation(positions.col(i), positions.col(j)).squaredNorm();
      if (r2 < support * support * h * h) list.index.push_back(static_cast<std::int32_t>(j));
    }
    list.offset.push_back(static_cast<std::int64_t>(list.index.size()));
  }
  return list;
}

#define SPH_INSTANTIATE(D)                                                                        \
  template class CellList<D>;                                                                     \
  template void build_symmetric_neighbours<D>(const CellList<D>&, const VecArray<D>&,             \
                                              const ScalarArray&, double, const Domain<D>&,       \
                                              NeighbourList&);                                    \
  template NeighbourList brute_force_neighbours<D>(const VecArray<D>&, const ScalarArray&, double, \
                                                   const Domain<D>&, bool);
SPH_INSTANTIATE(1)
SPH_INSTANTIATE(2)
SPH_INSTANTIATE(3)
#undef SPH_INSTANTIATE

}  // namespace sph
