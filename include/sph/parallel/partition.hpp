// Which rank owns which part of the box: orthogonal recursive bisection
// (ORB). The box is cut across the longest side of its particles at the
// point where the work below the cut is the share of the ranks below it, and
// each part is cut again until there is one part per rank. Every rank
// computes the same cuts from the same particles (ties broken by index), so
// ownership needs no communication once the partition is made.
#pragma once

#include <array>
#include <vector>

#include "sph/domain.hpp"
#include "sph/types.hpp"

namespace sph {

template <int D>
struct Box {
  std::array<double, D> lower{}, upper{};  // ±infinity on the outer sides of an open axis
};

template <int D>
class Partition {
 public:
  Partition() = default;
  // `x`: every particle's (wrapped) position, `work` its cost (any positive
  // numbers; equal work is equal counts). Each rank gets at least one
  // particle when there are at least as many particles as ranks.
  Partition(const Domain<D>& domain, const VecArray<D>& x, const std::vector<double>& work,
            int ranks);

  int ranks() const { return static_cast<int>(boxes_.size()); }
  // The rank whose box holds x (wrapped into the domain).
  int owner(const Vec<D>& x) const;
  const Box<D>& box(int rank) const { return boxes_[rank]; }

 private:
  struct Node {
    int axis = -1;  // -1: a leaf, owned by `rank`
    double cut = 0.0;
    int below = -1, above = -1, rank = -1;
  };
  int build(const VecArray<D>& x, const std::vector<double>& work, std::vector<std::int32_t> index,
            Box<D> box, int first_rank, int ranks);
  std::vector<Node> nodes_;
  std::vector<Box<D>> boxes_;
};

// The distance from x to the box, over the periodic images on periodic axes.
template <int D>
double distance_to_box(const Domain<D>& domain, const Vec<D>& x, const Box<D>& box);

}  // namespace sph
