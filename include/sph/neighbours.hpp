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
#include <type_traits>
#include <utility>
#include <vector>

#include "sph/domain.hpp"
#include "sph/lanes.hpp"
#include "sph/types.hpp"

namespace sph {

// For each particle i, its neighbours are index[offset[i] .. offset[i+1]).
struct NeighbourList {
  std::vector<std::int64_t> offset{0};
  std::vector<std::int32_t> index;
  // Optional, filled by the density pass for its gather lists (empty
  // otherwise): each entry's distance r_ij, and each row's gather radius,
  // the row holding exactly the j with r_ij < radius[i]. With them
  // symmetric_from_gathered finds the few entries a row lacks without
  // transposing the whole list.
  std::vector<double> distance;
  std::vector<double> radius;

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
  // The largest radius for which the 3^D cells around a point are enough.
  double max_radius() const { return max_radius_; }
  // The largest radius any query may use: half the box on periodic axes
  // (minimum image), unbounded on open ones.
  double radius_limit() const { return radius_limit_; }
  const std::array<int, D>& cells_per_axis() const { return cells_; }

  // Calls visit(j) for every particle j in the (distinct) 3^D cells around x.
  template <class Visit>
  void for_each_candidate(const Vec<D>& x, Visit&& visit) const {
    for_each_candidate(x, cell_size_, visit);
  }

  // Calls visit(j) for every particle j in the cells that can hold a point within `radius` of x:
  // as many cells per axis as the radius needs, so a particle with a large h searches further
  // instead of every particle paying for the largest h. Each cell is visited once (with few cells
  // on a periodic axis, offsets that wrap to the same cell are merged).
  template <class Visit>
  void for_each_candidate(const Vec<D>& x, double radius, Visit&& visit) const {
    for_each_range(x, radius, [&](std::int64_t a, std::int64_t b) {
      for (std::int64_t s = a; s < b; ++s) visit(sorted_[s]);
    });
  }

  // The same cells as runs of the cell order: visit(a, b) for each run
  // [a, b) of consecutive cells, whose particles are order()[a..b) with
  // coordinates sorted_coordinate(k)[a..b). A loop over a run streams
  // through memory and vectorises. Rows of cells (along axis 0) that lie
  // wholly beyond `radius` of x are skipped, and each row is trimmed to the
  // cells the sphere's chord reaches (from a cell's centre, with cells of
  // half the radius, 105 of the 125 cells of the 5^3 block: see the
  // NeighbourPruning test).
  template <class Visit>
  void for_each_range(const Vec<D>& x, double radius, Visit&& visit) const {
    std::array<int, D> first, count;
    std::array<bool, D> whole;  // a periodic axis searched end to end: no pruning along it
    for (int k = 0; k < D; ++k) {
      const int centre = cell_coordinate(x[k], k);
      const int reach = reach_in_cells(radius, k);
      whole[k] = periodic_[k] && 2 * reach + 1 >= cells_[k];
      if (whole[k]) {
        first[k] = 0;
        count[k] = cells_[k];
      } else if (periodic_[k]) {
        first[k] = centre - reach;
        count[k] = 2 * reach + 1;
      } else {
        first[k] = std::max(0, centre - reach);
        count[k] = std::min(cells_[k] - 1, centre + reach) - first[k] + 1;
      }
    }
    const double radius2 = radius * radius;
    std::array<int, D> pick{};
    while (true) {
      std::int64_t row = 0;
      double gap2 = 0.0;  // squared distance from x to the row, over axes 1..D-1
      for (int k = D - 1; k >= 1; --k) {
        const int unwrapped = first[k] + pick[k];
        if (!whole[k]) {
          const double gap = distance_to_cell(x[k], unwrapped, k);
          gap2 += gap * gap;
        }
        int c = unwrapped;
        if (c < 0) c += cells_[k];
        if (c >= cells_[k]) c -= cells_[k];
        row = row * cells_[k] + c;
      }
      if (gap2 < radius2 || D == 1) {
        row *= cells_[0];
        int lo = first[0], hi = first[0] + count[0];  // [lo, hi)
        if (!whole[0]) {
          // The cells along axis 0 within the sphere's chord at this row.
          const double half_chord = std::sqrt(std::max(0.0, radius2 - gap2));
          const int centre = cell_coordinate(x[0], 0);
          const int chord_reach = reach_in_cells(half_chord, 0);
          lo = std::max(lo, centre - chord_reach);
          hi = std::min(hi, centre + chord_reach + 1);
        }
        auto visit_cells = [&](int a, int b) {
          if (start_[row + a] < start_[row + b]) visit(start_[row + a], start_[row + b]);
        };
        if (lo < 0) {
          visit_cells(lo + cells_[0], cells_[0]);
          visit_cells(0, hi);
        } else if (hi > cells_[0]) {
          visit_cells(lo, cells_[0]);
          visit_cells(0, hi - cells_[0]);
        } else {
          visit_cells(lo, hi);
        }
      }
      int k = 1;
      while (k < D && ++pick[k] == count[k]) pick[k++] = 0;
      if (k >= D) break;
    }
  }

  std::int64_t cell_count() const { return static_cast<std::int64_t>(start_.size()) - 1; }
  // The cell (an index into the cell order) particle i was sorted into.
  std::int64_t cell_of(Eigen::Index i) const { return cell_of_[i]; }
  // For each cell, the largest `value` (one per cell) over the cells within
  // `reach` cells of it along every axis: periodic axes wrap, open ones stop
  // at the edge. A bound on what any particle within reach * cell width of
  // a point in the cell can carry.
  std::vector<double> neighbourhood_max(const std::vector<double>& value, int reach) const;
  // Width of the cells along axis k.
  double cell_width(int k) const { return 1.0 / inverse_width_[k]; }

  // Axis k of the particles' positions, in cell order (a copy made by build),
  // followed by kCoordinatePadding zeros: a loop over a run may read whole
  // vectors past its end (see the density search) without a scalar remainder.
  static constexpr int kCoordinatePadding = 8;
  const double* sorted_coordinate(int k) const {
    return sorted_position_.data() + k * (size_ + kCoordinatePadding);
  }

  // Particle indices in cell order: iterating particles in this order keeps
  // neighbouring particles close in cache.
  const std::vector<std::int32_t>& order() const { return sorted_; }

 private:
  // Cells either side of a point's own cell that a radius can reach.
  int reach_in_cells(double radius, int axis) const {
    return std::max(1, static_cast<int>(std::ceil(radius * inverse_width_[axis] * (1.0 - 1e-12))));
  }
  // A lower bound on the distance along `axis` from x to the cell at
  // (unwrapped) coordinate c: zero for x's own cell, and for the edge cells
  // of an open axis outwards (they hold any particle clamped into them).
  double distance_to_cell(double x, int c, int axis) const {
    const double width = 1.0 / inverse_width_[axis];
    const double from_lower =
        (x - lower_[axis]) - c * width;  // x relative to the cell's lower face
    double gap = 0.0;
    if (from_lower < 0.0 && !(c == cells_[axis] - 1 && !periodic_[axis])) gap = -from_lower;
    if (from_lower > width && !(c == 0 && !periodic_[axis])) gap = from_lower - width;
    // Rounding: never claim more than the true distance.
    return std::max(0.0, gap * (1.0 - 1e-12) - 1e-12 * width);
  }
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
  double radius_limit_ = 0.0;
  std::vector<std::int64_t> start_;
  std::vector<std::int32_t> sorted_;
  std::vector<double> sorted_position_;  // axis by axis, each in cell order and padded
  std::int64_t size_ = 0;
  std::vector<std::int64_t> cell_of_;
};

// r² from xi to entries [a, a + len) of coordinate arrays x (axis by axis,
// as CellList::sorted_coordinate gives them) into r2[0, len). Whole
// vectors, so x must be readable and r2 writable kLanes - 1 entries past
// len (CellList pads its coordinates for this): runs hold a few dozen
// particles, and a scalar remainder loop was most of a search's time. Axis
// by axis, so that each inner loop is a plain stream the compiler
// vectorises (the same sums, in the same order, as r² over k per entry).
template <int D>
inline void squared_distances(const std::array<const double*, D>& x, std::int64_t a, int len,
                              const Vec<D>& xi, const MinimumImage<D>& image, double* r2) {
  static_assert(CellList<D>::kCoordinatePadding >= kLanes);
  for (int t0 = 0; t0 < len; t0 += kLanes)
    for (int k = 0; k < D; ++k) {
      const double* xk = x[k] + a + t0;
      const double c = xi[k], half = image.half[k], length = image.length[k];
      double* out = r2 + t0;
#pragma omp simd
      for (int l = 0; l < kLanes; ++l) {
        const double d = MinimumImage<D>::wrap(c - xk[l], half, length);
        out[l] = (k == 0 ? 0.0 : out[l]) + d * d;
      }
    }
}

// The symmetric list, j a neighbour of i (j != i) when |r_ij| < H max(h_i,
// h_j), from gather lists already in hand (j with r < H h_i, each sorted by
// index), e.g. the ones the density pass found: the union of the lists and
// their transpose, so no particle searches further than its own H h_i, and
// no search at all here. Each particle's neighbours are in increasing index
// order; deterministic for any thread count. With the gather lists'
// distances and radii (as the density pass gives them) only the entries
// beyond a row's own radius are moved: i is in j's row with r_ij >=
// radius[i] (j has the larger h), rare where h varies smoothly.
void symmetric_from_gathered(const NeighbourList& gathered, NeighbourList& list);

// The same for the particles `rows` (increasing) of n, whose gather rows
// (with distances) `gathered` holds, when the other particles have none (a
// distributed run's halo): entry for entry the rows symmetric_from_gathered
// would give had every particle been solved. The others' entries are
// given: `halo` holds the (i, j) with j without a row and r_ij >= H h_i,
// taken from j's gather row by its owner.
void symmetric_rows_with_halo(const NeighbourList& gathered, const std::vector<std::int32_t>& rows,
                              Eigen::Index n,
                              const std::vector<std::pair<std::int32_t, std::int32_t>>& halo,
                              NeighbourList& list);

// The symmetric list of the active particles only: row k holds the j
// (any particle, j != i) with |r_ij| < support max(h_i, h_j) for particle
// i = active[k], in increasing index order: the rows of
// symmetric_from_gathered for those particles. Its cost grows with the
// active count (plus building cells for every particle, O(N) and cheap).
// `gathered`, when given, holds the rows' gather lists (r < H h_i, as the
// density pass finds them): then only particles of larger h are searched.
// Deterministic for any thread count. Throws std::invalid_argument when some
// support H h exceeds half a periodic box.
template <int D>
void active_symmetric_neighbours(const VecArray<D>& positions, const ScalarArray& smoothing_length,
                                 double support, const Domain<D>& domain,
                                 const std::vector<std::int32_t>& active,
                                 const NeighbourList* gathered, NeighbourList& list);

}  // namespace sph
