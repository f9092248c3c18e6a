#include "sph/parallel/partition.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace sph {

template <int D>
Partition<D>::Partition(const Domain<D>& domain, const VecArray<D>& x,
                        const std::vector<double>& work, int ranks) {
  boxes_.resize(ranks);
  Box<D> whole;
  const double inf = std::numeric_limits<double>::infinity();
  for (int k = 0; k < D; ++k) {
    whole.lower[k] = domain.periodic(k) ? domain.lower[k] : -inf;
    whole.upper[k] = domain.periodic(k) ? domain.upper[k] : inf;
  }
  std::vector<std::int32_t> index(static_cast<std::size_t>(x.cols()));
  std::iota(index.begin(), index.end(), 0);
  build(x, work, std::move(index), whole, 0, ranks);
}

template <int D>
int Partition<D>::build(const VecArray<D>& x, const std::vector<double>& work,
                        std::vector<std::int32_t> index, Box<D> box, int first_rank, int ranks) {
  const int node = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  if (ranks == 1) {
    nodes_[node].rank = first_rank;
    boxes_[first_rank] = box;
    return node;
  }
  // Cut across the longest side of the particles (the box may be infinite).
  int axis = 0;
  double longest = -1.0;
  for (int k = 0; k < D; ++k) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const std::int32_t i : index) {
      lo = std::min(lo, x(k, i));
      hi = std::max(hi, x(k, i));
    }
    if (!index.empty() && hi - lo > longest) {
      longest = hi - lo;
      axis = k;
    }
  }
  std::sort(index.begin(), index.end(), [&](std::int32_t a, std::int32_t b) {
    return x(axis, a) < x(axis, b) || (x(axis, a) == x(axis, b) && a < b);
  });
  const int below_ranks = ranks / 2;
  const std::size_t n = index.size();
  double total = 0.0;
  for (const std::int32_t i : index) total += work[i];
  const double target = total * below_ranks / ranks;
  // m particles below the cut: the work share, but at least one particle
  // per rank on each side when there are enough.
  std::size_t m = 0;
  double sum = 0.0;
  while (m < n && sum + 0.5 * work[index[m]] < target) sum += work[index[m++]];
  const std::size_t low = std::min<std::size_t>(below_ranks, n);
  const std::size_t high = n >= static_cast<std::size_t>(ranks) ? n - (ranks - below_ranks) : n;
  m = std::clamp(m, low, std::max(low, high));
  // The cut must fall between two distinct coordinates: move m to the nearest
  // such place that keeps the bounds, if there is one.
  auto distinct = [&](std::size_t c) {
    return c > 0 && c < n && x(axis, index[c - 1]) < x(axis, index[c]);
  };
  if (!distinct(m)) {
    for (std::size_t step = 1; step < n; ++step) {
      if (m >= step && m - step >= low && distinct(m - step)) {
        m -= step;
        break;
      }
      if (m + step <= high && distinct(m + step)) {
        m += step;
        break;
      }
    }
  }
  double cut;
  if (m == 0 || m >= n)
    cut = m == 0 ? box.lower[axis] : box.upper[axis];
  else
    cut = 0.5 * (x(axis, index[m - 1]) + x(axis, index[m]));
  Box<D> below = box, above = box;
  below.upper[axis] = cut;
  above.lower[axis] = cut;
  std::vector<std::int32_t> upper_part(index.begin() + static_cast<std::ptrdiff_t>(m), index.end());
  index.resize(m);
  const int b = build(x, work, std::move(index), below, first_rank, below_ranks);
  const int a =
      build(x, work, std::move(upper_part), above, first_rank + below_ranks, ranks - below_ranks);
  nodes_[node].axis = axis;
  nodes_[node].cut = cut;
  nodes_[node].below = b;
  nodes_[node].above = a;
  return node;
}

template <int D>
int Partition<D>::owner(const Vec<D>& x) const {
  int node = 0;
  while (nodes_[node].axis >= 0)
    node = x[nodes_[node].axis] < nodes_[node].cut ? nodes_[node].below : nodes_[node].above;
  return nodes_[node].rank;
}

template <int D>
double distance_to_box(const Domain<D>& domain, const Vec<D>& x, const Box<D>& box) {
  double d2 = 0.0;
  for (int k = 0; k < D; ++k) {
    const double length = domain.upper[k] - domain.lower[k];
    double best = std::numeric_limits<double>::infinity();
    for (int image = -1; image <= 1; ++image) {
      if (image != 0 && !domain.periodic(k)) continue;
      const double xk = x[k] + image * length;
      best = std::min(best, std::max({box.lower[k] - xk, 0.0, xk - box.upper[k]}));
    }
    d2 += best * best;
  }
  return std::sqrt(d2);
}

template class Partition<1>;
template class Partition<2>;
template class Partition<3>;
template double distance_to_box<1>(const Domain<1>&, const Vec<1>&, const Box<1>&);
template double distance_to_box<2>(const Domain<2>&, const Vec<2>&, const Box<2>&);
template double distance_to_box<3>(const Domain<3>&, const Vec<3>&, const Box<3>&);

}  // namespace sph
