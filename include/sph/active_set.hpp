// The particles a pass works on: every particle (global steps), or the
// active ones of a sub-step of individual time steps, listed in increasing
// index order. Passes loop k = 0..size()-1 over particle index(k); with every
// particle active index(k) = k and the loops are those of a global step.
#pragma once

#include <cstdint>
#include <vector>

#include "sph/types.hpp"

namespace sph {

class ActiveSet {
 public:
  // Every one of n particles.
  static ActiveSet all(Eigen::Index n) { return ActiveSet(n, nullptr); }
  // The listed particles (increasing indices; the list must outlive this).
  static ActiveSet of(const std::vector<std::int32_t>& list, Eigen::Index n) {
    return ActiveSet(n, &list);
  }

  Eigen::Index size() const { return list_ ? static_cast<Eigen::Index>(list_->size()) : n_; }
  Eigen::Index index(Eigen::Index k) const { return list_ ? (*list_)[k] : k; }
  bool is_all() const { return list_ == nullptr; }

 private:
  ActiveSet(Eigen::Index n, const std::vector<std::int32_t>* list) : n_(n), list_(list) {}
  Eigen::Index n_;
  const std::vector<std::int32_t>* list_;
};

// The step each particle of an active set has just taken: one length for
// all (a global step), or each particle's own (indexed by particle).
struct StepLengths {
  double uniform = 0.0;
  const ScalarArray* per_particle = nullptr;
  double of(Eigen::Index i) const { return per_particle ? (*per_particle)[i] : uniform; }
};

}  // namespace sph
