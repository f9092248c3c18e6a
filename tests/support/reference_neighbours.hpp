// Reference neighbour searches for tests and the benchmark, kept out of the
// library: the symmetric list built by a search of its own (the path the
// density pass's gather lists made unnecessary), and an O(N²) search with the
// same criterion.
#pragma once

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "sph/domain.hpp"
#include "sph/neighbours.hpp"

namespace sph {

// Builds the symmetric list: j is a neighbour of i (j != i) when
// |r_ij| < support * max(h_i, h_j), as the union of the gather lists
// (r < H h_i) and their transpose, so no particle searches further than its
// own H h_i. Each particle's neighbours are in increasing index order.
// Deterministic for any thread count. Throws std::invalid_argument when
// some H h_i exceeds cells.radius_limit().
template <int D>
inline void build_symmetric_neighbours(const CellList<D>& cells, const VecArray<D>& positions,
                                       const ScalarArray& smoothing_length, double support,
                                       const Domain<D>& domain, NeighbourList& list) {
  const Eigen::Index n = positions.cols();
  list.offset.assign(n + 1, 0);
  list.index.clear();
  if (n == 0) return;
  if (support * smoothing_length.maxCoeff() > cells.radius_limit())
    throw std::invalid_argument(
        "a kernel support H h exceeds half the periodic box: minimum-image neighbours are not "
        "unique");
  // 1. Gather lists, r < H h_i, each sorted by index (count, then fill: the
  //    same result for any thread count).
  std::vector<std::int64_t> gather_offset(n + 1, 0);
  std::vector<std::int32_t> counts(n, 0);
  auto for_each_gathered = [&](Eigen::Index i, auto&& take) {
    const Vec<D> xi = positions.col(i);
    const double radius = support * smoothing_length[i];
    cells.for_each_candidate(xi, radius, [&](std::int32_t j) {
      if (j != i && domain.separation(xi, positions.col(j)).squaredNorm() < radius * radius)
        take(j);
    });
  };
#pragma omp parallel for schedule(dynamic, 64)
  for (Eigen::Index i = 0; i < n; ++i) {
    std::int32_t c = 0;
    for_each_gathered(i, [&](std::int32_t) { ++c; });
    counts[i] = c;
  }
  for (Eigen::Index i = 0; i < n; ++i) gather_offset[i + 1] = gather_offset[i] + counts[i];
  std::vector<std::int32_t> gathered(gather_offset[n]);
#pragma omp parallel for schedule(dynamic, 64)
  for (Eigen::Index i = 0; i < n; ++i) {
    std::int64_t at = gather_offset[i];
    for_each_gathered(i, [&](std::int32_t j) { gathered[at++] = j; });
    std::sort(gathered.begin() + gather_offset[i], gathered.begin() + gather_offset[i + 1]);
  }
  NeighbourList gathered_list;
  gathered_list.offset = std::move(gather_offset);
  gathered_list.index = std::move(gathered);
  symmetric_from_gathered(gathered_list, list);
}

// Reference O(N²) search: j with |r_ij| < support h, h = max(h_i, h_j) when
// symmetric, else h_i.
template <int D>
inline NeighbourList brute_force_neighbours(const VecArray<D>& positions,
                                            const ScalarArray& smoothing_length, double support,
                                            const Domain<D>& domain, bool symmetric) {
  NeighbourList list;
  const Eigen::Index n = positions.cols();
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      if (i == j) continue;
      const double h =
          symmetric ? std::max(smoothing_length[i], smoothing_length[j]) : smoothing_length[i];
      const double r2 = domain.separation(positions.col(i), positions.col(j)).squaredNorm();
      if (r2 < support * support * h * h) list.index.push_back(static_cast<std::int32_t>(j));
    }
    list.offset.push_back(static_cast<std::int64_t>(list.index.size()));
  }
  return list;
}

}  // namespace sph
