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
  radius_limit_ = std::numeric_limits<double>::infinity();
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
    if (periodic_[k]) radius_limit_ = std::min(radius_limit_, 0.5 * length);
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
  sorted_position_.resize(static_cast<std::size_t>(D) * n);
  for (Eigen::Index s = 0; s < n; ++s)
    for (int k = 0; k < D; ++k) sorted_position_[D * s + k] = positions(k, sorted_[s]);
}

void symmetric_from_gathered(const NeighbourList& g, NeighbourList& list) {
  const auto n = static_cast<Eigen::Index>(g.offset.size()) - 1;
  const std::vector<std::int64_t>& gather_offset = g.offset;
  const std::vector<std::int32_t>& gathered = g.index;
  list.offset.assign(n + 1, 0);
  std::vector<std::int32_t> counts(n, 0);
  // The transpose: i is in j's list when r < H h_j. Filling j in
  //    increasing order leaves every transposed list sorted.
  std::vector<std::int64_t> reverse_offset(n + 1, 0);
  for (std::int32_t j : gathered) ++reverse_offset[j + 1];
  for (Eigen::Index i = 0; i < n; ++i) reverse_offset[i + 1] += reverse_offset[i];
  std::vector<std::int32_t> reversed(gathered.size());
  {
    std::vector<std::int64_t> fill(reverse_offset.begin(), reverse_offset.end() - 1);
    for (Eigen::Index j = 0; j < n; ++j)
      for (std::int64_t s = gather_offset[j]; s < gather_offset[j + 1]; ++s)
        reversed[fill[gathered[s]]++] = static_cast<std::int32_t>(j);
  }
  // The union of the two sorted lists, per particle.
  auto merge = [&](Eigen::Index i, auto&& take) {
    std::int64_t a = gather_offset[i], a_end = gather_offset[i + 1];
    std::int64_t b = reverse_offset[i], b_end = reverse_offset[i + 1];
    while (a < a_end || b < b_end) {
      std::int32_t next;
      if (b == b_end || (a < a_end && gathered[a] < reversed[b])) {
        next = gathered[a++];
      } else if (a == a_end || reversed[b] < gathered[a]) {
        next = reversed[b++];
      } else {
        next = gathered[a++];
        ++b;
      }
      take(next);
    }
  };
#pragma omp parallel for schedule(dynamic, 64)
  for (Eigen::Index i = 0; i < n; ++i) {
    std::int32_t c = 0;
    merge(i, [&](std::int32_t) { ++c; });
    counts[i] = c;
  }
  for (Eigen::Index i = 0; i < n; ++i) list.offset[i + 1] = list.offset[i] + counts[i];
  list.index.resize(list.offset[n]);
#pragma omp parallel for schedule(dynamic, 64)
  for (Eigen::Index i = 0; i < n; ++i) {
    std::int64_t at = list.offset[i];
    merge(i, [&](std::int32_t j) { list.index[at++] = j; });
  }
}

#define SPH_INSTANTIATE(D) template class CellList<D>;
SPH_INSTANTIATE(1)
SPH_INSTANTIATE(2)
SPH_INSTANTIATE(3)
#undef SPH_INSTANTIATE

}  // namespace sph
