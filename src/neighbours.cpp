#include "sph/neighbours.hpp"

#include <omp.h>

#include <algorithm>
#include <limits>

namespace sph {

template <int D>
void CellList<D>::build(const VecArray<D>& positions, const Domain<D>& domain,
                        double min_cell_size) {
  const Eigen::Index n = positions.cols();
  // Enough cells to make the search O(N), never so many that empty cells
  // dominate: at most about 2N + 3^D cells in all.
  // The cap is on the total, not per axis: a long tube (a shock tube is
  // 2 x 0.03 x 0.03) needs many cells along its length and few across, and
  // a per-axis cap of (2N)^(1/D) made its cells dozens of spacings long.
  const double max_cells_total = 2.0 * static_cast<double>(n) + 27.0;
  std::array<int, D> wanted;
  double wanted_total = 1.0;
  for (int k = 0; k < D; ++k) {
    const double length = domain.upper[k] - domain.lower[k];
    const double fit = min_cell_size > 0.0 ? std::floor(length / min_cell_size) : 1.0;
    wanted[k] = static_cast<int>(std::clamp(fit, 1.0, max_cells_total));
    wanted_total *= wanted[k];
  }
  // Too many: shrink every axis by the same factor (never below one cell),
  // again while the axes held at one cell leave the rest too many (each
  // pass lowers the total).
  while (wanted_total > max_cells_total) {
    const double factor = std::pow(max_cells_total / wanted_total, 1.0 / D);
    wanted_total = 1.0;
    for (int k = 0; k < D; ++k) {
      wanted[k] = std::max(1, static_cast<int>(std::floor(wanted[k] * factor)));
      wanted_total *= wanted[k];
    }
  }
  cell_size_ = std::numeric_limits<double>::infinity();
  max_radius_ = std::numeric_limits<double>::infinity();
  radius_limit_ = std::numeric_limits<double>::infinity();
  lower_ = domain.lower;
  std::int64_t total = 1;
  for (int k = 0; k < D; ++k) {
    periodic_[k] = domain.periodic(k);
    const double length = domain.upper[k] - domain.lower[k];
    const int count = wanted[k];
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
  size_ = n;
  const Eigen::Index stride = n + kCoordinatePadding;
  sorted_position_.assign(static_cast<std::size_t>(D) * stride, 0.0);
  for (int k = 0; k < D; ++k)
    for (Eigen::Index s = 0; s < n; ++s)
      sorted_position_[k * stride + s] = positions(k, sorted_[s]);
}

template <int D>
std::vector<double> CellList<D>::neighbourhood_max(const std::vector<double>& value,
                                                   int reach) const {
  // Separable: along each axis in turn, each line of cells copied into a
  // buffer padded by `reach` either side (wrapped on a periodic axis, -inf
  // beyond an open one's ends), then the max over each window.
  std::vector<double> out = value;
  std::vector<double> line;
  std::int64_t stride = 1;
  const double lowest = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < D; ++k) {
    const int count = cells_[k];
    const int r = periodic_[k] ? std::min(reach, count) : reach;
    line.resize(count + 2 * r);
    const std::int64_t block = stride * count;
    for (std::int64_t first = 0; first < static_cast<std::int64_t>(out.size()); first += block)
      for (std::int64_t t = 0; t < stride; ++t) {
        const std::int64_t base = first + t;
        for (int q = -r; q < count + r; ++q) {
          int at = q;
          if (periodic_[k]) {
            at = q < 0 ? q + count : (q >= count ? q - count : q);  // r <= count: one wrap
          } else if (q < 0 || q >= count) {
            line[q + r] = lowest;
            continue;
          }
          line[q + r] = out[base + at * stride];
        }
        for (int q = 0; q < count; ++q) {
          double m = line[q];
          for (int o = 1; o <= 2 * r; ++o) m = std::max(m, line[q + o]);
          out[base + q * stride] = m;
        }
      }
    stride *= count;
  }
  return out;
}

namespace {

// Calls take(j) for the union of two increasing sequences, each j once.
template <class Take>
void merge_sorted(const std::int32_t* a, const std::int32_t* a_end, const std::int32_t* b,
                  const std::int32_t* b_end, Take&& take) {
  while (a < a_end || b < b_end) {
    if (b == b_end || (a < a_end && *a < *b)) {
      take(*a++);
    } else if (a == a_end || *b < *a) {
      take(*b++);
    } else {
      take(*a++);
      ++b;
    }
  }
}

// Each row i of `list` is the union of row i of `own` and row i of `added`
// (both sorted): the offsets from one counting pass, then the rows filled.
void fill_unions(const NeighbourList& own, const std::vector<std::int64_t>& added_offset,
                 const std::vector<std::int32_t>& added, NeighbourList& list) {
  const auto n = static_cast<Eigen::Index>(own.offset.size()) - 1;
  auto row = [&](Eigen::Index i, auto&& take) {
    merge_sorted(own.index.data() + own.offset[i], own.index.data() + own.offset[i + 1],
                 added.data() + added_offset[i], added.data() + added_offset[i + 1], take);
  };
  std::vector<std::int32_t> counts(n, 0);
#pragma omp parallel for schedule(dynamic, 64)
  for (Eigen::Index i = 0; i < n; ++i) {
    std::int32_t c = 0;
    row(i, [&](std::int32_t) { ++c; });
    counts[i] = c;
  }
  list.offset.assign(n + 1, 0);
  for (Eigen::Index i = 0; i < n; ++i) list.offset[i + 1] = list.offset[i] + counts[i];
  list.index.resize(list.offset[n]);
  list.distance.clear();
  list.radius.clear();
#pragma omp parallel for schedule(dynamic, 64)
  for (Eigen::Index i = 0; i < n; ++i) {
    std::int64_t at = list.offset[i];
    row(i, [&](std::int32_t j) { list.index[at++] = j; });
  }
}

// The transpose of the whole list: i is in j's list when r < H h_j.
// Filling j in increasing order leaves every transposed row sorted.
void transpose(const NeighbourList& g, std::vector<std::int64_t>& offset,
               std::vector<std::int32_t>& index) {
  const auto n = static_cast<Eigen::Index>(g.offset.size()) - 1;
  offset.assign(n + 1, 0);
  for (std::int32_t j : g.index) ++offset[j + 1];
  for (Eigen::Index i = 0; i < n; ++i) offset[i + 1] += offset[i];
  index.resize(g.index.size());
  std::vector<std::int64_t> fill(offset.begin(), offset.end() - 1);
  for (Eigen::Index j = 0; j < n; ++j)
    for (std::int64_t s = g.offset[j]; s < g.offset[j + 1]; ++s)
      index[fill[g.index[s]]++] = static_cast<std::int32_t>(j);
}

// The entries (i in row j) that row i lacks, r_ij >= radius[i], as rows of
// their own, with `extra` (row, j) entries added: found in parallel, then
// sorted by (row, j), so the result does not depend on the thread count.
// Rows are particles unless `row_particle` says which particle each row
// is; then `row_of` gives a particle's row, or -1 for one without a row.
void beyond_own_radius(const NeighbourList& g, std::vector<std::int64_t>& offset,
                       std::vector<std::int32_t>& index,
                       const std::vector<std::int32_t>* row_particle = nullptr,
                       const std::vector<std::int32_t>* row_of = nullptr,
                       const std::vector<std::pair<std::int32_t, std::int32_t>>* extra = nullptr) {
  const auto n = static_cast<Eigen::Index>(g.offset.size()) - 1;
  std::vector<std::vector<std::pair<std::int32_t, std::int32_t>>> found(omp_get_max_threads());
#pragma omp parallel
  {
    auto& own = found[omp_get_thread_num()];
    own.clear();
#pragma omp for schedule(static)
    for (Eigen::Index j = 0; j < n; ++j) {
      const auto particle_j = static_cast<std::int32_t>(row_particle ? (*row_particle)[j] : j);
      for (std::int64_t s = g.offset[j]; s < g.offset[j + 1]; ++s) {
        const std::int32_t i = row_of ? (*row_of)[g.index[s]] : g.index[s];
        if (i >= 0 && !(g.distance[s] < g.radius[i])) own.emplace_back(i, particle_j);
      }
    }
  }
  std::vector<std::pair<std::int32_t, std::int32_t>> all;
  for (const auto& f : found) all.insert(all.end(), f.begin(), f.end());
  if (extra) all.insert(all.end(), extra->begin(), extra->end());
  std::sort(all.begin(), all.end());
  offset.assign(n + 1, 0);
  for (const auto& [i, j] : all) ++offset[i + 1];
  for (Eigen::Index i = 0; i < n; ++i) offset[i + 1] += offset[i];
  index.resize(all.size());
  for (std::size_t k = 0; k < all.size(); ++k) index[k] = all[k].second;
}

}  // namespace

void symmetric_from_gathered(const NeighbourList& g, NeighbourList& list) {
  std::vector<std::int64_t> added_offset;
  std::vector<std::int32_t> added;
  const bool with_distances =
      g.distance.size() == g.index.size() && g.radius.size() + 1 == g.offset.size();
  if (with_distances) {
    beyond_own_radius(g, added_offset, added);
  } else {
    transpose(g, added_offset, added);
  }
  fill_unions(g, added_offset, added, list);
}

void symmetric_rows_with_halo(const NeighbourList& gathered, const std::vector<std::int32_t>& rows,
                              Eigen::Index n,
                              const std::vector<std::pair<std::int32_t, std::int32_t>>& halo,
                              NeighbourList& list) {
  std::vector<std::int32_t> row_of(static_cast<std::size_t>(n), -1);
  for (std::size_t k = 0; k < rows.size(); ++k) row_of[rows[k]] = static_cast<std::int32_t>(k);
  std::vector<std::pair<std::int32_t, std::int32_t>> extra;  // (row, j)
  for (const auto& [i, j] : halo)
    if (row_of[i] >= 0) extra.emplace_back(row_of[i], j);
  std::vector<std::int64_t> added_offset;
  std::vector<std::int32_t> added;
  beyond_own_radius(gathered, added_offset, added, &rows, &row_of, &extra);
  fill_unions(gathered, added_offset, added, list);
}

template <int D>
void active_symmetric_neighbours(const VecArray<D>& positions, const ScalarArray& h, double support,
                                 const Domain<D>& domain, const std::vector<std::int32_t>& active,
                                 const NeighbourList* gathered, NeighbourList& list) {
  const Eigen::Index rows = static_cast<Eigen::Index>(active.size());
  const Eigen::Index n = positions.cols();
  list.offset.assign(rows + 1, 0);
  list.index.clear();
  if (rows == 0 || n == 0) return;
  const double h_min = h.minCoeff(), h_max = h.maxCoeff();
  double half_box = std::numeric_limits<double>::infinity();
  for (int k = 0; k < D; ++k)
    if (domain.periodic(k))
      half_box = std::min(half_box, 0.5 * (domain.upper[k] - domain.lower[k]));
  if (support * h_max > half_box)
    throw std::invalid_argument(
        "a kernel support H h exceeds half the periodic box: minimum-image neighbours are not "
        "unique");
  // Particles in classes of h, [h_min 2^(c/4), h_min 2^((c+1)/4)), each with its own
  // cells: a particle j reaches i when r < H max(h_i, h_j), so class c is
  // searched out to H max(h_i, its largest h). One search out to the
  // largest h of all would visit a hundred times the neighbours where a hot,
  // thin bubble has h five times the shell's (a 3D blast). With the gather
  // rows in hand (r < H h_i, from the density pass) only the classes of
  // larger h are searched, for the j that reach i with their own h.
  struct Class {
    std::vector<std::int32_t> index;
    VecArray<D> x;
    double h_max = 0.0;
    CellList<D> cells;
    // In the cells' order, beside their sorted coordinates: the particle
    // and its h, so that a run of cells streams.
    std::vector<std::int32_t> particle;
    std::vector<double> h;
  };
  // Classes a quarter octave wide: a class's own search then reaches at
  // most 2^(1/4) beyond a particle's gather radius (1.7x its volume).
  constexpr int kPerOctave = 4, kClasses = 12 * kPerOctave;
  std::vector<Class> classes(kClasses);
  auto class_of = [&](double hj) {
    return std::clamp(static_cast<int>(std::floor(kPerOctave * std::log2(hj / h_min))), 0,
                      kClasses - 1);
  };
  for (Eigen::Index j = 0; j < n; ++j) {
    Class& c = classes[class_of(h[j])];
    c.index.push_back(static_cast<std::int32_t>(j));
    c.h_max = std::max(c.h_max, h[j]);
  }
  for (Class& c : classes) {
    if (c.index.empty()) continue;
    c.x.resize(D, static_cast<Eigen::Index>(c.index.size()));
    for (std::size_t m = 0; m < c.index.size(); ++m) c.x.col(m) = positions.col(c.index[m]);
    c.cells.build(c.x, domain, support * c.h_max);
    const std::vector<std::int32_t>& order = c.cells.order();
    c.particle.resize(order.size());
    c.h.resize(order.size());
    for (std::size_t t = 0; t < order.size(); ++t) {
      c.particle[t] = c.index[order[t]];
      c.h[t] = h[c.particle[t]];
    }
  }
  const MinimumImage<D> image(domain);
  // Each thread keeps the rows it built; they are assembled in row order
  // afterwards, so the list does not depend on the thread count.
  std::vector<std::vector<std::int32_t>> thread_rows(omp_get_max_threads());
  std::vector<std::int64_t> row_start(rows);
  std::vector<int> row_thread(rows);
  std::vector<std::int32_t> row_count(rows);
#pragma omp parallel
  {
    std::vector<std::int32_t>& own = thread_rows[omp_get_thread_num()];
    own.clear();
    std::vector<double> r2;  // one run's squared distances
#pragma omp for schedule(dynamic, 64)
    for (Eigen::Index k = 0; k < rows; ++k) {
      const Eigen::Index i = active[k];
      const Vec<D> xi = positions.col(i);
      const double hi = h[i];
      const double gather2 = support * support * hi * hi;
      row_thread[k] = omp_get_thread_num();
      row_start[k] = static_cast<std::int64_t>(own.size());
      if (gathered)
        own.insert(own.end(), gathered->index.begin() + gathered->offset[k],
                   gathered->index.begin() + gathered->offset[k + 1]);
      for (const Class& c : classes) {
        if (c.index.empty() || (gathered && c.h_max <= hi)) continue;
        // Runs of cells: r² over a run in whole vectors (as the density
        // search), then the reach test with each j's own h.
        std::array<const double*, D> axes;
        for (int axis = 0; axis < D; ++axis) axes[axis] = c.cells.sorted_coordinate(axis);
        c.cells.for_each_range(
            xi, support * std::max(hi, c.h_max), [&](std::int64_t a, std::int64_t b) {
              const int len = static_cast<int>(b - a);
              if (r2.size() < static_cast<std::size_t>(padded_to_lanes(len)))
                r2.resize(2 * static_cast<std::size_t>(padded_to_lanes(len)));
              double* run = r2.data();
              squared_distances<D>(axes, a, len, xi, image, run);
              const std::int32_t* js = c.particle.data() + a;
              const double* hs = c.h.data() + a;
              for (int t = 0; t < len; ++t) {
                const double reach = support * std::max(hi, hs[t]);
                // With the gather rows, only the j beyond them that reach i.
                if (run[t] < reach * reach && !(gathered && run[t] < gather2) && js[t] != i)
                  own.push_back(js[t]);
              }
            });
      }
      std::sort(own.begin() + row_start[k], own.end());
      row_count[k] = static_cast<std::int32_t>(own.size() - row_start[k]);
    }
  }
  for (Eigen::Index k = 0; k < rows; ++k) list.offset[k + 1] = list.offset[k] + row_count[k];
  list.index.resize(list.offset[rows]);
#pragma omp parallel for schedule(static)
  for (Eigen::Index k = 0; k < rows; ++k) {
    const auto& own = thread_rows[row_thread[k]];
    std::copy(own.begin() + row_start[k], own.begin() + row_start[k] + row_count[k],
              list.index.begin() + list.offset[k]);
  }
}

#define SPH_INSTANTIATE(D)                                                                         \
  template class CellList<D>;                                                                      \
  template void active_symmetric_neighbours<D>(const VecArray<D>&, const ScalarArray&, double,     \
                                               const Domain<D>&, const std::vector<std::int32_t>&, \
                                               const NeighbourList*, NeighbourList&);
SPH_INSTANTIATE(1)
SPH_INSTANTIATE(2)
SPH_INSTANTIATE(3)
#undef SPH_INSTANTIATE

}  // namespace sph
