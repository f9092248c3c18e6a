// Neighbour search: a cell list built in O(N) by counting sort, queried
// through the 3^D cells around a particle with periodic wrap, and the CSR
// neighbour list that every pair loop of one evaluation reuses.
//
// Depends only on the domain and Eigen; knows nothing of SPH. The minimum
// image convention requires every search radius to be at most half the box
// on periodic axes; build() enforces that through the cell size.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "sph/domain.hpp"
#include "sph/particles.hpp"

namespace sph {

// For each particle i, its neighbours are index[offset[i] .. offset[i+1]).
struct NeighbourList {
  std::vector<std::int64_t> offset{0};
  std::vector<std::int32_t> index;

  std::int64_t count(Eigen::Index i) const { return offset[i + 1] - offset[i]; }
  std::int64_t total() const { return offset.back(); }
};

template <int D>
class CellList {
 public:
  // Sorts `positions` into cells of side at least `min_cell_size` (and at
  // least the box size / max_cells_per_axis). Positions outside an open box
  // are clamped into the edge cells; the caller checks containment.
  void build(const VecArray<D>& positions, const Domain<D>& domain, double min_cell_size);

  double cell_size() const { return cell_size_; }  // smallest side over the axes
  // The largest radius a query may use without missing a neighbour.
  double max_radius() const { return max_radius_; }
  const std::array<int, D>& cells_per_axis() const { return cells_; }

  // Calls visit(j) for every particle j in the (distinct) cells around x.
  template <class Visit>
  void for_each_candidate(const Vec<D>& x, Visit&& visit) const {
    std::array<int, D> centre;
    for (int k = 0; k < D; ++k) centre[k] = cell_coordinate(x[k], k);
    std::array<std::array<int, 3>, D> axis_cells;
    std::array<int, D> axis_count;
    for (int k = 0; k < D; ++k) {
      int n = 0;
      for (int offset = -1; offset <= 1; ++offset) {
        int c = centre[k] + offset;
        if (periodic_[k]) {
          c = (c + cells_[k]) % cells_[k];
        } else if (c < 0 || c >= cells_[k]) {
          continue;
        }
        bool seen = false;  // fewer than three cells: offsets land on the same cell
        for (int m = 0; m < n; ++m) seen = seen || axis_cells[k][m] == c;
        if (!seen) axis_cells[k][n++] = c;
      }
      axis_count[k] = n;
    }
    std::array<int, D> pick{};
    while (true) {
      std::int64_t cell = 0;
      for (int k = D - 1; k >= 0; --k) cell = cell * cells_[k] + axis_cells[k][pick[k]];
      for (std::int64_t s = start_[cell]; s < start_[cell + 1]; ++s) visit(sorted_[s]);
      int k = 0;
      while (k < D && ++pick[k] == axis_count[k]) pick[k++] = 0;
      if (k == D) break;
    }
  }

  // Particle indices in cell order: iterating particles in this order keeps
  // neighbouring particles close in cache.
  const std::vector<std::int32_t>& order() const { return sorted_; }

 private:
  int cell_coordinate(double x, int axis) const {
    int c = static_cast<int>(std::floor((x - lower_[axis]) * inverse_width_[axis]));
    return std::clamp(c, 0, cells_[axis] - 1);
  }

  std::array<int, D> cells_{};
  std::array<bool, D> periodic_{};
  Vec<D> lower_;
  std::array<double, D> inverse_width_{};
  double cell_size_ = 0.0;
  double max_radius_ = 0.0;
  std::vector<std::int64_t> start_;
  std::vector<std::int32_t> sorted_;
  std::vector<std::int64_t> cell_of_;
};

// Builds the symmetric list: j is a neighbour of i (j != i) when
// |r_ij| < support * max(h_i, h_j). The cell list must have been built with
// max_radius() >= support * max h. Deterministic for any thread count.
template <int D>
void build_symmetric_neighbours(const CellList<D>& cells, const VecArray<D>& positions,
                                const ScalarArray& smoothing_length, double support,
                                const Domain<D>& domain, NeighbourList& list);

// Reference O(N²) search with the same criterion, for tests.
template <int D>
NeighbourList brute_force_neighbours(const VecArray<D>& positions,
                                     const ScalarArray& smoothing_length, double support,
                                     const Domain<D>& domain, bool symmetric);

}  // namespace sph
